"""A plain PD cascade for wingbeat, written outside the package with the public API only.

Fly it from Python (``wingbeat.fly(params, "target-seek", controller=make_controller(params))``) or
from the command line, run in this folder:

    wingbeat fly target-seek --controller pd_controller:make_controller --out pd-flight/

Every tick it low-passes what it measures over about one stroke (the body shakes at the 25 Hz wing
beat), then commands, around the hover trim:

- stiffness k_rot (both wings) from the altitude error: a stiffer joint lifts less;
- stroke bias beta from the pitch error (PD), as the paper's Section 6.1 does with PI;
- set points psi_0: a common part from the error along the body axis (psi_0 < 0 thrusts forwards)
  and a differential part that turns the nose towards the target.

All fields are gains (floats), so the controller is a pytree: jax.grad and jax.vmap reach them.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

import wingbeat


class PDState(NamedTuple):
    position: jnp.ndarray  # filtered position [m]
    velocity: jnp.ndarray  # filtered world velocity [m/s]
    angles: jnp.ndarray    # filtered roll, pitch, yaw [rad]
    rates: jnp.ndarray     # filtered rates of the angles [rad/s]
    trim: wingbeat.Command


class PDCascade(NamedTuple):
    dt: float                 # control period [s]
    filter_s: float = 0.04    # low-pass time constant [s], about one stroke
    k_per_m: float = 1.5e-2   # stiffness per metre of altitude error [N m/rad / m]
    k_per_mps: float = 1.0e-2  # stiffness per m/s of climb rate
    beta_per_rad: float = 3.0   # stroke bias per rad of pitch error
    beta_per_radps: float = 0.3  # stroke bias per rad/s of pitch rate
    psi_per_m: float = 0.3       # common set point per metre of error along the body axis [rad/m]
    psi_per_mps: float = 0.3     # per m/s of speed along it
    turn_per_rad: float = 0.4    # differential set point per rad of heading error
    turn_per_radps: float = 0.1  # per rad/s of yaw rate
    turn_radius: float = 0.05    # no turning within this horizontal distance of the target [m]

    def init(self, trim: wingbeat.Command, start) -> PDState:
        return PDState(jnp.asarray(start, float), jnp.zeros(3), jnp.zeros(3), jnp.zeros(3), trim)

    def step(self, s: PDState, m: wingbeat.Measurement, ref: wingbeat.Reference):
        a = self.dt / (self.filter_s + self.dt)
        position = s.position + a * (m.position - s.position)
        velocity = s.velocity + a * ((position - s.position) / self.dt - s.velocity)
        angle_step = jnp.angle(jnp.exp(1j * (m.angles - s.angles)))  # yaw wraps
        angles = s.angles + a * angle_step
        rates = s.rates + a * ((angles - s.angles) / self.dt - s.rates)
        roll, pitch, yaw = angles

        error = ref.target - position
        k_rot = s.trim.k_rot - self.k_per_m * error[2] + self.k_per_mps * velocity[2]
        beta = s.trim.beta - self.beta_per_rad * (ref.pitch - pitch) + self.beta_per_radps * rates[1]

        axis = jnp.stack([jnp.cos(yaw), jnp.sin(yaw)])
        distance = jnp.hypot(error[0], error[1])
        heading = jnp.angle(jnp.exp(1j * (jnp.arctan2(error[1], error[0]) - yaw)))
        turning = jnp.clip(distance / self.turn_radius - 1.0, 0.0, 1.0)  # fades out near the target
        turn = turning * self.turn_per_rad * heading - self.turn_per_radps * rates[2]
        ahead = jnp.where(turning > 0, jnp.maximum(jnp.cos(heading), 0.0), 1.0)  # no thrust while facing away
        forward = self.psi_per_m * (error[:2] @ axis) * ahead - self.psi_per_mps * (velocity[:2] @ axis)
        common = s.trim.psi_0 - forward
        psi_0 = jnp.stack([common[0] + turn, common[1] - turn])
        return PDState(position, velocity, angles, rates, s.trim), wingbeat.Command(k_rot, psi_0, beta)


def make_controller(params) -> PDCascade:
    """The factory ``wingbeat fly --controller pd_controller:make_controller`` calls."""
    return PDCascade(dt=1.0 / params.controller.rate_hz)


if __name__ == "__main__":
    params = wingbeat.load_params()
    flight = wingbeat.fly(params, "target-seek", controller=make_controller(params))
    s = flight.summary
    print(f"PD cascade, target-seek to {s['target_m']}: final error {s['final_error_m']:.3f} m, "
          f"arrival {s['arrival_time_s']} s, crashed: {s['crashed']}")
    flight.plot("pd_target_seek.png")
