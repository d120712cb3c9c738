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

from . import cache
from .body import BodyState, euler_zxy, quaternion_zxy, rotation_matrix
from .controller import ControllerModel, controller_model, samples_per_cycle
from .errors import InputError
from .params import Params
from .plant import Limits, Plant
from .vehicle import (Command, VehicleModel, VehicleState, flatten, mean_wrench_at_trim, multirate_step, unflatten,
                      vehicle_model)
from .wing import cycle_history, periodic_state, stable_steps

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


def _bracketed_newton(f, lo, hi, xtol, iters: int = 100):
    """A root of the scalar ``f`` in [lo, hi], where f(lo) and f(hi) differ in sign.

    Newton steps with a forward-mode derivative; bisection whenever a step would leave the
    bracket, which shrinks around the root at every evaluation."""
    f_lo = f(lo)

    def cond(c):
        _, _, _, dx, n = c
        return (jnp.abs(dx) > xtol) & (n < iters)

    def body(c):
        x, lo, hi, _, n = c
        v, d = jax.jvp(f, (x,), (jnp.ones_like(x),))
        below = jnp.sign(v) == jnp.sign(f_lo)
        lo, hi = jnp.where(below, x, lo), jnp.where(below, hi, x)
        step = x - v / d
        new = jnp.where((step > lo) & (step < hi), step, 0.5 * (lo + hi))  # a NaN step bisects too
        return new, lo, hi, new - x, n + 1

    x0 = 0.5 * (lo + hi)
    return lax.while_loop(cond, body, (x0, lo, hi, jnp.asarray(jnp.inf), 0))[0]


def _periodic_hover(vm: VehicleModel, h, period, command: Command, wing_state, n: int, substeps: int,
                    passes: int = 5):
    """Periodic hovering at the origin under ``command``, ``n`` body steps ``h`` per stroke.

    The wing beat shakes the body at 25 Hz, so a body at rest at a stroke reversal would drift.
    Each pass runs one open-loop cycle and starts the next from where it ended, shifted so that the
    cycle means of position, world velocity and attitude are zero (the rates, being damped, settle
    by themselves).  Returns the state and what still drifts over the last cycle: the mean world
    acceleration and the mean rates of (roll, pitch, yaw).
    """
    body = BodyState(jnp.zeros(3), jnp.zeros(3), jnp.array([1.0, 0.0, 0.0, 0.0]), jnp.zeros(3))
    state = VehicleState(body, wing_state[0] * jnp.ones(2), wing_state[1] * jnp.ones(2), command.k_rot,
                         command.psi_0, command.beta)

    def one_pass(state, _):
        end, smp = _open_loop(vm, state, command, h, n, substeps)
        rot = rotation_matrix(end.body.attitude)
        angles = jnp.stack(euler_zxy(end.body.attitude))
        drift = jnp.concatenate([(rot @ end.body.velocity - smp.velocity[0]) / period,
                                 (angles - smp.angles[0]) / period])
        q = quaternion_zxy(*(angles - smp.angles.mean(axis=0)))
        velocity = rotation_matrix(q).T @ (rot @ end.body.velocity - smp.velocity.mean(axis=0))
        body = BodyState(end.body.position - smp.position.mean(axis=0), velocity, q, end.body.rates)
        return end._replace(body=body), drift

    state, drifts = lax.scan(one_pass, state, None, length=passes)
    return state, drifts[-1]


TRIM_SCALE = jnp.array([1e-3, 1.0, 1.0])  # (k_rot, beta, psi_0) in units of similar size for the Newton steps
TRIM_FD_STEP = 1e-7  # finite-difference step of the hover trim's Jacobian, in those units


def _trim_command(x) -> Command:
    k, beta, psi0 = x * TRIM_SCALE
    return Command(k * jnp.ones(2), psi0 * jnp.ones(2), beta)


def _solve_trim(vm: VehicleModel, weight, k_min, k_max, beta_max, tol, h, period, *, wing_steps: int,
                max_cycles: int, n: int, substeps: int) -> dict:
    """The hover trim as one compiled solve: what :func:`hover_trim` checks and returns.

    First the wings alone: the stiffness whose mean lift carries the weight, then the stroke bias
    that zeroes the mean pitch moment (both by bracketed Newton).  From there, Newton on the whole
    vehicle's mean heave, surge and pitch drift, whose 25 Hz shaking rectifies part of the large
    in-stroke forces into the means (a finite-difference Jacobian: each step's error is about
    1e-7 of the last one's).
    """
    wm = vm.wing

    def periodic(k):
        return periodic_state(wm, k, 0.0, steps=wing_steps, max_cycles=max_cycles, tol=tol)

    def excess_lift(k):
        return 2 * periodic(k).mean_lift - weight

    k_wing = _bracketed_newton(excess_lift, k_min, k_max, xtol=1e-12 + 1e-12 * k_max)
    wing_state = periodic(k_wing).state
    _, phi, psi, _, f = cycle_history(wm, k_wing, 0.0, wing_state, steps=wing_steps)

    def pitch_moment(beta):
        return mean_wrench_at_trim(vm, phi + beta, psi, f.lift, f.thrust)[1][1]

    beta_wing = _bracketed_newton(pitch_moment, -beta_max, beta_max, xtol=1e-12)

    def hover(x):
        state, drift = _periodic_hover(vm, h, period, _trim_command(x), wing_state, n, substeps)
        return state, drift[jnp.array([2, 0, 4])]

    def converged(x, dx):
        return jnp.linalg.norm(dx) <= 1e-10 * jnp.linalg.norm(x)

    def cond(c):
        x, dx, _, _, i = c
        return (i == 0) | ((i < 30) & ~converged(x, dx))

    def newton(c):
        # Take the last step, then evaluate there: the hovering state at the point returned comes
        # from the loop, with no second copy of the integrator to compile.  The Jacobian is by
        # forward differences, all four points in one vmap (jacfwd through the multirate
        # integrator compiles ten times longer, over a minute).
        x, dx, _, _, i = c
        x = x + dx
        states, r = jax.vmap(hover)(x + jnp.concatenate([jnp.zeros((1, 3)), TRIM_FD_STEP * jnp.eye(3)]))
        dx = -jnp.linalg.solve(((r[1:] - r[0]) / TRIM_FD_STEP).T, r[0])
        return x, dx, jax.tree_util.tree_map(lambda a: a[0], states), r[0], i + 1

    x0 = jnp.stack([k_wing, beta_wing, jnp.zeros(())]) / TRIM_SCALE
    blank = jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), jax.eval_shape(hover, x0))
    x, dx, state, r, iterations = lax.while_loop(cond, newton, (x0, jnp.zeros(3), *blank, 0))
    return {"x": x * TRIM_SCALE, "converged": converged(x, dx), "iterations": iterations, "state": state,
            "residual": jnp.abs(r).max(), "lift_range": jnp.stack([excess_lift(k_max), excess_lift(k_min)]) + weight,
            "moment_range": jnp.stack([pitch_moment(-beta_max), pitch_moment(beta_max)])}


