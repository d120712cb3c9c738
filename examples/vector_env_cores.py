"""A vector of environments on every core: one JAX device per core, the envs divided among them.

XLA reads its flags when JAX starts, so the device count is set before wingbeat is imported.  The
vector env (and the SB3 adapter) then divide their ``num_envs`` among the devices by themselves.

Run: python vector_env_cores.py
"""

import os
import time

cores = os.cpu_count() or 1
os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={cores}"

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import wingbeat  # noqa: E402, F401  (registers the environments)

num_envs = 64 * cores  # divides evenly among the devices
envs = gym.make_vec("wingbeat/Hover-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
envs.reset(seed=0)
envs.step(np.zeros((num_envs, 5)))  # compiles
begin = time.perf_counter()
for _ in range(20):
    obs, rewards, terminated, truncated, info = envs.step(np.zeros((num_envs, 5)))
rate = 20 * num_envs / (time.perf_counter() - begin)
devices = len(envs.unwrapped.state.tick.sharding.device_set)
print(f"{num_envs} envs on {devices} devices ({cores} cores): {rate:,.0f} steps/s")
