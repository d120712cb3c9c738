"""A controller designed from the full model's periodic orbit (``--controller periodic``): periodic LQG.

The full model hovers on a periodic orbit (:mod:`wingbeat.analysis.floquet`), and the stroke-averaged
model that the paper's and the full-authority controllers rest on is outside its validity on a body
whose wings damp it as fast as they beat (docs/reproduction.md, section 13).  So this design starts
from the full model itself, with nothing tuned per vehicle:

1. **The orbit, tick by tick.**  The hovering orbit's state at each of the stroke's N control ticks
   (N = 4 at 100 Hz / 25 Hz), x*_0 ... x*_{N-1}, and the tick-to-tick Jacobians A_i = dx_{i+1}/dx_i,
   B_i = dx_{i+1}/du_i of the 21 states (:data:`floquet.STATE`: body, both wings' pitch, the actuator
   lags) and the five TI inputs, by ``jax.jacfwd`` through the flights' own integrator
   (:func:`wingbeat.analysis.floquet.tick_program`).  Their product over a stroke is the stroke map of
   :func:`wingbeat.analysis.floquet.linearise`, which is composed of the same program.
2. **Periodic LQR** (:func:`periodic_lqr`) on that N-periodic system with three position integrals:
   the cyclic Riccati recursion, iterated to its periodic fixed point.  Weights are tolerances
   (:class:`PeriodicDesign`: 1 cm, 5 cm/s, 1.7 deg; inputs against their actuator box), so that one
   set of numbers serves any vehicle.
3. **Periodic Kalman filter** (:func:`periodic_kalman`) from the measured position and angles, at the
   design's noise level.  The orbit is subtracted phase by phase: the stroke's own rocking (+-7 deg of
   pitch on wingbeat-physical) and its harmonics are the orbit, not an error, so the control does not
   chase them, with none of a stroke-averaging filter's 1.5-tick lag.
4. **Limits and lags as the plant enforces them:** the lags are states of the model; the command is
   clipped to the actuator box with the left-right differences first (roll and yaw before lift and
   thrust: :func:`prioritised_clip`), and the filter is told the clipped command.  A reference point
   moves to the target at a limited speed and acceleration, so that the linear design is flown near
   the orbit it was designed at.

What it needs: the control rate of the design (every tick, its gains by stroke phase), the position
and the ZXY angles (as the paper's controller), and the stroke phase (the flight's time).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import cache
from ..analysis import floquet
from ..errors import InputError
from ..params import Params
from ..physics.body import quaternion_zxy, rotation_matrix
from ..physics.vehicle import Command
from ..sim.trim import flight_setup
from .protocol import Measurement, Reference

MEASURED = (0, 1, 2, 6, 7, 8)  # x, y, z, roll, pitch, yaw of floquet.STATE
N_INPUT, N_INTEGRAL = 5, 3


class PeriodicDesign(NamedTuple):
    """The design's tolerances and limits (SI, rad); the same for every vehicle."""

    position_m: float = 0.01        # LQR: the deviation worth one unit of cost, per state group
    velocity_m_s: float = 0.05
    angle_rad: float = 0.03
    rate_rad_s: float = 1.0
    integral_m_s: float = 0.01 / math.sqrt(3.0)  # position integral: removes offsets in about 1 s
    position_weight: float = 20.0   # relative weights of the groups above (set once, on wingbeat-physical's gusts)
    velocity_weight: float = 0.1
    angle_weight: float = 0.2
    rate_weight: float = 0.01
    input_fraction: float = 0.1     # an input's unit of cost: this fraction of its actuator range
    noise_position_m: float = 1e-3  # the Kalman filter's measurement noise (standard deviations)
    noise_angle_rad: float = math.radians(0.5)
    process_velocity_m_s: float = 0.015   # its process noise per tick: unmodelled force and torque
    process_rate_rad_s: float = 0.3
    reference_gain: float = 3.0     # the reference point: speed = this x its distance to the target [1/s]
    speed_m_s: tuple = (0.45, 0.3, 0.45)  # at most (ahead, sideways, up): sideways flight is by roll
    acceleration_m_s2: float = 1.0
    error_radius_m: float = 0.1     # the position error the LQR sees is cut to this length
    integral_radius_m: float = 0.03  # an axis integrates only within this of the reference point
    difference_share: float = 0.5   # the share of a pair's range kept for its left-right difference