_solve_trim_jit = jax.jit(_solve_trim, static_argnames=("wing_steps", "max_cycles", "n", "substeps"))


def solve_trim(s: Setup, params: Params) -> Trim:
    """Stiffness, stroke bias and common set point with zero mean heave, surge and pitch acceleration
    (computed: :func:`hover_trim` reads it from the cache when it can)."""
    c, num = params.controller, params.numerics
    beta_max = math.radians(c.beta_max_deg)
    out = jax.device_get(_solve_trim_jit(
        s.vehicle, params.weight, c.k_min, c.k_max, beta_max, num.periodic_tol, s.controller.dt / s.steps_per_tick,
        s.samples * s.controller.dt, wing_steps=s.samples * s.steps_per_tick * s.substeps,
        max_cycles=num.max_cycles, n=s.samples * s.steps_per_tick, substeps=s.substeps))
    lift_min, lift_max = out["lift_range"] / params.weight
    if not (lift_min <= 1 <= lift_max):
        raise InputError(f"controller: cannot hover: two wings lift {lift_min:.3f} to {lift_max:.3f} body weights "
                         f"over k_rot in [controller.k_min, controller.k_max] = [{c.k_min}, {c.k_max}]")
    if out["moment_range"].prod() > 0:
        raise InputError(f"controller.beta_max_deg: no stroke bias within +-{c.beta_max_deg} deg trims the pitch moment")
    k, beta, psi0 = (float(v) for v in out["x"])
    if not (out["converged"] and c.k_min <= k <= c.k_max and abs(beta) <= beta_max
            and abs(psi0) <= math.radians(c.psi0_max_deg)):
        raise InputError(f"controller: no hover trim within the actuator limits (found k_rot={k:.4g}, "
                         f"beta={math.degrees(beta):.3g} deg, psi_0={math.degrees(psi0):.3g} deg"
                         f"{'' if out['converged'] else ', Newton did not converge'})")
    return Trim(k, beta, psi0, out["state"], float(out["residual"]))


def _trim_json(t: Trim) -> dict:
    state = t.state._replace(body=t.state.body._asdict())._asdict()
    return {**t._asdict(), "state": jax.tree_util.tree_map(lambda a: np.asarray(a).tolist(), state)}


def _trim_from_json(d: dict) -> Trim:
    st = {k: np.asarray(v, float) for k, v in d["state"].items() if k != "body"}  # numpy, as device_get gives
    body = BodyState(**{k: np.asarray(v, float) for k, v in d["state"]["body"].items()})
    return Trim(float(d["k_rot"]), float(d["beta"]), float(d["psi_0"]), VehicleState(body, **st), float(d["residual"]))


def hover_trim(s: Setup, params: Params) -> Trim:
    """The hover trim of :func:`solve_trim`, solved once and then read from the on-disk cache.

    Keyed by every parameter and the integrator's step counts; a float survives JSON exactly."""
    name = cache.key("hover-trim", params.model_dump(mode="json"), s.samples, s.steps_per_tick, s.substeps)
    stored = cache.load("trim", name)
    if stored is not None:
        try:
            return _trim_from_json(stored)
        except (KeyError, TypeError, ValueError):
            pass  # an entry of another layout: solve again and overwrite it
    trim = solve_trim(s, params)
    cache.store("trim", name, _trim_json(trim))
    return trim


def setup(params: Params, trimmed: bool = True) -> Setup:
    """Models, step and hover trim for flights with these parameters (the trim: see :func:`hover_trim`).

    ``trimmed=False`` skips the trim, for open-loop studies of a vehicle that cannot hover."""
    cache.use_compilation_cache()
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
    t = s.trim  # numpy: nothing to compile
    return Command(np.full(2, t.k_rot), np.full(2, t.psi_0), np.asarray(t.beta))


def initial_vehicle(s: Setup, start) -> VehicleState:
    """The trimmed vehicle hovering at ``start`` (world position [m]) facing +x."""
    body = s.trim.state.body._replace(position=np.asarray(s.trim.state.body.position) + np.asarray(start, float))
    return s.trim.state._replace(body=body)


def plant(s: Setup) -> Plant:
    """The open plant: vehicle model, actuator limits (``controller.k_min`` ... ``beta_max_deg``) and steps."""
    c = s.controller
    return Plant(s.vehicle, Limits(c.k_min, c.k_max, c.psi0_max, c.beta_max), c.dt, s.crash_cos_tilt,
                 s.steps_per_tick, s.substeps)
