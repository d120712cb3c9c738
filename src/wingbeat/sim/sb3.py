"""Stable-Baselines3 over the functional vector env: ``sb3_vec_env(n, ...)`` steps all ``n``
flights in one compiled call, so that SB3 trains at the vector env's speed (``make bench``).

Stable-Baselines3 is an optional dependency (``pip install wingbeat[rl]``); it is imported when an
adapter is made.  SB3's convention is same-step autoreset: an environment that ends is reset in the
same step, its last observation in ``infos[i]["terminal_observation"]``, a time limit flagged by
``infos[i]["TimeLimit.truncated"]``, and the reason of a crash in ``infos[i]["crash"]``.
"""

from __future__ import annotations

from typing import Any

import jax
import numpy as np

from ..errors import InputError
from .envs import END_REASONS, _flight_env, _spaces, check_actions


def sb3_vec_env(num_envs: int, task: str = "hover", seed: int | None = None, params=None, **kw: Any):
    """A Stable-Baselines3 ``VecEnv`` of ``num_envs`` wingbeat flights (``task`` "hover" or
    "target-seek"); the keywords are the Gymnasium environments' (docs/api.md)."""
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        raise InputError("sb3_vec_env: needs Stable-Baselines3 (pip install 'wingbeat[rl]')") from None
    if not (isinstance(num_envs, int) and num_envs >= 1):
        raise InputError(f"num_envs: must be an integer >= 1 (got {num_envs!r})")
    if task == "target-seek":
        kw.setdefault("duration_s", 6.0)

    class WingbeatVecEnv(VecEnv):
        """n flights, one compiled, vmapped step (same-step autoreset)."""

        metadata = {"render_modes": []}

        def __init__(self):
            self.env = _flight_env(params, task, kw, "sb3_vec_env")
            observation_space, action_space = _spaces()
            self.render_mode = None
            super().__init__(num_envs, observation_space, action_space)
            self._reset_batch = self.env.jit(jax.vmap(self.env.reset), batch=num_envs)
            self._step_batch = self.env.jit(self.env.autoreset_step, batch=num_envs)
            self._next_seed = seed
            self._actions = None

        def reset(self):
            first = self._seeds[0] if self._seeds and self._seeds[0] is not None else self._next_seed
            if first is None:
                first = int(np.random.SeedSequence().generate_state(1)[0])
            self._next_seed = first + 1  # a later reset without seed() starts other episodes
            self.state, obs = self._reset_batch(jax.random.split(jax.random.PRNGKey(first), self.num_envs))
            self._reset_seeds()
            self.reset_infos = [{} for _ in range(self.num_envs)]
            return np.array(obs, np.float32)  # a writable copy (in float32 asarray would give JAX's read-only buffer)

        def step_async(self, actions):
            self._actions = check_actions(actions, self.num_envs)

        def step_wait(self):
            self.state, obs, reward, terminated, truncated, final, end = self._step_batch(self.state, self._actions)
            obs, reward, final = np.array(obs, np.float32), np.array(reward, np.float32), np.array(final, np.float32)
            terminated, truncated, end = np.asarray(terminated), np.asarray(truncated), np.asarray(end)
            dones = terminated | truncated
            infos = [{} for _ in range(self.num_envs)]
            for i in np.flatnonzero(dones):
                infos[i] = {"terminal_observation": final[i], "TimeLimit.truncated": bool(truncated[i]),
                            "crash": END_REASONS[int(end[i])]}
            return obs, reward, dones, infos

        def close(self):
            pass

        def get_attr(self, attr_name, indices=None):
            return [getattr(self, attr_name)] * len(self._get_indices(indices))

        def set_attr(self, attr_name, value, indices=None):
            setattr(self, attr_name, value)

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            raise InputError(f"env_method: the flights are one batched program; {method_name!r} is not per environment")

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._get_indices(indices))

        def _get_indices(self, indices):
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else indices

    return WingbeatVecEnv()