def periodic_lqr(A, B, Q, R, tol: float = 1e-10, max_cycles: int = 20000):
    """Gains K_i (u_i = -K_i x_i) of the N-periodic LQR x_{i+1} = A_i x_i + B_i u_i, cost sum x'Qx + u'Ru:
    the Riccati recursion run backwards over the phases until the cost-to-go repeats each cycle.
    Returns (K (N, m, n), P (N, n, n): the cost-to-go at each phase)."""
    n_phase = len(A)
    P = np.array(Q, float)
    K, Ps = [None] * n_phase, [None] * n_phase
    for _ in range(max_cycles):
        start = P
        for i in reversed(range(n_phase)):
            Ps[(i + 1) % n_phase] = P
            K[i] = np.linalg.solve(R + B[i].T @ P @ B[i], B[i].T @ P @ A[i])
            P = Q + A[i].T @ P @ (A[i] - B[i] @ K[i])
            P = 0.5 * (P + P.T)
        if np.max(np.abs(P - start)) <= tol * np.max(np.abs(P)):
            return np.array(K), np.array(Ps)
    raise InputError("controller periodic: the LQR's Riccati recursion did not settle (the vehicle cannot be "
                     "stabilised by these inputs at this control rate)")


def periodic_kalman(A, C, W, V, tol: float = 1e-12, max_cycles: int = 20000):
    """Gains L_i of the N-periodic Kalman filter (x_i^+ = x_i^- + L_i (y_i - C x_i^-), x_{i+1}^- = A_i x_i^+):
    the filter's Riccati recursion run forwards over the phases until the covariance repeats each cycle."""
    n_phase, n = len(A), A[0].shape[0]
    S = np.eye(n)
    L = [None] * n_phase
    for _ in range(max_cycles):
        start = S
        for i in range(n_phase):
            L[i] = S @ C.T @ np.linalg.inv(C @ S @ C.T + V)
            S = A[i] @ (np.eye(n) - L[i] @ C) @ S @ A[i].T + W
            S = 0.5 * (S + S.T)
        if np.max(np.abs(S - start)) <= tol * np.max(np.abs(S)):
            return np.array(L)
    raise InputError("controller periodic: the Kalman filter's Riccati recursion did not settle")


def cycle_multipliers(A, B=None, K=None) -> np.ndarray:
    """|eigenvalues| of the product over one stroke of A_i (- B_i K_i): the closed loop's multipliers."""
    M = np.eye(A[0].shape[0])
    for i in range(len(A)):
        M = (A[i] - (0 if K is None else B[i] @ K[i])) @ M
    return np.abs(np.linalg.eigvals(M))


class TickMaps(NamedTuple):
    """The hovering orbit tick by tick and the tick-to-tick Jacobians (floquet.STATE and authority.INPUTS;
    on the split-cycle vehicle floquet.SPLIT_CYCLE_STATE, 25 states, and floquet.SPLIT_CYCLE_INPUTS)."""

    orbit: np.ndarray  # (N, n) x*_i at the start of tick i of the stroke
    A: np.ndarray      # (N, n, n)
    B: np.ndarray      # (N, n, 5)
    u: np.ndarray      # (5,) the orbit's command
    dt: float
    inputs: tuple = (16, 17, 18, 19, 20)  # where each input's lagged state is in x


def tick_maps(setup) -> TickMaps:
    """:class:`TickMaps` of a trimmed setup (its hovering orbit: :func:`floquet.linearise`; a split-cycle
    setup's over its stroke inputs, :data:`floquet.SPLIT_CYCLE_INPUTS`), from the same compiled tick
    program the stroke map is composed of."""
    smap = floquet.linearise(setup, hover=True)
    run = floquet.tick_program(setup)
    n = len(smap.x)
    x, orbit, As, Bs = smap.x, [], [], []
    for i in range(setup.samples):
        orbit.append(x)
        out, A, B = run(x, smap.u, i)
        As.append(A[:n])  # the last row is the tick's mean pitch: the hover condition, not a state
        Bs.append(B[:n])
        x = out[:n]
    return TickMaps(np.array(orbit), np.array(As), np.array(Bs), smap.u, setup.controller.dt,
                    tuple(floquet.input_states(setup)))


