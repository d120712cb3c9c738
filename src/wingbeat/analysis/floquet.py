"""Stability of the hovering periodic orbit: the stroke-to-stroke (Poincare) map and its Floquet modes.

The full model hovers on a periodic orbit, not at an equilibrium: the wings shake the body every
stroke.  Sampled once per stroke (phase 0), with the trim command held and no controller, the
flight becomes a map x_{n+1} = P(x_n, u) of

    x = (x, y, z, u, v, w, roll, pitch, yaw, p, q, r, psi_L, psi_R, psi'_L, psi'_R,
         k_L, k_R, psi0_L, psi0_R, beta)                                   (:data:`STATE`)

(world position; body-frame velocity and rates; ZXY angles; both wings' pitch; the actuator states
after their lags) and of the five TI commands u = (k_L, k_R, psi0_L, psi0_R, beta), integrated by the
flights' own ``vehicle.multirate_step`` at the flights' steps.  Its fixed point is the hovering orbit
(:func:`linearise` refines the hover trim's state to it by Newton), and there ``jax.jacfwd`` through
one stroke gives A = dP/dx and B = dP/du: what a stroke-to-stroke controller design needs.

The eigenvalues mu of A are the Floquet multipliers; each is reported as a growth rate log|mu| / T
[1/s] and a frequency angle(mu) / T [rad/s] (aliased into +-pi / T: the stroke samples the motion).
Four states are integrators, with multipliers exactly 1: the position (x, y, z) and yaw, on which
nothing in still air depends.  The actuator lags are decoupled with the command held (multipliers
exp(-rate T)).  The modes reported are those of the other twelve: body velocity, roll, pitch, rates
and the wings' pitch.

Beside them :func:`averaged_linear` linearises the stroke-averaged vehicle (``wingbeat.analysis.averaged``'s
wrench map for the inputs, with the flapping counter-force and torque of ``wingbeat.analysis.stability``,
which the averaged plant leaves out, for the body's motion).  docs/reproduction.md, section 13.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import cache
from .authority import INPUTS
from ..physics.body import BodyState, euler_zxy, newton_euler, quaternion_zxy
from ..physics.vehicle import Command, VehicleState, flatten, multirate_step, unflatten

STATE = ("x", "y", "z", "u", "v", "w", "roll", "pitch", "yaw", "p", "q", "r", "psi_left", "psi_right",
         "psi_dot_left", "psi_dot_right", "k_rot_left", "k_rot_right", "psi_0_left", "psi_0_right", "beta")
STATE_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad", "rad",
               "rad/s", "rad/s", "N m/rad", "N m/rad", "rad", "rad", "rad")
INTEGRATORS = (0, 1, 2, 8)        # x, y, z, yaw: nothing depends on them (multiplier 1)
ACTUATORS = tuple(range(16, 21))  # the lagged actuator states (decoupled with the command held)
DYNAMIC = (3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15)  # the states whose modes are reported
BODY = (3, 4, 5, 6, 7, 9, 10, 11)  # u, v, w, roll, pitch, p, q, r: what the averaged model has too
LATERAL = {"y", "v", "roll", "yaw", "p", "r"}  # left-right antisymmetric (and the wings' difference)
LABELS = {"x": "x", "y": "y", "z": "z", "u": "forward velocity u", "v": "sideways velocity v",
          "w": "vertical velocity w", "roll": "roll", "pitch": "pitch", "yaw": "yaw", "p": "roll rate",
          "q": "pitch rate", "r": "yaw rate"}
# Scales that make an eigenvector's components comparable in its description: 1 cm of position, 1 deg
# of angle, and per mode the time 1/|lambda| (so that an angle and its rate weigh alike).
LENGTH, ANGLE = 0.01, math.radians(1.0)


SPLIT_CYCLE_STATE = STATE + ("amplitude_left", "amplitude_right", "split_left", "split_right")
SPLIT_CYCLE_INPUTS = ("amplitude_left", "amplitude_right", "split_left", "split_right", "beta")


def state_vector(state: VehicleState):
    """A VehicleState as the map's state x (:data:`STATE`, shape (21,); a split-cycle vehicle's, with its
    lagged stroke amplitudes and splits, :data:`SPLIT_CYCLE_STATE`, shape (25,))."""
    b = state.body
    shape = [] if state.amplitude is None else [jnp.asarray(state.amplitude), jnp.asarray(state.split)]
    return jnp.concatenate([jnp.asarray(b.position), jnp.asarray(b.velocity), jnp.stack(euler_zxy(jnp.asarray(b.attitude))),
                            jnp.asarray(b.rates), jnp.asarray(state.psi), jnp.asarray(state.psi_dot),
                            jnp.asarray(state.k_rot), jnp.asarray(state.psi_0), jnp.reshape(state.beta, (1,)), *shape])


def vehicle_state(x) -> VehicleState:
    """The inverse of :func:`state_vector`."""
    body = BodyState(x[0:3], x[3:6], quaternion_zxy(x[6], x[7], x[8]), x[9:12])
    shape = (x[21:23], x[23:25]) if x.shape[0] == len(SPLIT_CYCLE_STATE) else (None, None)
    return VehicleState(body, x[12:14], x[14:16], x[16:18], x[18:20], x[20], *shape)


def command(u, joints=None) -> Command:
    """The five inputs as a Command: TI's u = (k_L, k_R, psi0_L, psi0_R, beta), or with ``joints`` (the
    split-cycle vehicle's fixed (k_rot, psi_0)) SC's u = (amplitude_L, amplitude_R, split_L, split_R, beta)."""
    if joints is None:
        return Command(u[0:2], u[2:4], u[4])
    return Command(jnp.full(2, joints[0]), jnp.full(2, joints[1]), u[4], u[0:2], u[2:4])


def input_states(setup) -> list[int]:
    """Where in x the lagged state of each input is (TI: 16-20; SC: amplitudes, splits, beta)."""
    return [21, 22, 23, 24, 20] if setup.scheme == "split-cycle" else [16, 17, 18, 19, 20]


def trim_inputs(setup) -> np.ndarray:
    """The hover trim's five inputs (TI or SC, :func:`command`'s order)."""
    t = setup.trim
    if setup.scheme == "split-cycle":
        return np.array([t.amplitude, t.amplitude, t.split, t.split, t.beta])
    return np.array([t.k_rot, t.k_rot, t.psi_0, t.psi_0, t.beta])


def fixed_joints(setup):
    """The split-cycle vehicle's passive joints (k_rot, psi_0) from its trim; None for TI."""
    return (float(setup.trim.k_rot), float(setup.trim.psi_0)) if setup.scheme == "split-cycle" else None


