"""Setting up flights: integrator steps, the plant, and the hover trim every flight starts from.

Flights run in :func:`wingbeat.plant.rollout`: 100 Hz control ticks, and inside each, with the
command held, fixed steps of ``vehicle.multirate_step``: both wing pitches by classical RK4 at
``numerics.flight_steps_per_cycle`` steps per stroke (at least the wing model's stable count,
``wing.stable_steps``), the body by classical RK4 at ``numerics.wing_substeps`` times that step,
and the actuator lags exactly.  Both steps divide the control period and the stroke cycle.

A flight starts hovering at rest at ``start`` facing +x, trimmed: both joints at the stiffness
whose lift carries the weight, the stroke bias that cancels the mean pitch moment, the wings in
their periodic pitch motion, and the controller's integrators holding that trim.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from scipy.optimize import brentq, root

from .body import BodyState, euler_zxy, quaternion_zxy, rotation_matrix
from .controller import ControllerModel, controller_model, samples_per_cycle
from .errors import InputError
from .params import Params
from .plant import Limits, Plant
from .vehicle import (Command, VehicleModel, VehicleState, flatten, mean_wrench_at_trim, multirate_step, unflatten,
                      vehicle_model)
from .wing import cycle_history_jit, periodic_state_jit, stable_steps, wing_model

class Setup(NamedTuple):
    vehicle: VehicleModel
    controller: ControllerModel
    steps_per_tick: int   # body steps per control tick
    substeps: int         # wing steps per body step
    samples: int          # control samples per stroke cycle
    window: int           # control samples the measurements are averaged over
    trim: "Trim | None"
    crash_cos_tilt: float


class Trim(NamedTuple):
    """The hover trim and the periodic hovering state at the origin (phase 0 of a stroke)."""

    k_rot: float       # both joints [N m/rad]
    beta: float        # stroke bias [rad]
    psi_0: float       # both set points [rad]: cancels the mean surge force of a biased stroke
    state: VehicleState
    residual: float    # largest mean heave or surge acceleration [m/s^2] or pitch rate [rad/s] left


class Samples(NamedTuple):
    """Per RK4 step of an open-loop run."""

    position: jnp.ndarray
    velocity: jnp.ndarray  # world frame
    angles: jnp.ndarray    # roll, pitch, yaw
    rates: jnp.ndarray


def _open_loop(vm: VehicleModel, state: VehicleState, command: Command, h, n: int, substeps: int):
    def substep(st, i):
        b = unflatten(st).body
        sample = Samples(b.position, rotation_matrix(b.attitude) @ b.velocity, jnp.stack(euler_zxy(b.attitude)), b.rates)
        return multirate_step(vm, i * h, st, h, substeps, command), sample

    end, samples = lax.scan(substep, flatten(state), jnp.arange(n))
    return unflatten(end), samples


_open_loop_jit = jax.jit(_open_loop, static_argnames=("n", "substeps"))


def open_loop(s: Setup, state: VehicleState, command: Command, cycles: int) -> tuple[VehicleState, Samples]:
    """Whole stroke cycles from t = 0 with the actuators commanded to ``command`` and no controller.

    One sample per body step."""
    n = cycles * s.samples * s.steps_per_tick
    return _open_loop_jit(s.vehicle, state, command, s.controller.dt / s.steps_per_tick, n=n, substeps=s.substeps)


def _wing_trim(params: Params, steps: int):
    """Wings alone: the stiffness whose mean lift carries the weight, the bias that zeroes the mean pitch moment."""
    c, n = params.controller, params.numerics
    vm, wm = vehicle_model(params), wing_model(params)

    def periodic(k):
        return periodic_state_jit(wm, k, 0.0, steps=steps, max_cycles=n.max_cycles, tol=n.periodic_tol)

    def excess_lift(k):
        return 2 * float(periodic(k).mean_lift) - params.weight

    lift_min, lift_max = excess_lift(c.k_max), excess_lift(c.k_min)
    if not (lift_min <= 0 <= lift_max):
        raise InputError(
            f"controller: cannot hover: two wings lift {(lift_min + params.weight) / params.weight:.3f} to "
            f"{(lift_max + params.weight) / params.weight:.3f} body weights over k_rot in "
            f"[controller.k_min, controller.k_max] = [{c.k_min}, {c.k_max}]")
    k_trim = brentq(excess_lift, c.k_min, c.k_max, xtol=1e-12, rtol=1e-12)
    state = periodic(k_trim).state
    _, phi, psi, _, f = cycle_history_jit(wm, k_trim, 0.0, state, steps=steps)

    def pitch_moment(beta):
        return float(mean_wrench_at_trim(vm, phi + beta, psi, f.lift, f.thrust)[1][1])

    b_max = math.radians(c.beta_max_deg)
    if pitch_moment(-b_max) * pitch_moment(b_max) > 0:
        raise InputError(f"controller.beta_max_deg: no stroke bias within +-{c.beta_max_deg} deg trims the pitch moment")
    return k_trim, brentq(pitch_moment, -b_max, b_max, xtol=1e-12), state


def _periodic_hover(s: Setup, command: Command, wing_state, passes: int = 5):
    """Periodic hovering at the origin under ``command``.

    The wing beat shakes the body at 25 Hz, so a body at rest at a stroke reversal would drift.
    Each pass runs one open-loop cycle and starts the next from where it ended, shifted so that the
    cycle means of position, world velocity and attitude are zero (the rates, being damped, settle
    by themselves).  Returns the state and what still drifts over the last cycle: the mean world
    acceleration and the mean rates of (roll, pitch, yaw).
    """
    q = jnp.array([1.0, 0.0, 0.0, 0.0])
    body = BodyState(jnp.zeros(3), jnp.zeros(3), q, jnp.zeros(3))
    state = VehicleState(body, wing_state[0] * jnp.ones(2), wing_state[1] * jnp.ones(2), command.k_rot,
                         command.psi_0, command.beta)
    period = s.samples * s.controller.dt
    for _ in range(passes):
        end, smp = open_loop(s, state, command, 1)
        rot = rotation_matrix(end.body.attitude)
        angles = jnp.stack(euler_zxy(end.body.attitude))
        drift = jnp.concatenate([(rot @ end.body.velocity - smp.velocity[0]) / period,
                                 (angles - smp.angles[0]) / period])
        q = quaternion_zxy(*(angles - smp.angles.mean(axis=0)))
        velocity = rotation_matrix(q).T @ (rot @ end.body.velocity - smp.velocity.mean(axis=0))
        body = BodyState(end.body.position - smp.position.mean(axis=0), velocity, q, end.body.rates)
        state = end._replace(body=body)
    return state, drift


def hover_trim(s: Setup, params: Params) -> Trim:
    """Stiffness, stroke bias and common set point with zero mean heave, surge and pitch acceleration.

    Starts from the wings-alone trim and corrects it on the whole vehicle, whose 25 Hz shaking
    rectifies part of the large in-stroke forces into the means (scipy ``root``).
    """
    steps = s.samples * s.steps_per_tick * s.substeps  # wing steps per stroke
    k0, beta0, wing_state = _wing_trim(params, steps)
    scale = np.array([1e-3, 1.0, 1.0])

    def command(x):
        k, beta, psi0 = x * scale
        return Command(k * jnp.ones(2), psi0 * jnp.ones(2), jnp.asarray(beta))

    def residual(x):
        _, drift = _periodic_hover(s, command(x), wing_state)
        return np.asarray(drift)[[2, 0, 4]]

    sol = root(residual, np.array([k0, beta0, 0.0]) / scale, method="hybr", options={"xtol": 1e-10})
    k, beta, psi0 = sol.x * scale
    c = params.controller
    if not (sol.success and c.k_min <= k <= c.k_max and abs(beta) <= math.radians(c.beta_max_deg)
            and abs(psi0) <= math.radians(c.psi0_max_deg)):
        raise InputError(f"controller: no hover trim within the actuator limits (found k_rot={k:.4g}, "
                         f"beta={math.degrees(beta):.3g} deg, psi_0={math.degrees(psi0):.3g} deg: {sol.message})")
    state, _ = _periodic_hover(s, command(sol.x), wing_state)
    return Trim(float(k), float(beta), float(psi0), state, float(np.abs(residual(sol.x)).max()))


def setup(params: Params, trimmed: bool = True) -> Setup:
    """Models, step and hover trim for flights with these parameters (the trim takes about a second).

    ``trimmed=False`` skips the trim, for open-loop studies of a vehicle that cannot hover."""
    vm = vehicle_model(params)
    samples = samples_per_cycle(params)
    steps_cycle = stable_steps(vm.wing, params.controller.k_max, params.numerics.flight_steps_per_cycle)
    substeps = params.numerics.wing_substeps
    wing_steps_per_tick = math.ceil(steps_cycle / samples)
    untrimmed = Setup(vm, controller_model(params), math.ceil(wing_steps_per_tick / substeps), substeps, samples,
                      samples * params.controller.average_cycles, None, math.cos(math.radians(params.controller.crash_tilt_deg)))
    return untrimmed._replace(trim=hover_trim(untrimmed, params)) if trimmed else untrimmed


def step_sizes(s: Setup) -> dict:
    """The integrator's steps: the wing pitch's (``step_s``) and the body's, each also per stroke."""
    body = s.controller.dt / s.steps_per_tick
    return {"step_s": body / s.substeps, "steps_per_cycle": s.steps_per_tick * s.substeps * s.samples,
            "body_step_s": body, "body_steps_per_cycle": s.steps_per_tick * s.samples}


def hover_command(s: Setup) -> Command:
    t = s.trim
    return Command(t.k_rot * jnp.ones(2), t.psi_0 * jnp.ones(2), jnp.asarray(t.beta))


def initial_vehicle(s: Setup, start) -> VehicleState:
    """The trimmed vehicle hovering at ``start`` (world position [m]) facing +x."""
    body = s.trim.state.body._replace(position=s.trim.state.body.position + jnp.asarray(start, float))
    return s.trim.state._replace(body=body)


def plant(s: Setup) -> Plant:
    """The open plant: vehicle model, actuator limits (``controller.k_min`` ... ``beta_max_deg``) and steps."""
    c = s.controller
    return Plant(s.vehicle, Limits(c.k_min, c.k_max, c.psi0_max, c.beta_max), c.dt, s.crash_cos_tilt,
                 s.steps_per_tick, s.substeps)