def stored_tick_maps(params: Params, scheme: str, setup) -> TickMaps:
    """:func:`tick_maps`, kept in the cache (keyed by the parameters, the scheme and the source): a later
    process designing the same vehicle (``wingbeat fly --controller periodic`` after ``wingbeat design``)
    does not linearise it again.  JSON keeps every float64 exactly, so the design is the same to the bit."""
    name = cache.key("tick-maps", params.model_key(), scheme)
    stored = cache.load("periodic", name)
    if stored is not None:
        return TickMaps(*(np.asarray(stored[f], float) for f in ("orbit", "A", "B", "u")), stored["dt"], tuple(stored["inputs"]))
    maps = tick_maps(setup)
    cache.store("periodic", name, {"orbit": maps.orbit.tolist(), "A": maps.A.tolist(), "B": maps.B.tolist(),
                                   "u": np.asarray(maps.u, float).tolist(), "dt": maps.dt, "inputs": list(maps.inputs)})
    return maps


class Gains(NamedTuple):
    K: np.ndarray   # (N, 5, 24) u - u* = -K_i (x - x*_i, position integrals)
    L: np.ndarray   # (N, 21, 6) the filter's gains
    multipliers: np.ndarray  # closed-loop (state feedback) multipliers per stroke, largest first
    filter_multipliers: np.ndarray  # the estimator error's, largest first


def box(params: Params, scheme: str = "tunable-impedance") -> tuple[np.ndarray, np.ndarray]:
    """The actuator box (lower, upper) in authority.INPUTS order (split-cycle: floquet.SPLIT_CYCLE_INPUTS)."""
    c = params.controller
    psi0, beta = math.radians(c.psi0_max_deg), math.radians(c.beta_max_deg)
    if scheme == "split-cycle":
        sc = params.split_cycle
        a_lo, a_hi = math.radians(sc.amplitude_min_deg), math.radians(sc.amplitude_max_deg)
        return (np.array([a_lo, a_lo, sc.split_min, sc.split_min, -beta]),
                np.array([a_hi, a_hi, sc.split_max, sc.split_max, beta]))
    return np.array([c.k_min, c.k_min, -psi0, -psi0, -beta]), np.array([c.k_max, c.k_max, psi0, psi0, beta])


def design_gains(maps: TickMaps, lower, upper, d: PeriodicDesign = PeriodicDesign()) -> Gains:
    """The periodic LQR with position integrals and the periodic Kalman filter of :class:`TickMaps`."""
    n_state = maps.A.shape[1]
    n = n_state + N_INTEGRAL
    scale = np.ones(n)  # the tolerance of each state: the LQR works in these units
    scale[0:3], scale[3:6], scale[6:9], scale[9:12] = d.position_m, d.velocity_m_s, d.angle_rad, d.rate_rad_s
    scale[12:14], scale[14:16] = 0.1, 20.0          # wing pitch and its rate (not weighted)
    scale[16:20] = 1e-3, 1e-3, 0.1, 0.1             # the joints' lagged states (split-cycle: fixed)
    scale[list(maps.inputs)] = d.input_fraction * (upper - lower)  # actuator states (not weighted)
    scale[n_state:] = d.integral_m_s
    weight = np.zeros(n)
    weight[0:3], weight[3:6], weight[6:9], weight[9:12] = d.position_weight, d.velocity_weight, d.angle_weight, d.rate_weight
    weight[n_state:] = 1.0
    u_scale = d.input_fraction * (upper - lower)
    T, Su = np.diag(scale), np.diag(u_scale)
    At, Bt = [], []
    for A, B in zip(maps.A, maps.B):
        Aa = np.zeros((n, n))
        Aa[:n_state, :n_state] = A
        Aa[n_state:, :3] = maps.dt * np.eye(3)  # the integrals of the position error
        Aa[n_state:, n_state:] = np.eye(3)
        Ba = np.vstack([B, np.zeros((N_INTEGRAL, N_INPUT))])
        At.append(np.linalg.solve(T, Aa @ T))
        Bt.append(np.linalg.solve(T, Ba @ Su))
    Kt, _ = periodic_lqr(At, Bt, np.diag(weight), np.eye(N_INPUT))
    K = np.array([Su @ k @ np.linalg.inv(T) for k in Kt])
    closed = np.sort(cycle_multipliers(At, Bt, Kt))[::-1]

    C = np.zeros((len(MEASURED), n_state))
    C[range(len(MEASURED)), MEASURED] = 1.0
    process = (0.02 * scale[:n_state]) ** 2  # a little on every state, so that the filter keeps listening
    process[3:6], process[9:12] = d.process_velocity_m_s ** 2, d.process_rate_rad_s ** 2
    V = np.diag([d.noise_position_m ** 2] * 3 + [d.noise_angle_rad ** 2] * 3)
    L = periodic_kalman(maps.A, C, np.diag(process), V)
    error = [A @ (np.eye(n_state) - l @ C) for A, l in zip(maps.A, L)]
    return Gains(K, L, closed, np.sort(cycle_multipliers(error))[::-1])