def flow(setup, x, u, ticks: int | None = None, start_tick=0, mean_pitch: bool = False, joints=None):
    """x after ``ticks`` control ticks (default: one stroke) from tick ``start_tick`` of the stroke, the
    command u held, no controller: the flights' integrator (``vehicle.multirate_step``, its wing substeps
    in a scan, which agrees with the unrolled ones to rounding and compiles three times faster under
    ``jacfwd``).  A pure JAX function: jit, vmap and jacfwd apply.  ``mean_pitch``: also the mean pitch
    angle over the body steps' starts (the hover trim's level condition).  ``joints``: the split-cycle
    vehicle's fixed (k_rot, psi_0), whose u are then SC's inputs (:func:`command`)."""
    ticks = setup.samples if ticks is None else ticks
    h = setup.controller.dt / setup.steps_per_tick
    t0 = start_tick * setup.controller.dt
    cmd = command(u, joints)

    def step(state, i):
        pitch = euler_zxy(jnp.stack(state.attitude))[1]
        return multirate_step(setup.vehicle, t0 + i * h, state, h, setup.substeps, cmd, scan_substeps=True), pitch

    end, pitch = lax.scan(step, flatten(vehicle_state(x)), jnp.arange(ticks * setup.steps_per_tick))
    out = state_vector(unflatten(end))
    return (out, pitch.mean()) if mean_pitch else out


