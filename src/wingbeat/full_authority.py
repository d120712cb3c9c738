"""A full-authority tunable-impedance controller: all five inputs, every direction (``full-authority``).

Designed on the stroke-averaged model (:mod:`wingbeat.averaged`), flown on either.  The authority
analysis (:mod:`wingbeat.authority`) shows that near hover TI commands five wrench components
independently, F_x, F_z, M_x, M_y and M_z, but not the lateral force F_y.  So, as a helicopter:

- position (world x, y, z): a velocity-limited PID per axis gives a desired world acceleration,
  plus gravity and the quadratic body drag (Eq 32) as feedforward;
- that force, seen in the heading frame, sets the body's F_x and F_z directly, and its sideways
  part sets the roll to tilt the lift into (roll > 0 tilts it towards -y);
- attitude: roll to that roll, pitch to the reference, yaw held at the start heading, each a PD
  (plus a slow I) on the moment about its body axis, with the body's own inertia and damping;
- allocation: the desired change of (F_x, F_z, M_x, M_y, M_z) from hover through the inverse of
  the averaged model's 5 x 5 Jacobian at the trim, u = u_trim + A dw; the command is clipped to the
  actuator box and the integrators stop while it is clipped (anti-windup).

It measures, as the paper's controller does, means over the last stroke cycle (the body shakes at
the 25 Hz wing beat), which lag the measurement by 1.5 ticks; a second-order observer per axis,
driven by the acceleration it commands, estimates positions, angles and their rates from them.
All gains are fields (floats: jax.grad and jax.vmap reach them); :func:`tune` documents how they
were chosen.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .controller import Measurement, Reference, stroke_average
from .averaged import WrenchMap, mean_wrench
from .params import Params
from .vehicle import Command

CHANNELS = (0, 2, 3, 4, 5)  # the wrench rows TI commands directly: F_x, F_z, M_x, M_y, M_z


class Gains(NamedTuple):
    """Closed-loop bandwidths and limits (rad/s, 1, m/s, rad); defaults from :func:`tune`."""

    pos_wn: float = 2.0       # horizontal position loop natural frequency
    pos_zeta: float = 0.9
    pos_ki: float = 0.5       # integral, as a fraction of wn^3
    lat_wn: float = 1.5       # sideways: slower, through the roll
    lat_zeta: float = 0.9
    lat_ki: float = 0.5
    v_max: float = 0.6        # horizontal speed limit
    z_wn: float = 3.0
    z_zeta: float = 0.9
    z_ki: float = 0.5
    vz_max: float = 0.8
    roll_wn: float = 12.0
    roll_zeta: float = 0.8
    pitch_wn: float = 20.0
    yaw_wn: float = 12.0
    att_zeta: float = 0.8     # pitch and yaw
    att_ki: float = 0.2       # attitude integral, as a fraction of wn^3
    roll_max: float = 0.3     # largest roll commanded
    i_radius: float = 0.05    # position errors integrate only within this of the target [m]
    fx_max: float = 0.3       # largest surge force demanded [weights]
    lift_min: float = 0.5     # lift demanded [weights]
    lift_max: float = 1.4
    mx_max: float = 0.3       # largest moments demanded [weight x R_0]
    my_max: float = 0.15
    mz_max: float = 0.3
    filter_wn: float = 30.0   # observer bandwidth, position
    angle_filter_wn: float = 40.0


class Estimate(NamedTuple):
    value: jnp.ndarray  # (6,) position [m], then roll, pitch, yaw [rad]
    rate: jnp.ndarray   # (6,) world velocity, then angle rates


class State(NamedTuple):
    past: jnp.ndarray      # the last stroke cycle's measurements (n, 6)
    estimate: Estimate
    integral: jnp.ndarray  # (6,) integrated position and attitude errors [m s, rad s]
    accel: jnp.ndarray     # (6,) the acceleration commanded last tick (the observer's input)
    command: jnp.ndarray   # (5,) the last command, where the allocation starts from
    diag: dict


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class FullAuthority:
    """The controller: its gains, the allocation and the body's constants (all pytree leaves)."""

    gains: Gains
    map: WrenchMap            # the averaged model's mean wrench over the actuator box
    mass: float
    g: float
    b_v: float
    inertia: jnp.ndarray      # (3,) body inertia [kg m^2]
    b_omega: float
    arm: float                # R_0, the unit of the moment limits [m]
    lower: jnp.ndarray        # (5,) the actuator box, inputs in authority.INPUTS order
    upper: jnp.ndarray
    dt: float
    window: int = dataclasses.field(metadata={"static": True})

    name = "full-authority"
    DIAGNOSTICS = {
        "estimated_velocity": ("m/s", "observer's world velocity"),
        "roll_command_deg": ("deg", "roll commanded to tilt the lift sideways"),
        "saturated": ("1", "the command was clipped to the actuator box"),
    }

    def init(self, trim: Command, start):
        start = jnp.asarray(start, float)
        value = jnp.concatenate([start, jnp.zeros(3)])
        diag = {"estimated_velocity": jnp.zeros(3), "roll_command_deg": jnp.zeros(()),
                "saturated": jnp.asarray(False)}
        u = jnp.concatenate([jnp.asarray(trim.k_rot, float), jnp.asarray(trim.psi_0, float),
                             jnp.asarray(trim.beta, float)[None]])
        return State(jnp.tile(value, (self.window, 1)), Estimate(value, jnp.zeros(6)), jnp.zeros(6), jnp.zeros(6),
                     u, diag)

    def diagnostics(self, state: State) -> dict:
        return state.diag

    def step(self, s: State, m: Measurement, ref: Reference):
        g = self.gains
        past, mean = stroke_average(s.past, m)
        est = _observe(self, s.estimate, mean, s.accel)
        position, velocity = est.value[:3], est.rate[:3]
        roll, pitch, yaw = est.value[3], est.value[4], est.value[5]

        # outer loop, in the heading frame (x ahead, y to the left, z up): a velocity-limited PID per
        # axis gives the acceleration wanted; gravity and the body drag (Eq 32) are fed forward
        c, sn = jnp.cos(yaw), jnp.sin(yaw)
        heading = jnp.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])  # world -> heading frame
        error = heading @ (ref.target - position)
        v = heading @ velocity
        wn = jnp.array([g.pos_wn, g.lat_wn, g.z_wn])
        zeta = jnp.array([g.pos_zeta, g.lat_zeta, g.z_zeta])
        kp, kd = (1 + 2 * zeta) * wn**2, (1 + 2 * zeta) * wn
        ki = jnp.array([g.pos_ki, g.lat_ki, g.z_ki]) * wn**3
        v_max = jnp.array([g.v_max, g.v_max, g.vz_max])
        v_ref = v_max * jnp.tanh(kp / kd * error / v_max)
        speed = jnp.linalg.norm(velocity)
        accel = kd * (v_ref - v) + ki * s.integral[:3] + self.b_v / self.mass * speed * v
        f = self.mass * (accel + jnp.array([0.0, 0.0, self.g]))

        # F_x and F_z directly; the sideways force by rolling the lift vector (roll > 0 tilts it to -y)
        roll_ref = jnp.clip(jnp.arctan2(-f[1], f[2]), -g.roll_max, g.roll_max)
        lift = f[2] / (jnp.cos(roll) * jnp.cos(pitch))
        surge = (f[0] - lift * jnp.sin(pitch) * jnp.cos(roll)) / jnp.cos(pitch)

        # attitude: PD + I on each body moment, with the body's inertia and damping (Eq 33)
        angle_error = jnp.stack([roll_ref - roll, ref.pitch - pitch, jnp.angle(jnp.exp(-1j * yaw))])
        att_wn = jnp.array([g.roll_wn, g.pitch_wn, g.yaw_wn])
        att_zeta = jnp.array([g.roll_zeta, g.att_zeta, g.att_zeta])
        j = self.inertia
        moment = (j * att_wn**2 * angle_error - jnp.maximum(2 * att_zeta * att_wn * j - self.b_omega, 0.0) * est.rate[3:]
                  + j * g.att_ki * att_wn**3 * s.integral[3:])

        # allocation: the inputs whose averaged wrench is the one wanted, within the box
        weight = self.mass * self.g
        moment_max = weight * self.arm * jnp.array([g.mx_max, g.my_max, g.mz_max])
        wanted = jnp.stack([jnp.clip(surge, -g.fx_max * weight, g.fx_max * weight),
                            jnp.clip(lift, g.lift_min * weight, g.lift_max * weight),
                            *jnp.clip(moment, -moment_max, moment_max)])
        u, saturated = _allocate(self, s.command, wanted)
        achieved = _channels(self, u)

        # what the observer is told the vehicle will do, and the integrators (stopped while clipped)
        body = jnp.stack([achieved[0], -jnp.sin(roll) * achieved[1], jnp.cos(roll) * achieved[1]]) / self.mass
        world = heading.T @ body
        next_accel = jnp.concatenate([world - jnp.array([0.0, 0.0, self.g]) - self.b_v / self.mass * speed * velocity,
                                      (achieved[2:] - self.b_omega * est.rate[3:]) / j])
        errors = jnp.concatenate([error, angle_error])
        near = jnp.concatenate([jnp.abs(error) < g.i_radius, jnp.ones(3, bool)])
        integral = jnp.where(saturated | ~near, s.integral, s.integral + errors * self.dt)
        diag = {"estimated_velocity": velocity, "roll_command_deg": jnp.degrees(roll_ref), "saturated": saturated}
        return State(past, est, integral, next_accel, u, diag), Command(u[:2], u[2:4], u[4])