def prioritised_clip(u, lower, upper, share: float):
    """The command in the actuator box, each pair's (k_L, k_R), (psi0_L, psi0_R) half difference first
    (up to ``share`` of the pair's half range), its mean in what is left; beta clipped alone."""
    def pair(a, b, lo, hi):
        mid, half = 0.5 * (a + b), 0.5 * (a - b)
        half = jnp.clip(half, -0.5 * share * (hi - lo), 0.5 * share * (hi - lo))
        mid = jnp.clip(mid, lo + jnp.abs(half), hi - jnp.abs(half))
        return mid + half, mid - half
    k = pair(u[0], u[1], lower[0], upper[0])
    psi = pair(u[2], u[3], lower[2], upper[2])
    return jnp.stack([*k, *psi, jnp.clip(u[4], lower[4], upper[4])])


class State(NamedTuple):
    deviation: jnp.ndarray   # (21,) the estimated state minus the orbit's at this tick's phase (position: from origin)
    integral: jnp.ndarray    # (3,) of the position error [m s]
    origin: jnp.ndarray      # (3,) where the flight started: the orbit's position is relative to it
    reference: jnp.ndarray   # (3,) the reference point moving to the target [m]
    reference_velocity: jnp.ndarray  # (3,) [m/s]
    diag: dict


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Periodic:
    """The designed controller: the orbit, its tick maps and gains, the limits (all pytree leaves)."""

    orbit: jnp.ndarray   # (N, 21)
    A: jnp.ndarray
    B: jnp.ndarray
    K: jnp.ndarray       # (N, 5, 24)
    L: jnp.ndarray       # (N, 21, 6)
    u: jnp.ndarray       # (5,)
    lower: jnp.ndarray
    upper: jnp.ndarray
    speed: jnp.ndarray   # (3,) ahead, sideways, up [m/s]
    dt: float
    reference_gain: float
    acceleration: float
    error_radius: float
    integral_radius: float
    difference_share: float
    joints: jnp.ndarray | None = None  # split-cycle: the passive joints' (k_rot, psi_0); None: TI

    name = "periodic"
    DIAGNOSTICS = {
        "estimated_velocity": ("m/s", "the filter's body-frame velocity"),
        "reference": ("m", "the reference point moving to the target"),
        "saturated": ("1", "the command was clipped to the actuator box"),
    }

    @property
    def phases(self) -> int:
        return self.orbit.shape[0]

    @property
    def scheme(self) -> str:
        """The vehicle it flies: TI's five inputs, or the split-cycle vehicle's stroke amplitudes and splits."""
        return "tunable-impedance" if self.joints is None else "split-cycle"

    def command(self, u) -> Command:
        if self.joints is None:
            return Command(u[:2], u[2:4], u[4])
        return Command(jnp.full(2, self.joints[0]), jnp.full(2, self.joints[1]), u[4], u[:2], u[2:4])

    def init(self, trim: Command, start):
        start = jnp.asarray(start, float)
        diag = {"estimated_velocity": jnp.zeros(3), "reference": start, "saturated": jnp.asarray(False)}
        return State(jnp.zeros(self.orbit.shape[1]), jnp.zeros(N_INTEGRAL), start, start, jnp.zeros(3), diag)

    def diagnostics(self, state: State) -> dict:
        return state.diag

    def step(self, s: State, m: Measurement, ref: Reference):
        i = jnp.mod(jnp.round(m.time / self.dt).astype(int), self.phases)
        star, measured = self.orbit[i], jnp.array(MEASURED)
        # the filter's correction with this tick's reading (angles wrapped)
        innovation = jnp.concatenate([m.position - s.origin, m.angles]) - (star[measured] + s.deviation[measured])
        innovation = innovation.at[3:].set(jnp.angle(jnp.exp(1j * innovation[3:])))
        dx = s.deviation + self.L[i] @ innovation

        # the reference point: towards the target, its speed and acceleration limited (world frame;
        # the speeds are per axis of the start heading, which the controller holds)
        speed = self.reference_gain * (ref.target - s.reference)
        speed = speed * jnp.min(jnp.minimum(1.0, self.speed / jnp.maximum(jnp.abs(speed), 1e-12)))
        dv = speed - s.reference_velocity
        dv = dv * jnp.minimum(1.0, self.acceleration * self.dt / jnp.maximum(jnp.linalg.norm(dv), 1e-12))
        v_ref = s.reference_velocity + dv
        r = s.reference + v_ref * self.dt

        # the error from the moving reference: position (cut to a radius) and body-frame velocity
        attitude = rotation_matrix(quaternion_zxy(*(star[6:9] + dx[6:9])))
        e = dx.at[:3].add(s.origin - r).at[3:6].add(-(attitude.T @ v_ref))
        length = jnp.linalg.norm(e[:3])
        e = e.at[:3].multiply(jnp.minimum(1.0, self.error_radius / jnp.maximum(length, 1e-12)))
        wanted = self.u - self.K[i] @ jnp.concatenate([e, s.integral])
        u = prioritised_clip(wanted, self.lower, self.upper, self.difference_share)

        integral = s.integral + self.dt * jnp.where(jnp.abs(e[:3]) < self.integral_radius, e[:3], 0.0)
        prediction = self.A[i] @ dx + self.B[i] @ (u - self.u)  # the orbit's next phase is implicit
        diag = {"estimated_velocity": star[3:6] + dx[3:6], "reference": r,
                "saturated": jnp.any(jnp.abs(u - wanted) > 1e-12 * (self.upper - self.lower))}
        return State(prediction, integral, s.origin, r, v_ref, diag), self.command(u)


