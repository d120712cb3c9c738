"""A flight flown in pieces with `wingbeat.advance`, each from where the last one ended: look at the
vehicle (or change its target) between pieces, and get the flight one `rollout` would have flown."""

import jax
import jax.numpy as jnp
import numpy as np

import wingbeat

params = wingbeat.load_params()
plant, trim, vehicle = wingbeat.hover(params)
controller = wingbeat.get_controller("mahjoubi2012", params)
start = wingbeat.with_sensors(plant, wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3)))
inputs, impulse = wingbeat.inputs(params, "target-seek", duration_s=0.79)  # 80 ticks: 5 pieces of 16

piece = jax.jit(wingbeat.advance)  # one compiled piece, called for every piece
flight, records = start, []
for first in range(0, 80, 16):
    flight, rec = piece(plant, controller, flight, float(first), wingbeat.Inputs(*(a[first:first + 16] for a in inputs)),
                        impulse)
    records.append(rec)
    print(f"t = {(first + 16) * plant.dt:.2f} s: altitude {float(flight.vehicle.body.position[2]) * 100:.2f} cm")

pieces = np.concatenate([np.asarray(r.position) for r in records])
whole = np.asarray(jax.jit(wingbeat.rollout)(plant, controller, start, inputs, impulse).position)
print("the pieces fly the rollout's flight:", bool(np.allclose(pieces, whole, rtol=0, atol=1e-12)))
