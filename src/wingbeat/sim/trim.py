"""Setting up flights: integrator steps, the plant, and the hover trim every flight starts from.

Flights run in :func:`wingbeat.sim.plant.rollout`: 100 Hz control ticks, and inside each, with the
command held, fixed steps of ``vehicle.multirate_step``: both wing pitches by classical RK4 at
``numerics.flight_steps_per_cycle`` steps per stroke (at least the wing model's stable count,
``wing.stable_steps``), the body by classical RK4 at ``numerics.wing_substeps`` times that step,
and the actuator lags exactly.  Both steps divide the control period and the stroke cycle.

A flight starts hovering at rest at ``start`` facing +x, trimmed: both joints at the stiffness
whose lift carries the weight, the stroke bias that cancels the mean pitch moment, the wings in
their periodic pitch motion, and the controller's integrators holding that trim.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import cache
from ..control.mahjoubi2012 import ControllerModel, controller_model
from ..control.protocol import samples_per_cycle
from ..errors import InputError
from ..params import Params, load_params
from ..physics.body import BodyState, euler_zxy, quaternion_zxy, rotation_matrix
from ..physics.vehicle import (Command, VehicleModel, VehicleState, flatten, mean_wrench_at_trim, multirate_step, unflatten,
                               vehicle_model)
from ..physics.wing import cycle_history, periodic_state, stable_steps
from ..results import write_json
from .plant import Limits, Plant

class Setup(NamedTuple):
    vehicle: VehicleModel
    controller: ControllerModel
    steps_per_tick: int   # body steps per control tick
    substeps: int         # wing steps per body step
    samples: int          # control samples per stroke cycle
    window: int           # control samples the measurements are averaged over
    trim: "Trim | None"
    crash_cos_tilt: float
    scheme: str = "tunable-impedance"  # or "split-cycle": passive joints, a stroke actuator per wing
    stroke_limits: tuple = (0.0, math.pi / 2, 0.2, 0.8)  # amplitude [rad] and split ranges (split-cycle)
    precision: str = "float64"  # what its flights compute in (numerics.precision; the trim is float64)


class Trim(NamedTuple):
    """The hover trim and the periodic hovering state at the origin (phase 0 of a stroke)."""

    k_rot: float       # both joints [N m/rad]
    beta: float        # stroke bias [rad]
    psi_0: float       # both set points [rad]: cancels the mean surge force of a biased stroke
    state: VehicleState
    residual: float    # largest mean heave or surge acceleration [m/s^2] or pitch rate [rad/s] left
    amplitude: float | None = None  # split-cycle: both wings' stroke amplitude [rad] and split
    split: float | None = None


class Samples(NamedTuple):
    """Per RK4 step of an open-loop run."""

    position: jnp.ndarray
    velocity: jnp.ndarray  # world frame
    angles: jnp.ndarray    # roll, pitch, yaw
    rates: jnp.ndarray


def _open_loop(vm: VehicleModel, state: VehicleState, command: Command, h, n: int, substeps: int,
               scan_substeps: bool = False, first_step=None):
    """``n`` body steps from body step ``first_step`` (its time ``first_step * h``; None: 0)."""
    def substep(st, i):
        b = unflatten(st).body
        sample = Samples(b.position, rotation_matrix(b.attitude) @ b.velocity, jnp.stack(euler_zxy(b.attitude)), b.rates)
        return multirate_step(vm, i * h, st, h, substeps, command, scan_substeps=scan_substeps), sample

    steps = jnp.arange(n) if first_step is None else first_step + jnp.arange(n)
    end, samples = lax.scan(substep, flatten(state), steps)
    return unflatten(end), samples


_open_loop_jit = jax.jit(_open_loop, static_argnames=("n", "substeps"))


def open_loop(s: Setup, state: VehicleState, command: Command, cycles: int) -> tuple[VehicleState, Samples]:
    """Whole stroke cycles from t = 0 with the actuators commanded to ``command`` and no controller.

    One sample per body step.  Flown a cycle per call of one compiled cycle, each starting where the last
    ended: one program for any number of cycles (each count compiled its own, 5-14 s, before)."""
    n = s.samples * s.steps_per_tick
    pieces = []
    for cycle in range(cycles):
        state, samples = _open_loop_jit(s.vehicle, state, command, s.controller.dt / s.steps_per_tick, n=n,
                                        substeps=s.substeps, first_step=cycle * n)
        pieces.append(samples)
    return state, jax.tree_util.tree_map(lambda *a: jnp.concatenate(a), *pieces)


def _bracketed_newton(f, lo, hi, xtol, f_lo, iters: int = 100):
    """A root of the scalar ``f`` in [lo, hi], where f(lo) (given: ``f_lo``) and f(hi) differ in sign.

    Newton steps with a forward-mode derivative; bisection whenever a step would leave the
    bracket, which shrinks around the root at every evaluation."""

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
                         command.psi_0, command.beta, command.amplitude, command.split)

    def one_pass(state, _):
        # the wing substeps in a scan: a graph ten times smaller, which compiles seconds faster (the
        # trim is all compile: it runs in 0.03 s); the numbers agree with the unrolled ones to rounding
        end, smp = _open_loop(vm, state, command, h, n, substeps, scan_substeps=True)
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


TRIM_SCALE = np.array([1e-3, 1.0, 1.0])  # (k_rot, beta, psi_0) in units of similar size for the Newton steps
TRIM_FD_STEP = 1e-7  # finite-difference step of the hover trim's Jacobian, in those units


def _trim_command(x, split_cycle_k=None) -> Command:
    """x = (k_rot / 1e-3, beta, psi_0); for the split-cycle vehicle (joints at ``split_cycle_k``, set point 0)
    x = (amplitude, beta, split)."""
    if split_cycle_k is None:
        k, beta, psi0 = x * TRIM_SCALE
        return Command(k * jnp.ones(2), psi0 * jnp.ones(2), beta)
    amplitude, beta, split = x
    return Command(split_cycle_k * jnp.ones(2), jnp.zeros(2), beta, amplitude * jnp.ones(2), split * jnp.ones(2))


def _solve_trim(vm: VehicleModel, weight, k_min, k_max, beta_max, tol, h, period, split_cycle=None, *,
                wing_steps: int, max_cycles: int, n: int, substeps: int) -> dict:
    """The hover trim as one compiled solve: what :func:`hover_trim` checks and returns.

    First the wings alone: the stiffness whose mean lift carries the weight, then the stroke bias
    that zeroes the mean pitch moment (both by bracketed Newton).  From there, Newton on the whole
    vehicle's mean heave, surge and pitch drift, whose 25 Hz shaking rectifies part of the large
    in-stroke forces into the means (a finite-difference Jacobian: each step's error is about
    1e-7 of the last one's).

    ``split_cycle`` = (k_rot, amplitude_min, amplitude_max) trims the split-cycle vehicle instead: its
    joints fixed, the amplitude carries the weight and the common split zeroes the surge.
    """
    def model(amplitude):
        return vm.wing if amplitude is None else vm.wing._replace(phi_0=amplitude, split=0.5)

    def periodic(x):  # x: the stiffness, or the split-cycle amplitude
        k, amplitude = (x, None) if split_cycle is None else (split_cycle[0], x)
        return periodic_state(model(amplitude), k, 0.0, steps=wing_steps, max_cycles=max_cycles, tol=tol)

    def excess_lift(x):
        return 2 * periodic(x).mean_lift - weight

    lo, hi = (k_min, k_max) if split_cycle is None else split_cycle[1:]
    # both ends of the bracket in one vmap: one copy of the periodic solve to compile, not two
    lift_ends = jax.vmap(excess_lift)(jnp.stack([jnp.asarray(lo, float), jnp.asarray(hi, float)]))
    x_wing = _bracketed_newton(excess_lift, lo, hi, xtol=1e-12 + 1e-12 * hi, f_lo=lift_ends[0])
    wing_state = periodic(x_wing).state
    k_wing, wm = (x_wing, vm.wing) if split_cycle is None else (split_cycle[0], model(x_wing))
    _, phi, psi, _, f = cycle_history(wm, k_wing, 0.0, wing_state, steps=wing_steps)

    def pitch_moment(beta):
        return mean_wrench_at_trim(vm, phi + beta, psi, f.lift, f.thrust)[1][1]

    moment_ends = jax.vmap(pitch_moment)(jnp.stack([-jnp.asarray(beta_max, float), jnp.asarray(beta_max, float)]))
    beta_wing = _bracketed_newton(pitch_moment, -beta_max, beta_max, xtol=1e-12, f_lo=moment_ends[0])

    sc_k = None if split_cycle is None else split_cycle[0]

    def hover(x):
        state, drift = _periodic_hover(vm, h, period, _trim_command(x, sc_k), wing_state, n, substeps)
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

    x0 = (jnp.stack([k_wing, beta_wing, jnp.zeros(())]) / TRIM_SCALE if split_cycle is None
          else jnp.stack([x_wing, beta_wing, jnp.asarray(0.5)]))
    blank = jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), jax.eval_shape(hover, x0))
    x, dx, state, r, iterations = lax.while_loop(cond, newton, (x0, jnp.zeros(3), *blank, 0))
    return {"x": x * TRIM_SCALE if split_cycle is None else x, "converged": converged(x, dx), "iterations": iterations,
            "state": state,
            "residual": jnp.abs(r).max(), "lift_range": jnp.sort(lift_ends) + weight, "moment_range": moment_ends}


_solve_trim_jit = jax.jit(_solve_trim, static_argnames=("wing_steps", "max_cycles", "n", "substeps"))


def solve_trim(s: Setup, params: Params) -> Trim:
    """Stiffness, stroke bias and common set point with zero mean heave, surge and pitch acceleration
    (computed: :func:`hover_trim` reads it from the cache when it can)."""
    c, num, sc = params.controller, params.numerics, params.split_cycle
    beta_max = math.radians(c.beta_max_deg)
    split_cycle = s.scheme == "split-cycle"
    out = jax.device_get(_solve_trim_jit(
        s.vehicle, params.weight, c.k_min, c.k_max, beta_max, num.periodic_tol, s.controller.dt / s.steps_per_tick,
        s.samples * s.controller.dt, (sc.k_rot, *s.stroke_limits[:2]) if split_cycle else None,
        wing_steps=s.samples * s.steps_per_tick * s.substeps, max_cycles=num.max_cycles,
        n=s.samples * s.steps_per_tick, substeps=s.substeps))
    lift_min, lift_max = out["lift_range"] / params.weight
    if not (lift_min <= 1 <= lift_max):
        over = (f"amplitudes in [split_cycle.amplitude_min_deg, amplitude_max_deg] = [{sc.amplitude_min_deg}, "
                f"{sc.amplitude_max_deg}] deg" if split_cycle else
                f"k_rot in [controller.k_min, controller.k_max] = [{c.k_min}, {c.k_max}]")
        raise InputError(f"controller: cannot hover: two wings lift {lift_min:.3f} to {lift_max:.3f} body weights over {over}")
    if out["moment_range"].prod() > 0:
        raise InputError(f"controller.beta_max_deg: no stroke bias within +-{c.beta_max_deg} deg trims the pitch moment")
    x, beta, y = (float(v) for v in out["x"])
    if split_cycle:
        ok = s.stroke_limits[0] <= x <= s.stroke_limits[1] and s.stroke_limits[2] <= y <= s.stroke_limits[3]
        found = f"amplitude={math.degrees(x):.4g} deg, split={y:.4g}"
    else:
        ok = c.k_min <= x <= c.k_max and abs(y) <= math.radians(c.psi0_max_deg)
        found = f"k_rot={x:.4g}, psi_0={math.degrees(y):.3g} deg"
    if not (out["converged"] and ok and abs(beta) <= beta_max):
        raise InputError(f"controller: no hover trim within the actuator limits (found {found}, "
                         f"beta={math.degrees(beta):.3g} deg{'' if out['converged'] else ', Newton did not converge'})")
    if split_cycle:
        return Trim(sc.k_rot, beta, 0.0, out["state"], float(out["residual"]), x, y)
    return Trim(x, beta, y, out["state"], float(out["residual"]))


def trim_stiffness(params: Params) -> float | None:
    """The hover trim's k_rot with the actuator box's limits not enforced on its result (None: no trim
    converged): what trim placement searches over.  The search itself starts in the box, as
    :func:`solve_trim`'s does."""
    s = setup(params, trimmed=False)
    c, num = params.controller, params.numerics
    out = jax.device_get(_solve_trim_jit(
        s.vehicle, params.weight, c.k_min, c.k_max, math.radians(c.beta_max_deg), num.periodic_tol,
        s.controller.dt / s.steps_per_tick, s.samples * s.controller.dt, None,
        wing_steps=s.samples * s.steps_per_tick * s.substeps, max_cycles=num.max_cycles,
        n=s.samples * s.steps_per_tick, substeps=s.substeps))
    k = float(out["x"][0])
    return k if bool(out["converged"]) and math.isfinite(k) and k > 0 else None


def _trim_json(t: Trim) -> dict:
    state = t.state._replace(body=t.state.body._asdict())._asdict()
    return {**t._asdict(), "state": jax.tree_util.tree_map(lambda a: np.asarray(a).tolist(), state)}


def _trim_from_json(d: dict) -> Trim:
    # numpy, as device_get gives; the stroke shape is None for the shared sinusoid
    st = {k: None if v is None else np.asarray(v, float) for k, v in d["state"].items() if k != "body"}
    body = BodyState(**{k: np.asarray(v, float) for k, v in d["state"]["body"].items()})
    optional = {k: None if d[k] is None else float(d[k]) for k in ("amplitude", "split")}
    return Trim(float(d["k_rot"]), float(d["beta"]), float(d["psi_0"]), VehicleState(body, **st), float(d["residual"]),
                **optional)


SHIPPED_TRIMS = "trims.json"  # in wingbeat/presets: the default preset's trim, written by `make trims`
SHIPPED_PRESETS = (("mahjoubi2012", "tunable-impedance"),)  # what `wingbeat fly` flies unless told otherwise
# the modules a trim is computed by: a shipped trim is used only while they are as `make trims` read them
TRIM_SOURCES = ("physics/aero", "physics/body", "control/mahjoubi2012", "control/protocol", "sim/trim", "physics/joint",
                "physics/trig",
                "params", "physics/planform", "physics/vehicle", "physics/wing")  # relative to the package folder


def _trim_parts(s: Setup, params: Params) -> tuple:
    return "hover-trim", params.model_key(), s.samples, s.steps_per_tick, s.substeps, s.scheme


def shipped_trims() -> dict:
    """The trims shipped with the package, by :func:`shipped_trim_key`: a newcomer's first flight of
    the default preset need not compile and run the trim solve (6 s here).  The tests check that
    each one is what :func:`solve_trim` gives."""
    from importlib import resources

    try:
        return json.loads((resources.files("wingbeat") / "presets" / SHIPPED_TRIMS).read_text())
    except (OSError, ValueError):
        return {}


def code_without_comments(source: str) -> str:
    """Python source without its comments and blank lines, the rest as written: what a shipped trim's
    key hashes, so that editing a comment in a trim source does not call for `make trims`.  (Not
    ``ast.dump``: its text changes between Python versions, and the key must not.)"""
    import io
    import tokenize

    lines = source.splitlines()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:  # it runs to the end of its line
            row, start = tok.start
            lines[row - 1] = lines[row - 1][:start]
    return "\n".join(line.rstrip() for line in lines if line.strip())


@functools.lru_cache(maxsize=1)
def _trim_sources_digest() -> str:
    """The hash of :data:`TRIM_SOURCES`' code (tokenizing them takes about 0.15 s: once a process)."""
    import hashlib

    folder = Path(__file__).parents[1]
    code = "\n".join(code_without_comments((folder / f"{m}.py").read_text(encoding="utf-8")) for m in TRIM_SOURCES)
    return hashlib.sha256(code.encode()).hexdigest()


def shipped_trim_key(s: Setup, params: Params) -> str:
    """What a shipped trim is filed under: every parameter, the step counts and the code of the
    modules that compute it (``TRIM_SOURCES``, comments left out), not the package's other files or
    version."""
    return cache.key(*_trim_parts(s, params), _trim_sources_digest(), code=False)


def write_shipped_trims() -> None:
    """Solve the trims of ``SHIPPED_PRESETS`` and write them to wingbeat/presets (``make trims``)."""
    from importlib import resources

    entries = {}
    for preset, scheme in SHIPPED_PRESETS:
        params = load_params(preset)
        s = setup(params, trimmed=False, scheme=scheme)
        trim = _trim_json(solve_trim(s, params))
        entries[shipped_trim_key(s, params)] = {"preset": preset, "scheme": scheme, "trim": trim}
    write_json(entries, Path(str(resources.files("wingbeat") / "presets" / SHIPPED_TRIMS)))


def hover_trim(s: Setup, params: Params) -> Trim:
    """The hover trim of :func:`solve_trim`, solved once and then read from the on-disk cache (or,
    for the default preset, from the package: :func:`shipped_trims`; not with the cache ``off``).

    Keyed by every parameter and the integrator's step counts; a float survives JSON exactly."""
    name = cache.key(*_trim_parts(s, params))
    stored = cache.load("trim", name)
    if stored is None and cache.folder() is not None:
        shipped = shipped_trims().get(shipped_trim_key(s, params))
        stored = None if shipped is None else shipped["trim"]
    if stored is not None:
        try:
            return _trim_from_json(stored)
        except (KeyError, TypeError, ValueError):
            pass  # an entry of another layout: solve again and overwrite it
    trim = solve_trim(s, params)
    cache.store("trim", name, _trim_json(trim))
    return trim


SCHEMES = ("tunable-impedance", "split-cycle")


def setup(params: Params, trimmed: bool = True, scheme: str = "tunable-impedance") -> Setup:
    """Models, step and hover trim for flights with these parameters (the trim: see :func:`hover_trim`).

    ``trimmed=False`` skips the trim, for open-loop studies of a vehicle that cannot hover.
    ``scheme="split-cycle"`` is the split-cycle vehicle (``params.split_cycle``): joints fixed at
    ``split_cycle.k_rot`` and set point 0, each wing's stroke amplitude and split its inputs."""
    if scheme not in SCHEMES:
        raise InputError(f"scheme: must be one of {', '.join(SCHEMES)} (got {scheme!r})")
    if scheme == "split-cycle" and not params.stroke.sinusoidal:
        raise InputError("stroke.split_cycle, stroke.amplitude_offset_deg, stroke.split_offset: must keep their defaults "
                         "(0.5, 0, 0) on the split-cycle vehicle, whose controller commands each wing's stroke shape")
    vm = vehicle_model(params)
    samples = samples_per_cycle(params)
    sc = params.split_cycle
    if scheme == "split-cycle":
        limits = (math.radians(sc.amplitude_min_deg), math.radians(sc.amplitude_max_deg), sc.split_min, sc.split_max)
        fastest = vm.wing._replace(phi_0=limits[1], split=min(sc.split_min, 1 - sc.split_max))
        k_max = max(sc.k_rot, params.controller.k_max)
    else:
        limits = Setup._field_defaults["stroke_limits"]
        (a_left, s_left), (a_right, s_right) = params.stroke.wing_shapes()
        fastest = vm.wing._replace(phi_0=max(a_left, a_right), split=min(s_left, s_right, 1 - s_left, 1 - s_right))
        k_max = params.controller.k_max
    steps_cycle = stable_steps(fastest, k_max, params.numerics.flight_steps_per_cycle)
    substeps = params.numerics.wing_substeps
    wing_steps_per_tick = math.ceil(steps_cycle / samples)
    untrimmed = Setup(vm, controller_model(params), math.ceil(wing_steps_per_tick / substeps), substeps, samples,
                      samples * params.controller.average_cycles, None, math.cos(math.radians(params.controller.crash_tilt_deg)),
                      scheme, limits, params.numerics.precision)
    return untrimmed._replace(trim=hover_trim(untrimmed, params)) if trimmed else untrimmed


@functools.lru_cache(maxsize=8)
def _cached_setup(params_json: str, scheme: str) -> Setup:
    return setup(Params.model_validate_json(params_json), scheme=scheme)


def flight_setup(params: Params, scheme: str = "tunable-impedance") -> Setup:
    """The trimmed flight setup of these parameters, computed once per process.

    ``scheme="split-cycle"``: the split-cycle vehicle (passive joints, a stroke actuator per wing)."""
    return _cached_setup(params.model_dump_json(), scheme)


def hover(params: Params) -> tuple[Plant, Command, VehicleState]:
    """What a flight starts from: the plant, the hover command and the vehicle hovering at the origin."""
    s = flight_setup(params)
    return plant(s), hover_command(s), initial_vehicle(s, (0.0, 0.0, 0.0))


def step_sizes(s: Setup) -> dict:
    """The integrator's steps: the wing pitch's (``step_s``) and the body's, each also per stroke."""
    body = s.controller.dt / s.steps_per_tick
    return {"step_s": body / s.substeps, "steps_per_cycle": s.steps_per_tick * s.substeps * s.samples,
            "body_step_s": body, "body_steps_per_cycle": s.steps_per_tick * s.samples}


def hover_command(s: Setup) -> Command:
    t = s.trim  # numpy: nothing to compile
    shape = (None, None) if t.amplitude is None else (np.full(2, t.amplitude), np.full(2, t.split))
    return Command(np.full(2, t.k_rot), np.full(2, t.psi_0), np.asarray(t.beta), *shape)


def initial_vehicle(s: Setup, start) -> VehicleState:
    """The trimmed vehicle hovering at ``start`` (world position [m]) facing +x."""
    body = s.trim.state.body._replace(position=np.asarray(s.trim.state.body.position) + np.asarray(start, float))
    return s.trim.state._replace(body=body)


def plant(s: Setup) -> Plant:
    """The open plant: vehicle model, actuator limits (``controller.k_min`` ... ``beta_max_deg``) and steps."""
    c = s.controller
    return Plant(s.vehicle, Limits(c.k_min, c.k_max, c.psi0_max, c.beta_max, *s.stroke_limits), c.dt, s.crash_cos_tilt,
                 s.steps_per_tick, s.substeps)