class Placement(NamedTuple):
    """Trim placement: the stroke amplitude chosen so that the hover trim's k_rot sits at ``fraction`` of the
    stiffness range, and the search that found it."""

    params: Params         # the vehicle with that amplitude (stroke.phi_0_deg)
    amplitude_deg: float
    k_rot: float           # the hover trim's stiffness there
    fraction: float        # (k_rot - k_min) / (k_max - k_min) asked for
    tried: list            # (amplitude [deg], trim k_rot or None) in the order tried


PLACEMENT_FRACTION = 0.6  # the trim 60 % of the way up the stiffness range: room to climb (softer) and descend


def place_trim(params: Params, fraction: float = PLACEMENT_FRACTION, rtol: float = 0.02, max_trims: int = 16,
               log=None) -> Placement:
    """The stroke amplitude (``stroke.phi_0_deg``; the frequency is kept, as the stroke actuator's design
    point) whose hover trim needs k_rot = k_min + ``fraction`` (k_max - k_min), to ``rtol``.

    Lift grows with the amplitude and falls with k_rot, so the trim's k_rot grows with the amplitude:
    a secant search on log k_rot, its steps at most 5 deg, from the preset's amplitude; an amplitude
    whose trim does not converge is backed off by halving the step.  One trim per step (seconds each:
    one compiled solve).  A vehicle no amplitude in [20, 89] deg trims is one InputError."""
    from ..sim.trim import trim_stiffness

    if not 0.0 < fraction < 1.0:
        raise InputError(f"fraction: the trim's place in the stiffness range must be within (0, 1) (got {fraction})")
    c = params.controller
    target = c.k_min + fraction * (c.k_max - c.k_min)
    tried = []

    def at(amplitude):
        moved = params.model_copy(update={"stroke": params.stroke.model_copy(update={"phi_0_deg": float(amplitude)})})
        k = trim_stiffness(moved)
        tried.append((float(amplitude), k))
        if log is not None:
            log(f"trim placement: amplitude {amplitude:.3f} deg -> {'no trim' if k is None else f'k_rot {k:.5g}'}")
        return moved, k

    a0 = params.stroke.phi_0_deg
    good = []  # (amplitude, log(k / target)) of trims that converged
    amplitude, step = a0, 2.0
    for _ in range(max_trims):
        moved, k = at(amplitude)
        if k is not None:
            g = math.log(k / target)
            if abs(g) <= rtol:
                return Placement(moved, float(amplitude), k, fraction, tried)
            good.append((amplitude, g))
            if len(good) >= 2:
                (a1, g1), (a2, g2) = good[-2], good[-1]
                slope = (g2 - g1) / (a2 - a1) if a2 != a1 else 0.0
                step = -g2 / slope if slope > 0 else -math.copysign(2.0, g2)
            else:
                step = -math.copysign(2.0, g)
            step = max(-5.0, min(5.0, step))
            amplitude = amplitude + step
        elif good:  # back towards the last trim that converged
            step *= 0.5
            amplitude = good[-1][0] + step
        else:  # none yet: look either side of the start, further each time
            probes = [a0 + sign * d for d in (5.0, 10.0, 20.0, 30.0) for sign in (1, -1) if 20.0 <= a0 + sign * d <= 89.0]
            if len(tried) > len(probes):
                break
            amplitude = probes[len(tried) - 1]
        if not 20.0 <= amplitude <= 89.0:
            break
    raise InputError(f"stroke.phi_0_deg: no stroke amplitude in [20, 89] deg puts the hover trim at k_rot = {target:.4g} "
                     f"({fraction:.0%} of [controller.k_min, controller.k_max]); tried "
                     + ", ".join(f"{a:.2f} deg -> {'no trim' if k is None else f'{k:.4g}'}" for a, k in tried))


