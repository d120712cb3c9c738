"""A full-authority tunable-impedance controller: all five inputs, every direction (``full-authority``).

Designed on the stroke-averaged model (:mod:`wingbeat.analysis.averaged`), flown on either.  The authority
analysis (:mod:`wingbeat.analysis.authority`) shows that near hover TI commands five wrench components
independently, F_x, F_z, M_x, M_y and M_z, but not the lateral force F_y.  So, as a helicopter:

- position, in the heading frame (ahead, left, up): a velocity-limited PID per axis gives the
  acceleration wanted, with gravity and the quadratic body drag (Eq 32) fed forward;
- that force sets the body's F_x and F_z directly, and its sideways part sets the roll that tilts
  the lift into it (roll > 0 tilts it towards -y);
- attitude: roll to that roll, pitch to the reference, yaw held at the start heading, each a PD on
  the moment about its body axis that places the poles of J theta'' + b_omega theta' (Eq 33);
- allocation (:func:`_allocate`), by priority, on the averaged model's wrench map: lift and roll
  moment from the two stiffnesses (each wing's lift inverted exactly; the roll share limited to
  what both wings can give at that lift), then F_x, M_y and M_z from the set points and the stroke
  bias; the command stays in the actuator box and the integrators hold while anything is clipped.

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

from ..analysis.authority import harmonic_basis
from ..analysis.averaged import (WrenchMap, averaged_plant, fly_averaged, hover_state, mean_wrench, rollout_averaged,
                                 wing_coefficients, wrench_map)
from ..params import Params
from ..physics.body import _multiply, quaternion_zxy
from ..physics.vehicle import Command
from ..sim.plant import flight_state, rollout
from ..sim.scenario_config import make_scenario
from ..sim.scenarios import flight_inputs
from ..sim.trim import flight_setup, hover_command, initial_vehicle, plant
from .protocol import Measurement, Reference, samples_per_cycle, scheme_of, stroke_average

CHANNELS = (0, 2, 3, 4, 5)  # the wrench rows TI commands directly: F_x, F_z, M_x, M_y, M_z


class FullAuthorityGains(NamedTuple):
    """Closed-loop bandwidths and limits (rad/s, 1, m/s, rad); defaults from :func:`tune`."""

    pos_wn: float = 2.0       # horizontal position loop natural frequency
    pos_zeta: float = 0.9
    pos_ki: float = 0.5       # integral, as a fraction of wn^3
    lat_wn: float = 1.0       # sideways: slower, through the roll
    lat_zeta: float = 0.7
    lat_ki: float = 0.5
    v_max: float = 0.6        # horizontal speed limit
    z_wn: float = 3.0
    z_zeta: float = 0.9
    z_ki: float = 0.5
    vz_max: float = 0.8
    roll_wn: float = 22.0
    roll_zeta: float = 0.8
    pitch_wn: float = 20.0
    yaw_wn: float = 12.0
    att_zeta: float = 0.8     # pitch and yaw
    att_ki: float = 0.0       # attitude integral, as a fraction of wn^3 (none: it winds up in a roll)
    roll_max: float = 0.15    # largest roll commanded
    i_radius: float = 0.05    # position errors integrate only within this of the target [m]
    fx_max: float = 0.2       # largest surge force demanded [weights]
    lift_min: float = 0.5     # lift demanded [weights]
    lift_max: float = 1.4
    mx_max: float = 0.5       # largest moments demanded [weight x R_0]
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

    gains: FullAuthorityGains
    map: WrenchMap            # the averaged model's mean wrench over the actuator box
    mass: float
    g: float
    b_v: float
    inertia: jnp.ndarray      # (3,) body inertia [kg m^2]
    b_omega: float
    arm: float                # R_0, the unit of the moment limits [m]
    arm_roll: float           # roll moment per unit of lift moved from the right wing to the left [m]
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
        u = self.inputs(trim)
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
        u, saturated = self.allocate(s.command, wanted)
        achieved = self.channels(u)

        # what the observer is told the vehicle will do, and the integrators (stopped while clipped)
        body = jnp.stack([achieved[0], -jnp.sin(roll) * achieved[1], jnp.cos(roll) * achieved[1]]) / self.mass
        world = heading.T @ body
        next_accel = jnp.concatenate([world - jnp.array([0.0, 0.0, self.g]) - self.b_v / self.mass * speed * velocity,
                                      (achieved[2:] - self.b_omega * est.rate[3:]) / j])
        errors = jnp.concatenate([error, angle_error])
        near = jnp.concatenate([jnp.abs(error) < g.i_radius, jnp.ones(3, bool)])
        integral = jnp.where(saturated | ~near, s.integral, s.integral + errors * self.dt)
        diag = {"estimated_velocity": velocity, "roll_command_deg": jnp.degrees(roll_ref), "saturated": saturated}
        return State(past, est, integral, next_accel, u, diag), self.command(u)

    # the actuators, as the cascade above sees them (wingbeat.control.split_cycle replaces these four)
    def inputs(self, trim: Command):
        """The five inputs, in authority.INPUTS order, of a command."""
        return jnp.concatenate([jnp.asarray(trim.k_rot, float), jnp.asarray(trim.psi_0, float),
                                jnp.asarray(trim.beta, float)[None]])

    def allocate(self, u, wanted):
        return _allocate(self, u, wanted)

    def channels(self, u):
        return _channels(self, u)

    def command(self, u) -> Command:
        return Command(u[:2], u[2:4], u[4])


def _channels(c: FullAuthority, u):
    """The averaged wrench's components F_x, F_z, M_x, M_y, M_z at inputs u."""
    return mean_wrench(c.map, u[:2], u[2:4], u[4])[jnp.array(CHANNELS)]