def stroke_map(setup, x, u):
    """P(x, u): the state one stroke later (:func:`flow` over a whole stroke from phase 0)."""
    return flow(setup, x, u)


def _tick_linearised(setup, vehicle, x, u, tick, joints=None):
    s = setup._replace(vehicle=vehicle, trim=None)

    def g(a, b):  # the state one tick later and the tick's mean pitch, one vector
        out, pitch = flow(s, a, b, ticks=1, start_tick=tick, mean_pitch=True, joints=joints)
        out = jnp.concatenate([out, pitch[None]])
        return out, out

    (A, B), value = jax.jacfwd(g, argnums=(0, 1), has_aux=True)(x, u)
    return value, A, B


def tick_program(setup):
    """(x, u, tick) -> (the state one control tick later and the tick's mean pitch, their Jacobians in x and
    u): one compiled program for every tick of the stroke (the tick is an argument), traced once ever
    (``cache.exported_call``: the vehicle is an argument).  The stroke map is composed of it
    (:func:`linearise`), and so are the periodic design's tick maps: one program to compile, not two."""
    joints = fixed_joints(setup)  # the step counts, the tick length and the joints are constants of the trace
    name = f"tick-map-{setup.steps_per_tick}-{setup.substeps}-{setup.controller.dt!r}"
    name += "" if joints is None else f"-split-cycle-{joints[0]!r}-{joints[1]!r}"
    fn = lambda vehicle, x, u, tick: _tick_linearised(setup, vehicle, x, u, tick, joints)  # noqa: E731
    jitted = jax.jit(fn)
    return lambda x, u, tick: [np.asarray(a) for a in cache.exported_call(name, fn, jitted, (setup.vehicle, x, u, float(tick)))]


def _stroke_linearised(run, samples: int, x, u):
    """P(x, u) and the stroke's mean pitch, one vector, with its Jacobians, composed of the ticks' (chain
    rule): dx_{i+1} = A_i dx_i + B_i du, and the mean pitch the mean of the ticks' (each has the same
    number of body steps).  The same numbers as differentiating the whole stroke, to rounding."""
    n = len(x)
    value, Phi, Gamma = x, np.eye(n), np.zeros((n, len(u)))  # x_i and its derivatives in x_0 and u
    pitch, dpitch_x, dpitch_u = 0.0, np.zeros(n), np.zeros(len(u))
    for i in range(samples):
        out, A, B = run(value, u, i)
        pitch += out[n] / samples
        dpitch_x += A[n] @ Phi / samples
        dpitch_u += (A[n] @ Gamma + B[n]) / samples
        value, Phi, Gamma = out[:n], A[:n] @ Phi, A[:n] @ Gamma + B[:n]
    return (np.concatenate([value, [pitch]]), np.vstack([Phi, dpitch_x]), np.vstack([Gamma, dpitch_u]))


class StrokeMap(NamedTuple):
    """The stroke-to-stroke map linearised at its fixed point (SI; states :data:`STATE`, inputs
    ``authority.INPUTS``): x_{n+1} - x = A (x_n - x) + B (u_n - u), u held over each stroke."""

    x: np.ndarray       # (21,) the orbit at phase 0 (position: the trim's)
    u: np.ndarray       # (5,) its command
    A: np.ndarray       # (21, 21) dP/dx
    B: np.ndarray       # (21, 5) dP/du
    period: float       # the stroke period T [s]
    residual: float     # largest |P(x) - x| over the non-integrator states (and the hover conditions) left
    drift: np.ndarray   # (4,) what the integrators do per second: mean world velocity [m/s], yaw rate [rad/s]
    mean_pitch: float   # over the stroke [rad]
    trim_state_offset: np.ndarray  # (21,) x minus the trim's state: how far the orbit is from it
    trim_command_offset: np.ndarray  # (5,) u minus the trim command
    iterations: int