class Design(NamedTuple):
    """What :func:`design` made and how: the controller and the numbers a user checks it by."""

    controller: Periodic
    maps: TickMaps
    gains: Gains
    wall_s: float


def design(params: Params, choices: PeriodicDesign | None = None, scheme: str = "tunable-impedance") -> Design:
    """The periodic LQG of these parameters at their hover trim (see the module's docstring).

    A vehicle whose trim does not exist fails in the trim (one InputError); one that these inputs cannot
    stabilise at this control rate fails here, naming the least stable closed-loop multiplier.
    ``scheme="split-cycle"``: the same design for the split-cycle vehicle (passive joints; each wing's
    stroke amplitude and split and the common stroke bias are the inputs), so that TI and SC are
    compared under controllers designed alike."""
    import time

    begin = time.perf_counter()
    d = PeriodicDesign() if choices is None else choices
    setup = flight_setup(params, scheme)
    maps = stored_tick_maps(params, scheme, setup)
    lower, upper = box(params, scheme)
    gains = design_gains(maps, lower, upper, d)
    if gains.multipliers[0] >= 1.0 or gains.filter_multipliers[0] >= 1.0:
        worst = max(gains.multipliers[0], gains.filter_multipliers[0])
        raise InputError(f"controller periodic: no stabilising design for this vehicle (closed-loop multiplier "
                         f"{worst:.4f} per stroke, must be < 1)")
    j = jnp.asarray
    controller = Periodic(j(maps.orbit), j(maps.A), j(maps.B), j(gains.K), j(gains.L), j(maps.u), j(lower), j(upper),
                          j(np.asarray(d.speed_m_s, float)), maps.dt, d.reference_gain, d.acceleration_m_s2,
                          d.error_radius_m, d.integral_radius_m, d.difference_share,
                          None if scheme != "split-cycle" else j(np.array(floquet.fixed_joints(setup))))
    return Design(controller, maps, gains, time.perf_counter() - begin)