def _lift(c: FullAuthority, k_rot, psi_0, beta):
    """One wing's mean lift (the same for either wing: the mirror keeps F_z)."""
    return wing_coefficients(c.map, k_rot, psi_0)[2] @ harmonic_basis(beta)


def _stiffness_for(c: FullAuthority, lift, k, psi_0, beta, iterations: int = 4):
    """The stiffness whose mean lift is ``lift`` (lift falls monotonically with k_rot): Newton in 1/k."""
    lo, hi = c.lower[0], c.upper[0]
    x = 1.0 / k
    for _ in range(iterations):
        value, slope = jax.jvp(lambda y: _lift(c, 1.0 / y, psi_0, beta), (x,), (jnp.ones_like(x),))
        x = jnp.clip(x + (lift - value) / jnp.where(slope > 0, slope, 1e-300), 1.0 / hi, 1.0 / lo)
    return 1.0 / x


def _allocate(c: FullAuthority, u, wanted):
    """Inputs for the wanted (F_x, F_z, M_x, M_y, M_z), within the box, by priority.

    Lift and roll moment come from the stiffnesses, each wing's lift being (F_z +- M_x / arm) / 2:
    the roll share is first limited to what both wings can add and take away at that total lift,
    and each stiffness is then the exact inverse of its wing's lift on the map.  F_x, M_y and M_z
    come from the set points and the stroke bias: Newton on the map's 3 x 3 Jacobian, clipped.
    Returns u and whether anything had to give (the integrators then hold)."""
    k, psi, beta = u[:2], u[2:4], u[4]
    lift_total = wanted[1] - c.map.offset[2]
    ends = jnp.stack([jnp.stack([_lift(c, c.upper[0], p, beta), _lift(c, c.lower[0], p, beta)]) for p in psi])
    half = 0.5 * lift_total
    share = 0.5 * wanted[2] / c.arm_roll
    room = jnp.maximum(jnp.minimum(jnp.min(ends[:, 1]) - half, half - jnp.max(ends[:, 0])), 0.0)
    limited = jnp.clip(share, -room, room)
    k = jnp.stack([_stiffness_for(c, half + limited, k[0], psi[0], beta),
                   _stiffness_for(c, half - limited, k[1], psi[1], beta)])

    rows = jnp.array([0, 3, 4])  # F_x, M_y, M_z of the wanted channels
    inset = 1e-3 * (c.upper[2:] - c.lower[2:])

    def thrust(v):
        return _channels(c, jnp.concatenate([k, v]))[rows]

    v = jnp.concatenate([psi, beta[None]])
    clipped = jnp.abs(limited - share) > 1e-12 * jnp.abs(share) + 1e-15
    for _ in range(2):
        jac = jax.jacfwd(thrust)(jnp.clip(v, c.lower[2:] + inset, c.upper[2:] - inset))
        step = v + _solve3(jac, wanted[rows] - thrust(v))
        v = jnp.clip(step, c.lower[2:], c.upper[2:])
    clipped = clipped | jnp.any(jnp.abs(v - step) > 1e-9 * (c.upper[2:] - c.lower[2:]))
    return jnp.concatenate([k, v]), clipped


