"""Fly in float32 (numerics.precision) beside float64: the same flights, in less time.

Run: python float32_flights.py
"""

import time

import jax
import jax.numpy as jnp
import numpy as np

import wingbeat

# The simple route: parameters that say float32.  The trim and everything printed stay float64.
flight = wingbeat.fly(wingbeat.load_params(overrides={"numerics.precision": "float32"}), "target-seek", duration_s=3.0)
print(f"one flight in float32: positions stored as {flight.record.position.dtype}")

# The functional route: a vmapped rollout traced and run inside the precision's scope, on inputs in that precision
params = wingbeat.load_params()
plant, trim, vehicle = wingbeat.hover(params)
controller = wingbeat.get_controller("mahjoubi2012", params)
start = wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3))
# ahead of the vehicle: a target straight behind it leaves the paper's steering a tie between turning left
# and right, which float32's rounding can break the other way (docs/conventions.md, 'Precision')
targets = np.random.default_rng(0).uniform((0.5, -1.0, -1.0), (1.0, 1.0, 1.0), (64, 3))
runs = [wingbeat.inputs(params, "target-seek", duration_s=3.0, target_m=tuple(x)) for x in targets]
inputs = jax.tree_util.tree_map(lambda *a: jnp.stack(a), *[r[0] for r in runs])
fly_many = jax.vmap(wingbeat.rollout, in_axes=(None, None, None, 0, None))

positions = {}
for precision in ("float64", "float32"):
    with wingbeat.precision_scope(precision):
        args = wingbeat.to_precision((plant, controller, start, inputs, runs[0][1]), precision)
        compiled = jax.jit(fly_many)
        jax.block_until_ready(compiled(*args))  # compiled once per precision
        begin = time.perf_counter()
        positions[precision] = np.asarray(compiled(*args).position)
    print(f"{precision}: {len(runs)} flights of 3 s in {1e3 * (time.perf_counter() - begin):.0f} ms")
gap = np.abs(positions["float64"] - positions["float32"]).max()
print(f"float32 against float64: positions within {1e3 * gap:.4f} mm")