HOVER_UNKNOWNS = ("k_rot", "psi_0", "beta")  # the symmetric commands the hovering orbit solves for


def linearise(setup, hover: bool = True, iterations: int = 10, tol: float = 1e-11) -> StrokeMap:
    """The stroke map of a trimmed ``setup`` at a periodic orbit, with its Jacobians.

    ``hover`` (the default): the hovering orbit, periodic with no drift: P(x) = x over the dynamic
    states, no mean displacement in x and z, and level on average (zero mean pitch, as the hover trim
    asks), solved for the dynamic states and the symmetric commands (k_rot, psi_0, beta) together.
    ``hover=False``: the periodic orbit with the trim command held, which may drift.  Newton from the
    trim's state and command: the trim search only shifts the means each stroke, so its state is near
    an orbit, not on it (on wingbeat-physical P moves its pitch rate by 0.4 rad/s).  Each Newton step
    reuses the Jacobian the map comes with, composed tick by tick (:func:`tick_program`)."""
    trim = setup.trim
    u = trim_inputs(setup)
    u0, x0 = u.copy(), np.asarray(state_vector(trim.state))
    x = x0.copy()
    act = input_states(setup)
    x[act] = u  # the actuators at their command (the trim's state already is)
    run = tick_program(setup)
    d = list(DYNAMIC)
    n_d = len(d)
    for i in range(iterations + 1):
        value, A, B = _stroke_linearised(run, setup.samples, x, u)
        r = value[d] - x[d]
        J = A[np.ix_(d, d)] - np.eye(n_d)
        if hover:
            # the mean x and z displacement per stroke and the mean pitch; the commands in pairs
            r = np.concatenate([r, value[[0, 2]] - x[[0, 2]], value[len(x):]])
            total = B + A[:, act]  # a command moves the actuator states at the start with it
            Bs = np.stack([total[:, 0] + total[:, 1], total[:, 2] + total[:, 3], total[:, 4]], -1)
            rows = d + [0, 2, len(x)]
            J = np.concatenate([A[np.ix_(rows, d)] - np.eye(n_d + 3, n_d), Bs[rows]], axis=1)
        if np.max(np.abs(r)) <= tol * max(1.0, np.max(np.abs(x[d]))) or i == iterations:
            break
        # least squares: a direction with multiplier 1 (a velocity no drag resists, as Table 2's quadratic
        # b_v at rest) leaves a family of orbits, of which this takes the nearest
        step = np.linalg.lstsq(J, r, rcond=1e-12)[0]
        x[d] -= step[:n_d]
        if hover:
            u -= np.repeat(step[n_d:], [2, 2, 1])
            x[act] = u
    period = setup.samples * setup.controller.dt
    drift = (value[list(INTEGRATORS)] - x[list(INTEGRATORS)]) / period
    n = len(x)  # 21, or 25 on the split-cycle vehicle; the map's last row is the mean pitch
    return StrokeMap(x, u, A[:n], B[:n], period, float(np.max(np.abs(r))), drift, float(value[n]), x - x0, u - u0, i)


class Mode(NamedTuple):
    """One Floquet mode (or, for the averaged model, one eigenvalue)."""

    multiplier: complex   # mu (averaged: exp(lambda T))
    growth_rate: float    # log|mu| / T [1/s]
    frequency: float      # angle(mu) / T [rad/s]
    kind: str             # lateral, longitudinal or coupled (left-right symmetry)
    description: str      # "lateral: roll rate, roll, sideways velocity v"
    vector: np.ndarray    # the eigenvector over the states it came from (complex)