def _solve3(a, b):
    """a x = b for a 3 x 3 system, by the inverse's closed form (columns a1 x a2, a2 x a0, a0 x a1 over
    the determinant): elementwise in a batch of flights, where LU pivots flight by flight."""
    c = jnp.cross(a[1], a[2]), jnp.cross(a[2], a[0]), jnp.cross(a[0], a[1])
    det = (a[0] * c[0]).sum()
    return (c[0] * b[0] + c[1] * b[1] + c[2] * b[2]) / det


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


def full_authority(params: Params, gains: FullAuthorityGains | None = None) -> FullAuthority:
    """The controller for these parameters (the factory ``--controller full-authority`` calls)."""
    import math

    c, b = params.controller, params.body
    psi0, beta = math.radians(c.psi0_max_deg), math.radians(c.beta_max_deg)
    lower = np.array([c.k_min, c.k_min, -psi0, -psi0, -beta])
    upper = np.array([c.k_max, c.k_max, psi0, psi0, beta])
    m = wrench_map(params)
    trim = flight_setup(params).trim
    slope = jax.jacfwd(lambda k: mean_wrench(m, jnp.stack([k, trim.k_rot]), jnp.full(2, trim.psi_0), trim.beta))(trim.k_rot)
    arm_roll = float(slope[3] / slope[2])  # dM_x / dF_z when the left wing alone stiffens
    return FullAuthority(gains or FullAuthorityGains(), m, b.m_body, params.environment.g, b.b_v,
                         jnp.asarray(b.inertia_diagonal), b.b_omega, b.R_0, arm_roll, jnp.asarray(lower),
                         jnp.asarray(upper), 1.0 / c.rate_hz, samples_per_cycle(params) * c.average_cycles)


def directions(radius: float = 1.2) -> np.ndarray:
    """The 26 directions of a 3 x 3 x 3 grid less its centre, scaled to ``radius`` (the acceptance set)."""
    grid = np.array([(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1) if (x, y, z) != (0, 0, 0)], float)
    return radius * grid / np.linalg.norm(grid, axis=1, keepdims=True)


def seek_scores(rec, targets, dt: float) -> dict:
    """Per flight of a batched target seek: arrival (first time after which it stays within 5 cm, inf if it
    does not) and the largest error from 6 s to the end."""
    t = np.arange(rec.position.shape[1]) * dt
    err = np.linalg.norm(rec.position - np.asarray(targets)[:, None], axis=-1)
    outside = err >= 0.05
    last = np.where(outside.any(1), outside.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    arrival = np.where(last == len(t) - 1, np.inf, t[np.minimum(last + 1, len(t) - 1)])
    return {"arrival_s": arrival, "held_m": err[:, t >= 6.0 - 1e-9].max(axis=1), "crashed": rec.crash[:, -1] != 0}


def hover_roll(params: Params, controller, roll_deg: float = 2.0, duration_s: float = 3.0, averaged: bool = False):
    """Hovering at the origin, started with ``roll_deg`` of roll (full model, or the averaged one): Record."""
    s = flight_setup(params, scheme_of(controller))
    start = hover_state(s) if averaged else initial_vehicle(s, (0.0, 0.0, 0.0))
    q = _multiply(quaternion_zxy(jnp.radians(roll_deg), 0.0, 0.0), jnp.asarray(start.body.attitude))
    start = start._replace(body=start.body._replace(attitude=q))
    inputs = flight_inputs(s, make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=duration_s))
    run = rollout_averaged if averaged else rollout
    vehicle = averaged_plant(params, s) if averaged else plant(s)
    return jax.jit(run)(vehicle, controller, flight_state(controller, start, hover_command(s), jnp.zeros(3)),
                        inputs).numpy()


