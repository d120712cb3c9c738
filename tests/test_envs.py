"""The reinforcement-learning interface: Gymnasium's checker, reproducible seeds, the functional env."""

import warnings

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wingbeat  # noqa: F401  (registers the environments)
from wingbeat.sim.envs import FlightEnv

from tolerances import FLIGHT_M, FORMULA, STEPS_REL


@pytest.mark.parametrize("env_id", ["wingbeat/Hover-v0", "wingbeat/TargetSeek-v0"])
def test_environments_pass_the_gymnasium_checker_and_replay_a_seed(env_id):
    env = gym.make(env_id, duration_s=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    episodes = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        steps = [obs]
        for a in np.random.default_rng(0).uniform(-1, 1, (20, 5)):
            steps.append(env.step(a)[0])
        episodes.append(np.array(steps))
    np.testing.assert_array_equal(episodes[0], episodes[1])  # one program, the same seed: to the bit
    other, _ = env.reset(seed=12)
    assert not np.array_equal(other, episodes[0][0])  # another seed, another start (or target)


def test_episode_truncates_at_its_duration_and_terminates_when_it_leaves_the_box(params):
    env = FlightEnv(params, "hover", duration_s=0.3, box_m=0.02, start_speed_mps=0.0, start_tilt_deg=0.0)
    state, _ = env.reset(jax.random.PRNGKey(0))
    step = jax.jit(env.step)
    for i in range(env.max_ticks):
        state, obs, reward, terminated, truncated = step(state, jnp.zeros(5))
        if terminated or truncated:
            break
    assert bool(truncated) and not bool(terminated) and i == env.max_ticks - 1
    # trimmed hover, no kick: stays on the target (the old reward 1 - (d / 0.1 m)^2 > 0.99)
    assert float(jnp.linalg.norm(state.flight.vehicle.body.position)) < 0.01 and 0.0 < float(reward) <= 1.0
    state, _ = env.reset(jax.random.PRNGKey(0))
    up = jnp.array([-1.0, -1.0, 0.0, 0.0, 0.0])  # softest joints: most lift, climbs out of the 2 cm box
    for _ in range(env.max_ticks):
        state, obs, reward, terminated, truncated = step(state, up)
        if terminated:
            break
    assert bool(terminated) and float(state.flight.vehicle.body.position[2]) > 0.02


def test_actions_map_to_the_limits_around_the_trim(params):
    env = FlightEnv(params, "hover")
    lim = env.plant.limits
    assert env.command(jnp.zeros(5)).k_rot.tolist() == env.trim.k_rot.tolist()  # trim + 0: exact
    high, low = env.command(jnp.ones(5)), env.command(-jnp.ones(5))
    assert high.k_rot.tolist() == pytest.approx([lim.k_max] * 2, rel=FORMULA)
    assert low.k_rot.tolist() == pytest.approx([lim.k_min] * 2, rel=FORMULA)
    assert float(high.beta) == pytest.approx(lim.beta_max) and float(low.beta) == pytest.approx(-lim.beta_max)


def test_vector_env_steps_many_at_once_and_resets_the_finished_ones(params):
    env = FlightEnv(params, "hover", duration_s=0.05)  # 5 ticks
    keys = jax.random.split(jax.random.PRNGKey(3), 4)
    state, obs = jax.jit(jax.vmap(env.reset))(keys)
    step = jax.jit(env.vector_step)
    single, _ = jax.jit(env.reset)(keys[2])  # compiled: op by op, each step took 1.5 s
    single_step = jax.jit(env.step)
    single_obs = None
    for i in range(5):
        state, obs, reward, terminated, truncated = step(state, jnp.zeros((4, 5)))
        single, single_obs, *_ = single_step(single, jnp.zeros(5))
    assert bool(truncated.all())
    # batched = one at a time: two programs, 5 ticks (measured equal to the bit, with AVX2 and SSE4.2)
    np.testing.assert_allclose(obs[2], single_obs, rtol=STEPS_REL, atol=FLIGHT_M)
    state, obs, reward, terminated, truncated = step(state, jnp.zeros((4, 5)))
    assert state.tick.tolist() == [0] * 4 and not bool(truncated.any())  # reset on the step after the end
    # 4 environments, as above: a program of the same shapes
    vec = gym.make_vec("wingbeat/Hover-v0", num_envs=4, vectorization_mode="vector_entry_point", duration_s=0.05)
    obs, _ = vec.reset(seed=1)
    assert obs.shape == (4, 15) and vec.step(np.zeros((4, 5)))[1].shape == (4,)
    # its info: the single env's, a row per env; in a 1 mm box the kicked starts leave it at once
    boxed = gym.make_vec("wingbeat/Hover-v0", num_envs=4, vectorization_mode="vector_entry_point", duration_s=0.05,
                         box_m=0.001)
    _, info = boxed.reset(seed=1)
    assert info["crash"].tolist() == [""] * 4 and info["position"].shape == info["target"].shape == (4, 3)
    _, _, terminated, _, info = boxed.step(np.zeros((4, 5)))
    assert terminated.all() and info["crash"].tolist() == ["box"] * 4
    np.testing.assert_allclose(info["distance"], np.linalg.norm(info["target"] - info["position"], axis=1), rtol=FORMULA)
    assert (info["distance"] > 0.001).all()  # outside the box
    with pytest.warns(UserWarning, match=r"^actions: outside \[-1, 1\]; clipped to the box$"):
        boxed.step(np.full((4, 5), 2.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        boxed.step(np.full((4, 5), 2.0))  # said once


# a process with two CPU devices (XLA reads the flag when JAX starts): a vector env divided between them
# against the same envs stepped on one device, through FlightEnv.jit without a batch
TWO_DEVICES = """
import json, warnings, jax, numpy as np
import wingbeat
from wingbeat.sim.envs import GymVectorEnv
with warnings.catch_warnings(record=True) as odd:
    warnings.simplefilter("always")
    GymVectorEnv(3, duration_s=0.3)  # 3 envs on 2 devices: on one, with a warning
vec = GymVectorEnv(64, duration_s=0.3)
one = vec.env.jit(vec.env.vector_step)  # no batch: on the first device
obs, _ = vec.reset(seed=3)
state = jax.device_put(vec.state, jax.devices()[0])
gaps, moved = [], 0.0
for a in np.random.default_rng(1).uniform(-1, 1, (40, 64, 5)):  # 40 ticks: each env ends (0.3 s) and is reset
    split_obs, reward, *_ = vec.step(a)
    state, ref_obs, ref_reward, *_ = one(state, a)
    gaps.append(float(np.abs(split_obs - np.asarray(ref_obs, np.float32)).max()))
    moved = max(moved, float(np.abs(split_obs - obs).max()))
# 800 steps dispatched without waiting (about 1 s; the vector env's program, from the cache): each device
# steps its own envs.  A step in which the devices waited for each other (an all-reduce) aborted the
# process after 40 s
split = vec.env.jit(vec.env.vector_step, batch=64)
long = vec.state
for _ in range(800):
    long = split(long, np.zeros((64, 5)))[0]
jax.block_until_ready(long)
print(json.dumps({"devices": len(vec.state.tick.sharding.device_set), "gap": max(gaps), "moved": moved,
                  "reference_devices": len(state.tick.sharding.device_set), "long": len(long.tick.sharding.device_set),
                  "odd": [str(w.message) for w in odd]}))
"""


def test_a_vector_env_divides_its_envs_among_the_devices_and_steps_them_as_one_device_does():
    """With two CPU devices the vector env's state lives on both (each steps half of 64 envs), and its
    observations are those of the same envs stepped on one device.  Compared as the float32
    observations the env returns: the two programs differ by rounding (other vector widths), about 1e-16
    relative, far below float32's 6e-8, so they agree to within one float32 rounding on any CPU.  A long
    loop of steps dispatched without waiting ends (a step that waited for the other device's, in an
    all-reduce, made XLA:CPU abort the process after 40 s); 3 envs, which do not divide, run on one
    device with a warning."""
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "XLA_FLAGS": os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=2"}
    done = subprocess.run([sys.executable, "-c", TWO_DEVICES], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["devices"] == 2 and out["reference_devices"] == 1
    assert out["moved"] > 1e-3  # the envs did move (and were reset)
    assert out["gap"] <= 1e-6
    assert out["long"] == 2
    assert len(out["odd"]) == 1 and "a batch of 3 does not divide evenly among the 2 devices" in out["odd"][0]


@pytest.mark.parametrize("batch", [0, -2, 2.0, True, "4"])
def test_a_bad_batch_is_one_clear_error(params, batch):
    env = FlightEnv(params, "hover", duration_s=0.1)
    with pytest.raises(wingbeat.InputError, match=r"^batch: must be the number of rows"):
        env.jit(env.vector_step, batch=batch)


def test_arguments_of_another_batch_size_are_refused(params):
    env = FlightEnv(params, "hover", duration_s=0.1)
    reset = env.jit(jax.vmap(env.reset), batch=4)
    with pytest.raises(wingbeat.InputError, match=r"^batch: 4, the leading axis of every argument, but an argument has shape \(3, 2\)"):
        reset(jax.random.split(jax.random.PRNGKey(0), 3))