def _describe(vector, states, exponent, names=STATE) -> tuple[str, str]:
    """The mode's symmetry class and its dominant components (those at >= 30 % of the largest, scaled)."""
    tau = 1.0 / max(abs(exponent), 1.0)
    named = dict(zip((names[i] for i in states), vector))
    wings = {}
    if "psi_left" in named:  # the wings as their mean and half difference: symmetric and antisymmetric
        for a in ("psi", "psi_dot"):
            left, right = named.pop(f"{a}_left"), named.pop(f"{a}_right")
            wings[f"{a}_both"], wings[f"{a}_apart"] = 0.5 * (left + right), 0.5 * (left - right)
    scale = {"x": LENGTH, "y": LENGTH, "z": LENGTH, "u": LENGTH / tau, "v": LENGTH / tau, "w": LENGTH / tau,
             "roll": ANGLE, "pitch": ANGLE, "yaw": ANGLE, "p": ANGLE / tau, "q": ANGLE / tau, "r": ANGLE / tau,
             "psi_both": ANGLE, "psi_apart": ANGLE, "psi_dot_both": ANGLE / tau, "psi_dot_apart": ANGLE / tau}
    size = {k: abs(v) / scale[k] for k, v in {**named, **wings}.items()}
    total = sum(s * s for s in size.values())
    lateral = sum(s * s for k, s in size.items() if k in LATERAL or k.endswith("apart")) / total
    kind = "lateral" if lateral > 0.9 else "longitudinal" if lateral < 0.1 else "coupled"
    label = {**LABELS, "psi_both": "wing pitch (both alike)", "psi_apart": "wing pitch (opposite)",
             "psi_dot_both": "wing pitch rate (both alike)", "psi_dot_apart": "wing pitch rate (opposite)"}
    top = max(size.values())
    parts = [label[k] for k, s in sorted(size.items(), key=lambda kv: -kv[1]) if s >= 0.3 * top]
    return kind, f"{kind}: {', '.join(parts)}"


def _modes(eigenvalues, vectors, period, states, names=STATE) -> list[Mode]:
    modes = []
    for mu, vec in zip(eigenvalues, vectors.T):
        mu = complex(mu)
        growth = math.log(abs(mu)) / period if mu != 0 else -math.inf
        freq = math.atan2(mu.imag, mu.real) / period
        kind, text = _describe(vec, states, complex(growth, freq), names)
        modes.append(Mode(mu, growth, freq, kind, text, vec))
    return sorted(modes, key=lambda m: (-m.growth_rate, -m.frequency))


def floquet(smap: StrokeMap) -> list[Mode]:
    """The Floquet modes of the twelve dynamic states (:data:`DYNAMIC`), least stable first.

    The integrators (x, y, z, yaw; multipliers 1) and the decoupled actuator lags are left out: the
    columns of A for the integrators are zero in the other rows (see :func:`integrator_coupling`),
    so A's other eigenvalues are those of this block.  Multipliers below 1e-12 are rounding: their
    growth rate only says "faster than about -690 1/s" (log(1e-12) / T at 25 Hz)."""
    d = list(DYNAMIC)
    mu, vec = np.linalg.eig(smap.A[np.ix_(d, d)])
    return _modes(mu, vec, smap.period, DYNAMIC)


def integrator_coupling(smap: StrokeMap) -> float:
    """Largest |dP_i/dx_j| of a non-integrator i on an integrator j: zero but for rounding."""
    others = [i for i in range(len(STATE)) if i not in INTEGRATORS]
    return float(np.max(np.abs(smap.A[np.ix_(others, list(INTEGRATORS))])))


# --- the stroke-averaged model -------------------------------------------------------------------

AVERAGED_STATE = STATE[:12] + STATE[16:]  # no wing pitch: the wings are at their periodic state


