"""crazyflow's batched quadrotors, timed as bench/run.py times wingbeat: run by bench_precision with the
interpreter in $WINGBEAT_BENCH_CRAZYFLOW_PYTHON (crazyflow 0.4.0 requires jax != 0.10.2, wingbeat's, so it
lives in a venv of its own).  Prints one JSON line."""

import json
import sys
import time

import jax
import numpy as np
from crazyflow.control import Control
from crazyflow.sim import Sim

n, ticks = int(sys.argv[1]), int(sys.argv[2])
sim = Sim(n_worlds=n, n_drones=1, control=Control.state, freq=500, state_freq=100, device="cpu")  # Euler, float32
sim.reset()
command = np.zeros((n, 1, 16), np.float32)  # x, y, z, v, a, quaternion (x, y, z, w), rates
command[..., 2], command[..., 12] = 1.0, 1.0  # hold 1 m of altitude, level
sim.state_control(command)
substeps = sim.freq // 100  # one 10 ms control tick, as wingbeat's

def run():
    for _ in range(ticks):
        sim.step(substeps)
    jax.block_until_ready(sim.data.states.pos)

run()  # compile
best = None
for _ in range(3):
    c, t = time.process_time(), time.perf_counter()
    run()
    cpu, wall = time.process_time() - c, time.perf_counter() - t
    best = (cpu, wall) if best is None or wall < best[1] else best
cpu, wall = best
print(json.dumps({"n": n, "ticks": ticks, "wall_s": wall, "cpu_s": cpu, "steps_per_s": n * ticks / wall,
                  "sim_s_per_cpu_s": n * ticks * 0.01 / cpu, "dtype": str(sim.data.states.pos.dtype),
                  "crazyflow": __import__("importlib.metadata").metadata.version("crazyflow"), "jax": jax.__version__}))