def design_report(params: Params, fraction: float | None = PLACEMENT_FRACTION, choices: PeriodicDesign | None = None,
                  log=None) -> tuple[dict, Params, Design]:
    """Trim placement (unless ``fraction`` is None), then :func:`design`: what ``wingbeat design`` prints,
    the placed parameters and the design."""
    import time

    begin = time.perf_counter()
    placement = place_trim(params, fraction, log=log) if fraction is not None else None
    placed = params if placement is None else placement.params
    d = design(placed, choices)
    period = d.maps.dt * len(d.maps.A)
    open_mu = cycle_multipliers(d.maps.A)
    open_loop = float(np.max(open_mu[np.abs(open_mu - 1.0) > 1e-9]))  # not the integrators (x, y, z, yaw)
    rate = lambda mu: math.log(mu) / period  # noqa: E731
    c = placed.controller
    return ({
        "placement": {"amplitude_deg": placed.stroke.phi_0_deg, "preset_amplitude_deg": params.stroke.phi_0_deg,
                      "k_rot": float(d.maps.u[0]), "fraction": None if placement is None else fraction,
                      "k_range": [c.k_min, c.k_max],
                      "trims_tried": [] if placement is None else [{"amplitude_deg": a, "k_rot": k} for a, k in placement.tried]},
        "open_loop": {"largest_multiplier": open_loop, "growth_rate_per_s": rate(open_loop)},
        "closed_loop": {"largest_multiplier": float(d.gains.multipliers[0]), "growth_rate_per_s": rate(d.gains.multipliers[0]),
                        "filter_largest_multiplier": float(d.gains.filter_multipliers[0]),
                        "filter_growth_rate_per_s": rate(d.gains.filter_multipliers[0])},
        "needs": {"control_rate_hz": c.rate_hz, "gains_per_stroke": len(d.maps.A),
                  "measured": ["position", "roll, pitch, yaw (ZXY)", "stroke phase (the flight's time)"]},
        "design": (PeriodicDesign() if choices is None else choices)._asdict(),
        "wall_s": time.perf_counter() - begin,
    }, placed, d)


def report_text(report: dict) -> str:
    pl, cl, ol = report["placement"], report["closed_loop"], report["open_loop"]
    lines = []
    if pl["fraction"] is not None:
        lines.append(f"trim placement: stroke amplitude {pl['amplitude_deg']:.3f} deg (preset {pl['preset_amplitude_deg']:g}) puts "
                     f"the hover trim at {pl['fraction']:.0%} of "
                     f"[{pl['k_range'][0]:g}, {pl['k_range'][1]:g}] N m/rad ({len(pl['trims_tried'])} trims; the hovering orbit's k_rot: "
                     f"{pl['k_rot']:.4g})")
    else:
        lines.append(f"no trim placement: stroke amplitude {pl['amplitude_deg']:g} deg, hover trim k_rot = {pl['k_rot']:.4g} N m/rad")
    lines.append(f"open loop: largest Floquet multiplier {ol['largest_multiplier']:.4f} per stroke ({ol['growth_rate_per_s']:+.2f} 1/s)")
    lines.append(f"closed loop (periodic LQR): largest multiplier {cl['largest_multiplier']:.4f} ({cl['growth_rate_per_s']:+.2f} 1/s); "
                 f"filter {cl['filter_largest_multiplier']:.4f} ({cl['filter_growth_rate_per_s']:+.2f} 1/s)")
    n = report["needs"]
    lines.append(f"needs: control at {n['control_rate_hz']:g} Hz ({n['gains_per_stroke']} gains per stroke); measures "
                 + ", ".join(n["measured"]))
    lines.append(f"designed in {report['wall_s']:.1f} s")
    if "fly_with" in report:
        lines.append(f"fly it: {report['fly_with']}")
    return "\n".join(lines)


TRADEOFF_FRACTIONS = (0.3, 0.45, 0.6, 0.75, 0.9)


def _stroke_with(maps: TickMaps, setup, k_rot: float) -> float:
    """The mean vertical acceleration [m/s^2] over one stroke from the hovering orbit with both joints (and
    their lagged states) at ``k_rot``, the rest of the command held: how much the stiffness can climb or sink."""
    x = np.array(maps.orbit[0])
    u = np.array(maps.u)
    u[0:2] = x[16:18] = k_rot
    end = np.asarray(jax.jit(lambda vm, a, b: floquet.flow(setup._replace(vehicle=vm, trim=None), a, b))(setup.vehicle, x, u))
    world = lambda y: rotation_matrix(quaternion_zxy(*y[6:9])) @ y[3:6]  # noqa: E731
    return float((world(end) - world(x))[2] / (len(maps.A) * maps.dt))