def averaged_linear(params, setup=None):
    """The stroke-averaged vehicle linearised at level hover: continuous-time (A, B) over
    :data:`AVERAGED_STATE` and the five inputs.

    The body of Eqs 32-33 under the averaged wrench map (``wingbeat.analysis.averaged``, trimmed to the full
    model's hover by its offset) plus the flapping counter-force and torque
    (``wingbeat.analysis.stability.derivatives``: the wings' mean wrench with the body moving, zero unless
    ``aero.body_relative``), which the averaged plant, whose wrench depends on the actuators alone,
    does not have.  The actuators follow their first-order lags."""
    from ..sim.trim import flight_setup
    from .averaged import mean_wrench, wrench_map
    from .stability import derivatives

    s = flight_setup(params) if setup is None else setup
    vm, trim = s.vehicle, s.trim
    m = wrench_map(params)
    if params.aero.body_relative:
        dv = derivatives(s)
        damping = np.block([[dv.force_velocity, dv.force_rate], [dv.moment_velocity, dv.moment_rate]])
    else:
        damping = np.zeros((6, 6))
    rates = np.array([vm.k_rate] * 2 + [vm.psi0_rate] * 2 + [vm.beta_rate])

    def f(y, u):
        v, angles, om, act = y[3:6], y[6:9], y[9:12], y[12:]
        q = quaternion_zxy(*angles)
        w = mean_wrench(m, act[0:2], act[2:4], act[4]) + jnp.asarray(damping) @ jnp.concatenate([v, om])
        p_dot, v_dot, q_dot, om_dot = newton_euler(vm.body, tuple(v), tuple(q), tuple(om), tuple(w[:3]), tuple(w[3:]))
        angles_dot = jax.jvp(lambda qq: jnp.stack(euler_zxy(qq)), (q,), (jnp.stack(q_dot),))[1]
        return jnp.concatenate([jnp.stack(p_dot), jnp.stack(v_dot), angles_dot, jnp.stack(om_dot),
                                jnp.asarray(rates) * (u - act)])

    u0 = np.array([trim.k_rot, trim.k_rot, trim.psi_0, trim.psi_0, trim.beta])
    y0 = np.concatenate([np.zeros(12), u0])
    A, B = jax.jit(jax.jacfwd(f, argnums=(0, 1)))(y0, u0)
    return np.asarray(A), np.asarray(B)


def averaged_modes(A, period) -> list[Mode]:
    """The averaged model's body modes (u, v, w, roll, pitch, p, q, r: :data:`BODY`), least stable first,
    with multipliers exp(lambda T) for comparison with the stroke map's."""
    b = [AVERAGED_STATE.index(STATE[i]) for i in BODY]
    lam, vec = np.linalg.eig(A[np.ix_(b, b)])
    return _modes(np.exp(lam * period), vec, period, BODY)


NEUTRAL = 0.1  # [1/s]: growth rates within this of 0 count as neutral (a drift slower than e per 10 s)


def _stability(growth: float) -> int:
    return 0 if abs(growth) < NEUTRAL else 1 if growth > 0 else -1