def roll_scores(rec, dt: float) -> dict:
    """Hover-roll outcomes: the largest |roll| from 1 s on [deg] and the largest distance from the start [m]."""
    t = np.arange(len(rec.crash)) * dt
    return {"roll_after_1s_deg": float(np.degrees(np.abs(rec.angles[t >= 1.0 - 1e-9, 0]).max())),
            "displacement_m": float(np.linalg.norm(rec.position - rec.position[0], axis=1).max())}


def tuning_score(seek: dict, roll: dict) -> float:
    """The tuning's score of :func:`seek_scores` and :func:`roll_scores` (see :func:`tune`); lower is better."""
    return float(np.minimum(seek["arrival_s"], 10.0).max() + 1e4 * np.maximum(seek["held_m"].max() - 0.02, 0.0)
                 + 10 * roll["roll_after_1s_deg"] + 100 * roll["displacement_m"] + 1000 * seek["crashed"].any())


def grid_search(grid: dict, base, evaluate, log=print):
    """The gains of ``base`` with each combination of ``grid``'s values; ``evaluate(gains)`` gives
    (:func:`seek_scores`, :func:`roll_scores`) for them.  Returns the best gains and every point's
    (score, values, latest arrival, largest late error, hover roll after 1 s, its drift)."""
    import itertools

    results = []
    for values in itertools.product(*grid.values()):
        point = dict(zip(grid, values))
        seek, roll = evaluate(base._replace(**point))
        score = tuning_score(seek, roll)
        results.append((score, point, float(seek["arrival_s"].max()), float(seek["held_m"].max()),
                        roll["roll_after_1s_deg"], roll["displacement_m"]))
        log(f"{point}: score {score:.3f} (latest arrival {seek['arrival_s'].max():.2f} s, held within "
            f"{100 * seek['held_m'].max():.2f} cm; hover roll {roll['roll_after_1s_deg']:.3f} deg after 1 s, "
            f"{100 * roll['displacement_m']:.2f} cm)")
    best = min(results, key=lambda r: r[0])
    return base._replace(**best[1]), results


TUNING_GRID = {"roll_wn": (14.0, 18.0, 22.0), "roll_zeta": (0.6, 0.8, 1.0), "lat_wn": (1.0, 1.2)}


def tune(params: Params, grid: dict | None = None, base: FullAuthorityGains | None = None, log=print) -> tuple[FullAuthorityGains, list]:
    """The documented tuning: a grid over the sideways loop's gains, each point scored on the averaged
    model by the 26-direction target seek at 1.2 m (7 s flights, the target requested at 1 s).

    Score: the latest arrival within 5 cm, plus 100 s per centimetre that any flight strays past 2 cm
    after 6 s, plus 10 s per degree of roll left after 1 s and 1 s per centimetre of drift in the
    2 deg hover-roll test, plus 1000 s for a crash; the lowest wins.  Deterministic: no noise, one batched,
    compiled call per grid point (the gains are traced: one compilation in all)."""
    targets = directions()
    scenarios = [make_scenario(name="target-seek", target_m=tuple(x), duration_s=7.0) for x in targets]
    dt = 1.0 / params.controller.rate_hz

    def evaluate(gains):
        controller = full_authority(params, gains)
        return (seek_scores(fly_averaged(params, scenarios, controller), targets, dt),
                roll_scores(hover_roll(params, controller, averaged=True), dt))

    return grid_search(TUNING_GRID if grid is None else grid, FullAuthorityGains() if base is None else base, evaluate, log)


if __name__ == "__main__":  # python -m wingbeat.control.full_authority: the tuning, reproduced
    import time

    from ..params import load_params

    begin = time.perf_counter()
    best, _ = tune(load_params())
    print(f"best: {', '.join(f'{k}={getattr(best, k)}' for k in TUNING_GRID)} ({time.perf_counter() - begin:.0f} s)")
