"""Train Stable-Baselines3 PPO on wingbeat/Hover-v0 (or TargetSeek-v0) through the vector adapter;
reproduces the PPO rows of docs/rl.md (needs ``pip install 'wingbeat[rl]'``).

    python examples/train_ppo.py                      # Hover-v0, 200,000 steps, seed 0, the documented settings
    python examples/train_ppo.py --task target-seek --steps 1000000   # TargetSeek-v0, targets within 0.5 m
    python examples/train_ppo.py --steps 4096 --episodes 2   # a smoke run (the test's)

Evaluation: 10 episodes of the Gymnasium env (seeds 1000..1009), the trained policy deterministic,
beside zero action (the trim) and uniform random actions on the same seeds.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO

import wingbeat

# the documented settings (docs/rl.md): SB3's PPO defaults except these
SETTINGS = dict(n_steps=256, batch_size=512, n_epochs=10, learning_rate=3e-4, gamma=0.99, gae_lambda=0.95,
                clip_range=0.2, ent_coef=0.0, policy_kwargs=dict(net_arch=[64, 64], log_std_init=-1.0))


# the reward both tasks train on (docs/rl.md): weighted towards the distance, so that an episode ends on
# its mark (Hover-v0's default reward gives half its weight to holding still anywhere)
DISTANCE_WEIGHTED = {"distance": 0.8, "velocity": 0.1, "rates": 0.05, "effort": 0.05}
HOVER = dict(reward=DISTANCE_WEIGHTED)
# TargetSeek-v0 as documented: targets within 0.5 m
TARGET_SEEK = dict(target_range_m=0.5, reward=DISTANCE_WEIGHTED)


def evaluate(env, policy, seeds):
    """(return, final distance from the start or target [m], crashed) per seeded episode."""
    out = []
    for seed in seeds:
        obs, info = env.reset(seed=int(seed))
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total, done = total + reward, terminated or truncated
        out.append((total, info["distance"], terminated))
    return np.array(out, float)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--task", choices=("hover", "target-seek"), default="hover")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--residual", action="store_true", help="actions on top of the built-in controller")
    p.add_argument("--log-std", type=float, default=SETTINGS["policy_kwargs"]["log_std_init"])
    p.add_argument("--gamma", type=float, default=SETTINGS["gamma"])
    args = p.parse_args()
    torch.set_num_threads(1)  # the MLP is small: more threads only contend with JAX's
    env_kw = {"residual": True} if args.residual else {}  # the documented row: direct, on the trim
    env_kw.update(TARGET_SEEK if args.task == "target-seek" else HOVER)
    venv = wingbeat.sb3_vec_env(args.envs, args.task, seed=args.seed, **env_kw)
    settings = {**SETTINGS, "gamma": args.gamma,
                "policy_kwargs": {**SETTINGS["policy_kwargs"], "log_std_init": args.log_std}}
    model = PPO("MlpPolicy", venv, seed=args.seed, verbose=0, **settings)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    seconds = time.perf_counter() - start
    print(f"trained {model.num_timesteps} steps in {seconds:.0f} s ({model.num_timesteps / seconds:,.0f} steps/s)")

    seeds = 1000 + np.arange(args.episodes)
    env = gym.make("wingbeat/Hover-v0" if args.task == "hover" else "wingbeat/TargetSeek-v0", **env_kw)
    rng = np.random.default_rng(0)
    rows = {"trained": evaluate(env, lambda o: model.predict(o, deterministic=True)[0], seeds),
            "zero action": evaluate(env, lambda o: np.zeros(5), seeds),
            "random": evaluate(env, lambda o: rng.uniform(-1, 1, 5), seeds)}
    for name, r in rows.items():
        print(f"{name:12s} return {r[:, 0].mean():8.1f} +- {r[:, 0].std():6.1f}   final distance "
              f"max {r[:, 1].max() * 100:6.1f} cm   crashed {int(r[:, 2].sum())} of {len(seeds)}")
    t, z, rnd = rows["trained"], rows["zero action"], rows["random"]
    ok = t[:, 0].mean() > max(z[:, 0].mean(), rnd[:, 0].mean()) and t[:, 1].max() < 0.05 and not t[:, 2].any()
    print(f"beats zero action and random, every episode within 5 cm, no crash: {bool(ok)}")


if __name__ == "__main__":
    main()