def compare(full: list[Mode], averaged: list[Mode], tolerance: float = 0.2) -> list[dict]:
    """Each averaged body mode beside the full model's mode it predicts, one of each conjugate pair:
    the pairing, within each symmetry class, that overlaps the eigenvectors most over the body states
    (an assignment).  ``holds``: both are unstable, neutral (|growth| < :data:`NEUTRAL`) or stable alike,
    and the growth rate and the frequency are each within ``tolerance`` of the full one's (relative, to
    at least NEUTRAL)."""
    from scipy.optimize import linear_sum_assignment

    body = [DYNAMIC.index(i) for i in BODY]
    def first(modes):  # one of each conjugate pair
        return [m for m in modes if m.multiplier.imag >= -1e-12 * abs(m.multiplier)]

    avg = first(averaged)
    # the body's modes: resolved, and led by a body state, not by the wings' pitch
    candidates = [f for f in first(full) if abs(f.multiplier) > 1e-12 and not f.description.split(": ")[1].startswith("wing")]

    def overlap(a, f):
        v = f.vector[body]
        return abs(np.vdot(a.vector, v)) / (np.linalg.norm(a.vector) * np.linalg.norm(v) + 1e-300)

    score = np.array([[overlap(a, f) + (a.kind == f.kind) for f in candidates] for a in avg])
    rows = []
    for i, j in zip(*linear_sum_assignment(-score)):
        a, best = avg[i], candidates[j]
        growth = abs(a.growth_rate - best.growth_rate) / max(abs(best.growth_rate), NEUTRAL)
        freq = abs(a.frequency - best.frequency) / max(abs(best.frequency), NEUTRAL)
        same_sign = _stability(a.growth_rate) == _stability(best.growth_rate)
        rows.append({"averaged": _mode_json(a), "full": _mode_json(best), "overlap": float(overlap(a, best)),
                     "growth_rate_error": float(growth), "frequency_error": float(freq),
                     "stability_agrees": bool(same_sign), "holds": bool(same_sign and max(growth, freq) <= tolerance)})
    return sorted(rows, key=lambda r: -r["averaged"]["growth_rate_per_s"])


# --- the report ----------------------------------------------------------------------------------


def _mode_json(m: Mode) -> dict:
    finite = math.isfinite(m.growth_rate) and abs(m.multiplier) > 1e-12
    return {"growth_rate_per_s": m.growth_rate if finite else None, "frequency_rad_s": m.frequency,
            "multiplier": [m.multiplier.real, m.multiplier.imag], "abs_multiplier": abs(m.multiplier),
            "kind": m.kind, "description": m.description, "resolved": bool(finite)}


def analyse(params, setup=None, hover: bool = True) -> dict:
    """The stability report of ``params`` at its hovering orbit (what ``wingbeat stability`` prints;
    ``hover``: see :func:`linearise`)."""
    from ..sim.trim import flight_setup

    s = flight_setup(params) if setup is None else setup
    smap = linearise(s, hover)
    full = floquet(smap)
    A_avg, _ = averaged_linear(params, s)
    averaged = averaged_modes(A_avg, smap.period)
    d = list(INTEGRATORS)
    lags = np.diag(smap.A)[list(ACTUATORS)]
    return {
        "period_s": smap.period,
        "modes": [_mode_json(m) for m in full],
        "integrators": [{"state": STATE[i], "multiplier": float(smap.A[i, i])} for i in d],
        "integrator_coupling": integrator_coupling(smap),
        "actuator_lags": [{"state": STATE[i], "multiplier": float(v), "growth_rate_per_s": math.log(v) / smap.period}
                          for i, v in zip(ACTUATORS, lags)],
        "orbit": {"newton_iterations": smap.iterations, "residual": smap.residual,
                  "command": dict(zip(INPUTS, smap.u.tolist())),
                  "command_minus_trim": dict(zip(INPUTS, smap.trim_command_offset.tolist())),
                  "state_minus_trim": dict(zip(STATE, smap.trim_state_offset.tolist())),
                  "drift_velocity_m_s": smap.drift[:3].tolist(), "drift_yaw_rad_s": float(smap.drift[3]),
                  "mean_pitch_rad": smap.mean_pitch},
        "averaged_modes": [_mode_json(m) for m in averaged],
        "comparison": (rows := compare(full, averaged)),
        "averaged_model_for_design": design_verdict(rows),
        "states": list(STATE), "inputs": list(INPUTS),
    }