def _channels(c: FullAuthority, u):
    """The averaged wrench's components F_x, F_z, M_x, M_y, M_z at inputs u."""
    return mean_wrench(c.map, u[:2], u[2:4], u[4])[jnp.array(CHANNELS)]


def _allocate(c: FullAuthority, u, wanted, iterations: int = 3):
    """Projected Newton on the averaged wrench map from the last command: u with _channels(u) = wanted.

    Each step solves the 5 x 5 linearisation and clips to the actuator box; whether the last step
    was clipped is returned (the integrators then hold)."""
    clipped = jnp.zeros((), bool)
    inset = 1e-3 * (c.upper - c.lower)  # the map's slope just inside the box: at its edge it is one-sided
    for _ in range(iterations):
        jac = jax.jacfwd(lambda v: _channels(c, v))(jnp.clip(u, c.lower + inset, c.upper - inset))
        step = u + jnp.linalg.solve(jac, wanted - _channels(c, u))
        u = jnp.clip(step, c.lower, c.upper)
        clipped = jnp.any(jnp.abs(u - step) > 1e-12 * (c.upper - c.lower))
    return u, clipped


def _observe(c: FullAuthority, est: Estimate, mean, accel) -> Estimate:
    """Predict one tick with the commanded acceleration, correct with the stroke mean (1.5 ticks old)."""
    dt = c.dt
    value = est.value + dt * est.rate + 0.5 * dt**2 * accel
    rate = est.rate + dt * accel
    lag = 0.5 * (c.window - 1) * dt
    innovation = mean - (value - lag * rate)
    innovation = innovation.at[3:].set(jnp.angle(jnp.exp(1j * innovation[3:])))
    wn = jnp.concatenate([jnp.full(3, c.gains.filter_wn), jnp.full(3, c.gains.angle_filter_wn)])
    return Estimate(value + 2 * wn * dt * innovation, rate + wn**2 * dt * innovation)


def full_authority(params: Params, gains: Gains | None = None) -> FullAuthority:
    """The controller for these parameters (the factory ``--controller full-authority`` calls)."""
    import math

    from .controller import samples_per_cycle

    from .averaged import wrench_map

    c, b = params.controller, params.body
    psi0, beta = math.radians(c.psi0_max_deg), math.radians(c.beta_max_deg)
    lower = np.array([c.k_min, c.k_min, -psi0, -psi0, -beta])
    upper = np.array([c.k_max, c.k_max, psi0, psi0, beta])
    return FullAuthority(gains or Gains(), wrench_map(params), b.m_body, params.environment.g, b.b_v,
                         jnp.asarray([b.J_xx, b.J_yy, b.J_zz]), b.b_omega, b.R_0, jnp.asarray(lower),
                         jnp.asarray(upper), 1.0 / c.rate_hz, samples_per_cycle(params) * c.average_cycles)