def placement_tradeoff(params: Params, fractions=TRADEOFF_FRACTIONS, log=None) -> list[dict]:
    """For each trim placement ``fraction``: the amplitude it chooses, the climb and sink margins (mean
    vertical acceleration in g over one stroke with both joints at k_min, resp. k_max, from the hovering
    orbit) and the stroke power of a 1 s hover under the periodic LQG designed there (mean positive power
    of the one stroke actuator, both wings, body-relative forces as flown), in W per N of weight."""
    from ..analysis.power import flight_samples
    from ..sim.scenario_config import make_scenario
    from ..sim.scenarios import fly

    rows = []
    for fraction in fractions:
        placed = place_trim(params, fraction).params
        d = design(placed)
        setup = flight_setup(placed)
        g = placed.environment.g
        c = placed.controller
        hover = make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=1.0)
        rec, _ = fly(setup, hover, d.controller)
        stroke = flight_samples(setup, placed, rec, hover).stroke_power.sum(axis=-1)
        row = {"fraction": fraction, "amplitude_deg": placed.stroke.phi_0_deg, "k_rot": float(d.maps.u[0]),
               "climb_g": _stroke_with(d.maps, setup, c.k_min) / g, "sink_g": -_stroke_with(d.maps, setup, c.k_max) / g,
               "stroke_W_per_N": float(np.maximum(stroke, 0.0).mean() / placed.weight),
               "crashed": bool(rec.crash.any())}
        rows.append(row)
        if log is not None:
            log(f"trade-off: fraction {fraction:.2f}: amplitude {row['amplitude_deg']:.2f} deg, climb {row['climb_g']:+.3f} g, "
                f"sink {row['sink_g']:+.3f} g, stroke {row['stroke_W_per_N']:.1f} W/N")
    return rows


def tradeoff_figure(rows: list[dict], path):
    """Margin against stroke power over the trim placements."""
    from ..figures.plots import _save, plt

    f = [r["fraction"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.0, 3.6))
    a.plot(f, [r["climb_g"] for r in rows], "o-", label="climb: both joints at k_min")
    a.plot(f, [r["sink_g"] for r in rows], "s-", label="sink: both joints at k_max")
    a.set_xlabel("trim placement: (k_rot - k_min) / (k_max - k_min)")
    a.set_ylabel("vertical acceleration over a stroke [g]")
    a.legend(fontsize=8)
    b.plot([r["stroke_W_per_N"] for r in rows], [r["climb_g"] for r in rows], "o-")
    for r in rows:
        b.annotate(f"{r['amplitude_deg']:.1f} deg", (r["stroke_W_per_N"], r["climb_g"]), fontsize=7)
    b.set_xlabel("hover stroke power [W/N]")
    b.set_ylabel("climb margin [g]")
    fig.tight_layout()
    return _save(fig, path)


def placement_figure(report: dict, path):
    """The trim placement's search: the hover trim's k_rot at each stroke amplitude tried, and the target."""
    from ..figures.plots import _save, plt

    pl = report["placement"]
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    tried = [(t["amplitude_deg"], t["k_rot"]) for t in pl["trims_tried"] if t["k_rot"] is not None]
    if tried:
        a, k = zip(*sorted(tried))
        ax.plot(a, k, "o-", color="C0", label="hover trim k_rot at the amplitudes tried")
    ax.axhspan(*pl["k_range"], color="0.9", label="actuator range [k_min, k_max]")
    ax.axhline(pl["k_rot"], color="C3", ls="--", label=f"placed: {pl['amplitude_deg']:.2f} deg")
    ax.set_xlabel("stroke amplitude phi_0 [deg]")
    ax.set_ylabel("hover trim k_rot [N m/rad]")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    return _save(fig, path)


def periodic(params: Params, choices: PeriodicDesign | None = None) -> Periodic:
    """The controller (the factory ``--controller periodic`` calls)."""
    return design(params, choices).controller


def periodic_split_cycle(params: Params, choices: PeriodicDesign | None = None) -> Periodic:
    """The same design on the split-cycle vehicle (``--controller periodic-split-cycle``)."""
    return design(params, choices, "split-cycle").controller


__all__ = ["periodic_split_cycle", "PeriodicDesign", "Periodic", "Design", "Placement", "place_trim", "design_report", "report_text",
           "placement_figure", "PLACEMENT_FRACTION", "placement_tradeoff", "tradeoff_figure", "TickMaps", "Gains", "design", "periodic", "tick_maps",
           "stored_tick_maps", "design_gains", "periodic_lqr", "periodic_kalman", "cycle_multipliers", "prioritised_clip", "box"]