def design_verdict(comparison: list[dict]) -> dict:
    """Whether a controller may be designed on the stroke-averaged model, from :func:`compare`'s rows: not
    if it misses a mode that is unstable in the full model or in its own (a design would not see that
    instability, or would fight one that is not there); yes if what it misses decays in both."""
    def grows(mode):
        return mode["growth_rate_per_s"] is not None and mode["growth_rate_per_s"] > NEUTRAL

    def rate(mode):
        return "faster than the stroke" if mode["growth_rate_per_s"] is None else f"{mode['growth_rate_per_s']:+.2f} 1/s"

    missed = [r for r in comparison if not r["holds"]]
    wrong = [r for r in missed if grows(r["full"]) or grows(r["averaged"])]
    names = "; ".join(f"{r['full']['description']} ({rate(r['full'])}, averaged {rate(r['averaged'])})"
                      for r in (wrong or missed))
    if wrong:
        statement = f"do not design on the averaged model: it misses an instability: {names}"
    elif missed:
        statement = f"the averaged model may be used for design: it misses only modes that decay: {names}"
    else:
        statement = "the averaged model may be used for design: it predicts every body mode"
    return {"usable": not wrong, "statement": statement}


def text(report: dict) -> str:
    """The report as lines for the terminal."""
    lines = [f"Floquet modes of the hovering orbit (stroke map, T = {report['period_s'] * 1e3:.1f} ms), least stable first:",
             f"  {'growth [1/s]':>13} {'freq [rad/s]':>13} {'|mu|':>10}  mode"]
    for m in report["modes"]:
        g = f"{m['growth_rate_per_s']:+13.3f}" if m["resolved"] else f"{'< -690':>13}"
        lines.append(f"  {g} {m['frequency_rad_s']:+13.3f} {m['abs_multiplier']:10.3g}  {m['description']}")
    names = ", ".join(i["state"] for i in report["integrators"])
    lines.append(f"  integrators (multiplier 1, not counted): {names}; actuator lags: multiplier "
                 f"{report['actuator_lags'][0]['multiplier']:.4f} ({report['actuator_lags'][0]['growth_rate_per_s']:.1f} 1/s)")
    lines.append("Stroke-averaged model (body modes) and the full mode it predicts:")
    for row in report["comparison"]:
        a, f = row["averaged"], row["full"]
        lines.append(f"  averaged {a['growth_rate_per_s']:+8.3f} {a['frequency_rad_s']:+8.3f}j  full "
                     f"{f['growth_rate_per_s']:+8.3f} {f['frequency_rad_s']:+8.3f}j  "
                     f"{'holds' if row['holds'] else 'does not hold'} (growth {row['growth_rate_error']:.0%} off)  "
                     f"{a['description']}")
    lines.append(f"For design: {report['averaged_model_for_design']['statement']}.")
    return "\n".join(lines)


def figure(report: dict, path):
    """Multipliers on the unit circle: the full stroke map's and the averaged model's exp(lambda T)."""
    from ..figures.plots import _save, plt

    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8)
    for key, style, label in (("modes", dict(marker="x", s=50, color="C3"), "full model (stroke map)"),
                              ("averaged_modes", dict(marker="o", s=40, facecolors="none", edgecolors="C0"),
                               "stroke-averaged model, exp(lambda T)")):
        mu = np.array([complex(*m["multiplier"]) for m in report[key]])
        ax.scatter(mu.real, mu.imag, label=label, **style)
    ax.scatter([1.0] * len(report["integrators"]), [0.0] * len(report["integrators"]), marker="+", s=80, color="k",
               label="integrators (x, y, z, yaw)")
    ax.set_aspect("equal")
    ax.set_xlabel("Re mu")
    ax.set_ylabel("Im mu")
    ax.set_title("Floquet multipliers per stroke")
    ax.legend(loc="lower left", fontsize=8)
    return _save(fig, path)


__all__ = ["STATE", "STATE_UNITS", "INTEGRATORS", "ACTUATORS", "DYNAMIC", "state_vector", "vehicle_state", "command",
           "flow", "stroke_map", "StrokeMap", "linearise", "Mode", "floquet", "integrator_coupling", "averaged_linear",
           "averaged_modes", "compare", "analyse", "text", "figure"]
