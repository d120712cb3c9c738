"""Many noisy flights at once: the pure rollout, vmapped over seeds (Section 7.4 in a few lines)."""

import jax
import jax.numpy as jnp
import numpy as np

import wingbeat

params = wingbeat.load_params()
plant, trim, vehicle = wingbeat.hover(params)  # the vehicle hovering trimmed at the origin
controller = wingbeat.get_controller("mahjoubi2012", params)
start = wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3))

seeds = range(8)
runs = [wingbeat.inputs(params, "target-seek", duration_s=4.0, noise_pos_mm=2.0, noise_ang_deg=1.0, seed=s)
        for s in seeds]
inputs = jax.tree_util.tree_map(lambda *a: jnp.stack(a), *[r[0] for r in runs])
impulse = runs[0][1]

fly_many = jax.jit(jax.vmap(wingbeat.rollout, in_axes=(None, None, None, 0, None)))
record = fly_many(plant, controller, start, inputs, impulse)   # every field: (flights, ticks, ...)

error = np.linalg.norm(np.asarray(record.position[:, -1]) - np.array([1.0, 1.0, 1.0]), axis=-1)
print("distance from the target after 4 s, per seed [m]:", np.round(error, 3).tolist())
