"""The two-winged vehicle: wing forces and lever arms in the body frame (Section 5, Eqs 34-35).

Both wings share the stroke phi = phi_0 cos(omega t) + beta (Eq 37); each has its own pitch state
(psi, psi') obeying Eq 29 with its own joint (k_rot, psi_0).  Each wing gets its own split-cycle
waveform (``wing.split_phase``) instead when the parameters configure one (``VehicleModel.strokes``,
fixed, shared by every flight of a batch) or when the state carries a commanded stroke shape
(``VehicleState.amplitude`` and ``split``, per flight, behind first-order lags like the joints: the
split-cycle vehicle).  The commanded joint settings and
stroke bias reach the vehicle through first-order "filter/actuator" lags (Fig 12), which are part
of the continuous state.  Geometry (docs/conventions.md, "Wing geometry"): phi > 0 sweeps a wing
forwards; the left wing is on +y.  As in the paper (Section 3) the aerodynamics sees only the
stroke motion; with ``aero.body_relative`` each blade element sees its velocity through the air,
the body's velocity and rotation and the wind included (docs/conventions.md, "Moving air").

The integrators work on :class:`Flat`, the state as a tuple of scalars: written out component by
component, a batch of flights then runs as a few fused elementwise loops per RK4 step.  Flights use
:func:`multirate_step` (the stiff wing pitch at a short step, the body at a long one), a single
flight in Flat's paired layout (arrays: fewer kernels); :func:`rk4_step` integrates the coupled
system, :func:`derivative`, as one (the scalar layout only).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .aero import SpanRule, element_flow, flow_forces, span_rule, wing_forces_trig
from .body import BodyModel, BodyState, body_model, newton_euler, world_to_body
from ..compile_flags import optimising
from ..params import Params
from .planform import Planform
from .trig import library_sincos, sincos as vector_sincos
from .wing import WingModel, pitch_acceleration, pitch_response, split_phase, wing_model

LEFT, RIGHT = 1.0, -1.0  # the sign of y of each wing
SIDES = (LEFT, RIGHT)  # the same for a (left, right) pair of arrays (an array made at each use: sim/precision.py)
PER_WING = ("k_rot", "psi_0", "amplitude", "split")  # the fields of Command with a value per wing


class VehicleModel(NamedTuple):
    wing: WingModel
    body: BodyModel
    H_0: float       # CoP height above the CoM at psi = 0 [m]
    U_0: float       # CoP ahead of the CoM at phi = 0 [m] (negative: behind)
    half_width: float  # W_body / 2 [m]
    r_cop: float     # spanwise CoP from the wing root, R_0 - W_body / 2 [m]
    beta_rate: float   # filter crossovers [rad/s]
    k_rate: float
    psi0_rate: float
    span: SpanRule | None = None  # the blade-element stations when aero.body_relative, else None
    stroke_rate: float = 40.0  # crossover of the stroke shape's lags (amplitude, split) [rad/s]
    strokes: tuple | None = None  # configured per-wing strokes ((amplitude, split) left, right); None: Eq 22's


def vehicle_model(params: Params, switchable: bool = False) -> VehicleModel:
    """The vehicle of these parameters; ``switchable``: see :func:`wingbeat.physics.wing.wing_model`."""
    b, c = params.body, params.controller
    span = None
    if params.aero.body_relative:
        span = span_rule(Planform.from_wing(params.wing), params.numerics.span_nodes)._replace(radius=params.wing.R_W)
    strokes = None if params.stroke.sinusoidal else params.stroke.wing_shapes()
    return VehicleModel(wing_model(params, switchable=switchable), body_model(params), b.H_0, b.U_0, b.W_body / 2,
                        b.R_0 - b.W_body / 2, c.beta_crossover, c.k_crossover, c.psi0_crossover, span,
                        params.split_cycle.crossover, strokes)


class VehicleState(NamedTuple):
    """The state with array fields: what the rest of the package passes around and records."""

    body: BodyState
    psi: jnp.ndarray      # (left, right) pitch angles [rad]
    psi_dot: jnp.ndarray  # (left, right) [rad/s]
    k_rot: jnp.ndarray    # (left, right) joint stiffness after the actuator lag [N m/rad]
    psi_0: jnp.ndarray    # (left, right) joint set points after the actuator lag [rad]
    beta: jnp.ndarray     # stroke bias after the actuator lag [rad]
    amplitude: jnp.ndarray | None = None  # (left, right) stroke amplitudes after their lag [rad]; None: the
    split: jnp.ndarray | None = None      # shared sinusoid of Eq 22; split: the downstroke's fraction of the period


class Command(NamedTuple):
    """What the controller asks of the actuators, held for one control period."""

    k_rot: jnp.ndarray   # (left, right)
    psi_0: jnp.ndarray   # (left, right)
    beta: jnp.ndarray
    amplitude: jnp.ndarray | None = None  # (left, right) [rad]: split-cycle stroke actuators; None holds the
    split: jnp.ndarray | None = None      # stroke shape as it is (a vehicle without one has the sinusoid)


class Wing(NamedTuple):
    psi: jnp.ndarray
    psi_dot: jnp.ndarray
    k_rot: jnp.ndarray
    psi_0: jnp.ndarray
    amplitude: jnp.ndarray | None = None
    split: jnp.ndarray | None = None


class Flat(NamedTuple):
    """VehicleState as scalars: position, body velocity, quaternion and rates as tuples, one Wing per side.

    Every leaf a scalar per flight keeps a vmapped batch as a few long elementwise loops (measured:
    about twice the flights per second of array-valued fields on XLA:CPU; see bench/).  A single
    flight runs faster the other way (``flatten(..., paired=True)``): its time is the number of
    kernels, and arrays make one kernel of what scalars make several of."""

    position: tuple  # paired layout (flatten): each of these four an array,
    velocity: tuple
    attitude: tuple
    rates: tuple
    left: Wing       # both wings as (left, right) arrays,
    right: Wing      # and None
    beta: jnp.ndarray


def flatten(s: VehicleState, paired: bool = False) -> Flat:
    """``paired``: the layout :func:`multirate_step` takes with ``paired``, the body's vectors as arrays
    and both wings in ``left`` as (left, right) arrays (``right`` None): the state's own arrays."""
    b = s.body
    if paired:
        return Flat(b.position, b.velocity, b.attitude, b.rates,
                    Wing(s.psi, s.psi_dot, s.k_rot, s.psi_0, s.amplitude, s.split), None, s.beta)
    shaped = s.amplitude is not None
    wing = lambda i: Wing(s.psi[i], s.psi_dot[i], s.k_rot[i], s.psi_0[i],  # noqa: E731
                          s.amplitude[i] if shaped else None, s.split[i] if shaped else None)
    return Flat(tuple(b.position), tuple(b.velocity), tuple(b.attitude), tuple(b.rates), wing(0), wing(1), s.beta)


def unflatten(f: Flat) -> VehicleState:
    if f.right is None:  # paired
        return VehicleState(BodyState(*f[:4]), *f.left[:4], jnp.asarray(f.beta), *f.left[4:])
    stack = jnp.stack
    pair = lambda name: stack([getattr(f.left, name), getattr(f.right, name)])  # noqa: E731
    body = BodyState(stack(f.position), stack(f.velocity), stack(f.attitude), stack(f.rates))
    shaped = f.left.amplitude is not None
    return VehicleState(body, pair("psi"), pair("psi_dot"), pair("k_rot"), pair("psi_0"), jnp.asarray(f.beta),
                        pair("amplitude") if shaped else None, pair("split") if shaped else None)


def wing_wrench(model: VehicleModel, side, sin_phi, cos_phi, sin_psi, cos_psi, lift, thrust):
    """Body-frame force (Eq 34) and moment about the CoM (Eq 35) of one wing; elementwise.

    Eq 34 with phi measured positive forwards: F = (F_T cos phi, -side F_T sin phi, F_L).
    Eq 35: D = (U, side R, H) with U = U_0 + r sin phi + z_CoP sin psi cos phi,
    R = W/2 + r cos phi - z_CoP sin psi sin phi and H = H_0 + z_CoP (1 - cos psi): the CoP swings
    with the stroke about the root and, hanging z_CoP below the pitch axis, with the pitch.
    """
    z = model.wing.z_cop
    fx, fy, fz = thrust * cos_phi, -side * thrust * sin_phi, lift
    u = model.U_0 + model.r_cop * sin_phi + z * sin_psi * cos_phi
    r = side * (model.half_width + model.r_cop * cos_phi - z * sin_psi * sin_phi)
    h = model.H_0 + z * (1.0 - cos_psi)
    return (fx, fy, fz), (r * fz - h * fy, h * fx - u * fz, u * fy - r * fx)


class Actuators(NamedTuple):
    """The joints and the stroke bias (and shape) as applied at one instant (after the lags).

    In the paired layout (:func:`multirate_step`) each (left, right) tuple holds one array instead."""

    k_rot: tuple    # (left, right) [N m/rad]
    psi_0: tuple    # (left, right) [rad]
    beta: jnp.ndarray
    beta_dot: jnp.ndarray
    amplitude: tuple | None = None  # (left, right) [rad]; None: the shared sinusoid
    split: tuple | None = None
    amplitude_dot: tuple | None = None
    split_dot: tuple | None = None


def wing_strokes(model: VehicleModel, t, act: Actuators, sincos=library_sincos):
    """(phi, phi') of each wing at time t: the shared phi_0 cos(omega t) + beta (Eqs 22, 37), or each
    wing's split-cycle waveform, configured or (with its lagged amplitude and split, their rates
    included in phi') commanded.  ``sincos``: :func:`wingbeat.physics.trig.library_sincos` or its
    vectorised ``sincos`` (:func:`multirate_step`)."""
    w = model.wing
    if act.amplitude is None and model.strokes is None:
        sin, cos = sincos(w.omega * t)
        phi = w.phi_0 * cos + act.beta  # Eq 37
        phi_dot = -w.phi_0 * w.omega * sin + act.beta_dot
        return ((phi, phi_dot),) * 2
    shapes = model.strokes if act.amplitude is None else zip(act.amplitude, act.split)
    out = []
    held = act.amplitude_dot is None  # the shape held: no rates of amplitude and split to add
    for i, (a, tau) in enumerate(shapes):
        theta, rate, d_split = split_phase(w.omega * t, tau)
        sin, cos = sincos(theta)
        if held:
            out.append((a * cos + act.beta, -a * sin * (w.omega * rate) + act.beta_dot))
        else:
            phase_rate = w.omega * rate + d_split * act.split_dot[i]
            out.append((a * cos + act.beta, act.amplitude_dot[i] * cos - a * sin * phase_rate + act.beta_dot))
    return tuple(out)


def wing_stroke_accelerations(model: VehicleModel, t, act: Actuators, sincos=library_sincos):
    """phi'' of each wing, as :func:`wing_strokes` lists them: its phi' differentiated in time (forward
    mode), with the lagged bias and shape moving as they do while a command is held (x' as given,
    and x'' = -rate x' for each lag's rate)."""
    def rates(sigma):
        moved = act._replace(beta=act.beta + sigma * act.beta_dot, beta_dot=act.beta_dot * (1.0 - sigma * model.beta_rate))
        if act.amplitude_dot is not None:
            def along(x, dx):
                return tuple(a + sigma * d for a, d in zip(x, dx)), tuple(d * (1.0 - sigma * model.stroke_rate) for d in dx)

            (amplitude, amplitude_dot), (split, split_dot) = along(act.amplitude, act.amplitude_dot), along(act.split,
                                                                                                          act.split_dot)
            moved = moved._replace(amplitude=amplitude, amplitude_dot=amplitude_dot, split=split, split_dot=split_dot)
        return tuple(phi_dot for _, phi_dot in wing_strokes(model, t + sigma, moved, sincos))

    return jax.jvp(rates, (jnp.zeros(()),), (jnp.ones(()),))[1]


class AirMotion(NamedTuple):
    """The body's motion through the air, body frame (tuples): what body-relative blade elements see."""

    velocity: tuple  # CoM velocity relative to the air, v - R^T w [m/s]
    rates: tuple     # omega [rad/s]


def element_air(model: VehicleModel, side, sin_phi, cos_phi, air: AirMotion):
    """(a_s, a_z, b_s, b_z) of :func:`wingbeat.physics.aero.body_relative_forces` for one wing.

    An element at distance x R_W from the wing root (U_0, side W/2, H_0) along the span
    e = (sin phi, side cos phi, 0) moves through the air at V + omega x root + x R_W omega x e on
    top of its stroke velocity; its parts along s = (cos phi, -side sin phi, 0) and z are
    a + x R_W b, with omega x e . s = -side omega_z and omega x e . z = side omega_x cos phi - omega_y sin phi.
    """
    (vx, vy, vz), (p, q, r) = air
    u0, y0, h0 = model.U_0, side * model.half_width, model.H_0
    ax, ay, az = vx + q * h0 - r * y0, vy + r * u0 - p * h0, vz + p * y0 - q * u0  # V + omega x root
    return (ax * cos_phi - side * ay * sin_phi, az, -side * r, side * p * cos_phi - q * sin_phi)


class WingKinematics(NamedTuple):
    """What both wings' forces need at one instant that their pitch does not change: the stroke, and
    with body-relative aerodynamics the air at each blade element.  One entry per wing (one in all for
    the paired layout).  :func:`multirate_step` computes it once for each of its stage times, ahead of
    the pitch integration, so that the compiled program does not compute it again for every result
    that depends on it (XLA:CPU fuses each result with everything it needs)."""

    strokes: tuple       # (phi, phi') of each wing
    trig: tuple          # (sin phi, cos phi) of each wing
    accel: tuple | None  # phi'' of each wing (added mass), else None
    flow: tuple | None   # ElementFlow of each wing (body-relative aerodynamics), else None


def stroke_kinematics(model: VehicleModel, t, act: Actuators, paired: bool = False,
                      sincos=library_sincos) -> WingKinematics:
    """The stroke part of :class:`WingKinematics` at time t with the actuators ``act`` (``flow`` None)."""
    w = model.wing
    strokes = wing_strokes(model, t, act, sincos)
    accel = None if w.form is None else wing_stroke_accelerations(model, t, act, sincos)  # phi'' of each wing (added mass)
    shared = act.amplitude is None and model.strokes is None  # one phi for both wings
    if paired:
        pairs = len(strokes) == 2 and not shared  # the configured strokes: one per wing, to pair
        strokes = (tuple(jnp.stack(x) for x in zip(*strokes)),) if pairs else strokes[:1]
        if accel is not None:
            accel = (jnp.stack(accel),) if pairs else accel[:1]
    wings = 1 if paired else 2
    trig = sincos(strokes[0][0]) if shared else None  # its sine and cosine once
    trig = tuple(trig or sincos(phi) for phi, _ in strokes)
    return WingKinematics(strokes * (wings // len(strokes)), trig * (wings // len(trig)), accel, None)


def wing_kinematics(model: VehicleModel, t, act: Actuators, air: AirMotion | None = None,
                    paired: bool = False, stroke: WingKinematics | None = None, sincos=library_sincos) -> WingKinematics:
    """The :class:`WingKinematics` at time t with the actuators ``act`` and the body moving through the
    air as ``air`` (:func:`pitch_and_wrench`); ``stroke``: its :func:`stroke_kinematics`, if computed."""
    kin = stroke_kinematics(model, t, act, paired, sincos) if stroke is None else stroke
    if model.span is None:
        return kin
    still = AirMotion((0.0,) * 3, (0.0,) * 3) if air is None else air
    return kin._replace(flow=tuple(element_flow(model.span, phi_dot, element_air(model, side, sin_phi, cos_phi, still))
                                   for side, (_, phi_dot), (sin_phi, cos_phi) in
                                   zip((jnp.asarray(SIDES),) if paired else (LEFT, RIGHT), kin.strokes, kin.trig)))


def pitch_and_wrench(model: VehicleModel, t, pitch, act: Actuators, air: AirMotion | None = None,
                     paired: bool = False, sincos=library_sincos):
    """Eq 29 for both wings and their total force and moment on the body (Eqs 34-35).

    ``pitch`` is ((psi, psi') left, (psi, psi') right); returns its time derivative and the wrench
    (force, moment), body frame.  The paper's wings see only the stroke (Section 3); with body-relative
    aerodynamics (``model.span`` set) they also see ``air``, the body's motion through the air.

    ``paired``: both wings as one, whose values are (left, right) arrays: ``pitch`` is (psi, psi'),
    each per-wing field of ``act`` holds one such array, and the derivative comes back so.  Every
    wing formula is elementwise, so one pass computes both wings: fewer, larger kernels, which is
    what a single flight's time is made of.  ``sincos``: as for :func:`wing_strokes`.
    """
    return pitch_and_wrench_given(model, wing_kinematics(model, t, act, air, paired, sincos=sincos), pitch, act, paired,
                                  sincos)


def pitch_and_wrench_given(model: VehicleModel, kin: WingKinematics, pitch, act: Actuators, paired: bool = False,
                           sincos=library_sincos):
    """:func:`pitch_and_wrench` with the wings' kinematics given (:func:`wing_kinematics`)."""
    w = model.wing
    force, torque, rates = [0.0] * 3, [0.0] * 3, []
    for i, (side, (psi, psi_dot), k_rot, psi_0, (_, phi_dot), (sin_phi, cos_phi)) in enumerate(
            zip((jnp.asarray(SIDES),) if paired else (LEFT, RIGHT), (pitch,) if paired else pitch, act.k_rot, act.psi_0, kin.strokes, kin.trig)):
        sin_psi, cos_psi = sincos(psi)
        if kin.flow is None:
            f = wing_forces_trig(w, sin_psi, cos_psi, psi_dot, phi_dot)
        else:
            f = flow_forces(w, model.span, kin.flow[i], sin_psi, cos_psi, psi_dot)
        if kin.accel is None:
            psi_ddot = pitch_acceleration(w, k_rot, psi_0, psi, psi_dot, f.normal)
        else:
            psi_ddot, f = pitch_response(w, k_rot, psi_0, psi, sin_psi, cos_psi, psi_dot, phi_dot, kin.accel[i], f)
        wf, wm = wing_wrench(model, side, sin_phi, cos_phi, sin_psi, cos_psi, f.lift, f.thrust)
        force = [a + b for a, b in zip(force, wf)]
        torque = [a + b for a, b in zip(torque, wm)]
        rates.append((psi_dot, psi_ddot))
    if paired:
        return rates[0], ([f[0] + f[1] for f in force], [m[0] + m[1] for m in torque])
    return tuple(rates), (force, torque)


def _pitch(s: Flat):
    return ((s.left.psi, s.left.psi_dot), (s.right.psi, s.right.psi_dot))


def body_wind(wind, t, body):
    """The wind at the CoM seen in the body frame (a tuple), or None in still air.

    ``wind(t, position)`` is a world-frame wind field (:mod:`wingbeat.physics.wind`); ``body`` is
    (position, velocity, attitude, rates)."""
    return None if wind is None else world_to_body(body[2], wind(t, body[0]))


def air_motion(body, wind_b) -> AirMotion:
    """The body's motion through the air from its state and the body-frame wind (None: still air)."""
    v = body[1] if wind_b is None else tuple(a - b for a, b in zip(body[1], wind_b))
    return AirMotion(v, body[3])


def _body_derivative(model: VehicleModel, body, wrench, ext_force, ext_torque, wind_b=None):
    """d/dt of body = (position, velocity, attitude, rates) under the wings' wrench and an external one."""
    force = [a + b for a, b in zip(wrench[0], ext_force)]
    torque = [a + b for a, b in zip(wrench[1], ext_torque)]
    return newton_euler(model.body, body[1], body[2], body[3], force, torque, wind_b)


def derivative(model: VehicleModel, t, s: Flat, cmd: Command, ext_force, ext_torque, wind=None) -> Flat:
    """d/dt of the whole vehicle: actuator lags, both pitch ODEs (Eq 29) and the body (Eqs 32-33)."""
    beta_dot = model.beta_rate * (cmd.beta - s.beta)
    sides = (s.left, s.right)
    shape = _stroke_shape(model, sides, cmd, lambda x, target: x)  # now
    act = Actuators((s.left.k_rot, s.right.k_rot), (s.left.psi_0, s.right.psi_0), s.beta, beta_dot, *shape)
    wind_b = body_wind(wind, t, s[:4])
    pitch, wrench = pitch_and_wrench(model, t, _pitch(s), act, air_motion(s[:4], wind_b))
    p_dot, v_dot, q_dot, om_dot = _body_derivative(model, s[:4], wrench, ext_force, ext_torque, wind_b)
    held = (None, None) if shape[0] is None else (0.0, 0.0)  # no shape, or one held
    lags = [Wing(*rate, model.k_rate * (cmd.k_rot[i] - wing.k_rot), model.psi0_rate * (cmd.psi_0[i] - wing.psi_0),
                 *(held if shape[2] is None else (shape[2][i], shape[3][i])))
            for i, (rate, wing) in enumerate(zip(pitch, sides))]
    return Flat(p_dot, v_dot, q_dot, om_dot, lags[0], lags[1], beta_dot)


def _stroke_shape(model: VehicleModel, sides, cmd: Command, toward):
    """The stroke-shape fields of :class:`Actuators` (amplitude, split and their rates), each a pair:
    all None without a shape state, the rates None when the command holds the shape.  ``toward(x,
    target)`` is a value lagging at ``model.stroke_rate``, at the instant wanted."""
    if sides[0].amplitude is None:
        return (None,) * 4
    if cmd.amplitude is None:
        return tuple(w.amplitude for w in sides), tuple(w.split for w in sides), None, None
    amp = tuple(toward(w.amplitude, cmd.amplitude[i]) for i, w in enumerate(sides))
    split = tuple(toward(w.split, cmd.split[i]) for i, w in enumerate(sides))
    return (amp, split, tuple(model.stroke_rate * (cmd.amplitude[i] - x) for i, x in enumerate(amp)),
            tuple(model.stroke_rate * (cmd.split[i] - x) for i, x in enumerate(split)))


class LagDecay(NamedTuple):
    """exp(-rate sigma) of each actuator lag of Fig 12, sigma after a step's start."""

    k_rot: jnp.ndarray
    psi_0: jnp.ndarray
    beta: jnp.ndarray
    stroke: jnp.ndarray


LAG_RATES = {"k_rot": "k_rate", "psi_0": "psi0_rate", "beta": "beta_rate", "stroke": "stroke_rate"}  # VehicleModel's


def _decay(model: VehicleModel, lag: str, sigma):
    return jnp.exp(-getattr(model, LAG_RATES[lag]) * sigma)


def lag_decay(model: VehicleModel, sigma) -> LagDecay:
    """The :class:`LagDecay` at sigma (a scalar, or an array of them)."""
    return LagDecay(*(_decay(model, lag, sigma) for lag in LagDecay._fields))


def lagged(model: VehicleModel, sides, beta, cmd: Command, sigma, decay: LagDecay | None = None) -> Actuators:
    """The joints, bias and stroke shape sigma after a step's start, from ``sides`` (the left and right
    :class:`Wing`) and ``beta`` there, the command held: the first-order lags of Fig 12 solved
    exactly, x(sigma) = x_c + (x - x_c) exp(-rate sigma), with their rates.  ``decay``: the
    :func:`lag_decay` at sigma, if computed ahead."""
    def toward(x, target, lag):
        # without a decay, each use its own exp: one shared changes XLA's fusion, and under
        # compile_flags.QUICK the split-cycle vehicle's tick maps in their last bit
        return target + (x - target) * (_decay(model, lag, sigma) if decay is None else getattr(decay, lag))

    b = toward(beta, cmd.beta, "beta")
    shape = _stroke_shape(model, sides, cmd, lambda x, target: toward(x, target, "stroke"))
    return Actuators(tuple(toward(w.k_rot, cmd.k_rot[i], "k_rot") for i, w in enumerate(sides)),
                     tuple(toward(w.psi_0, cmd.psi_0[i], "psi_0") for i, w in enumerate(sides)),
                     b, model.beta_rate * (cmd.beta - b), *shape)


def _axpy(a, x, y):
    return jax.tree_util.tree_map(lambda xi, yi: yi + a * xi, x, y)


def _rk4_combine(y, k1, k2, k3, k4, h):
    return jax.tree_util.tree_map(lambda y0, a, b, c, d: y0 + h / 6 * (a + 2 * b + 2 * c + d), y, k1, k2, k3, k4)


def _normalised(s: Flat) -> Flat:
    w, x, y, z = s.attitude
    norm = jnp.sqrt(w * w + x * x + y * y + z * z)
    return s._replace(attitude=s.attitude / norm if s.right is None else (w / norm, x / norm, y / norm, z / norm))


def rk4_step(model: VehicleModel, t, s: Flat, h, cmd: Command, ext_force=(0.0,) * 3, ext_torque=(0.0,) * 3,
             wind=None) -> Flat:
    """One classical RK4 step of the whole vehicle; the quaternion is renormalised afterwards.

    The reference for :func:`multirate_step`, which the flights use."""
    def f(tt, ss):
        return derivative(model, tt, ss, cmd, ext_force, ext_torque, wind)

    k1 = f(t, s)
    k2 = f(t + 0.5 * h, _axpy(0.5 * h, k1, s))
    k3 = f(t + 0.5 * h, _axpy(0.5 * h, k2, s))
    k4 = f(t + h, _axpy(h, k3, s))
    return _normalised(_rk4_combine(s, k1, k2, k3, k4, h))


def multirate_step(model: VehicleModel, t, s: Flat, h, substeps: int, cmd: Command,
                   ext_force=(0.0,) * 3, ext_torque=(0.0,) * 3, scan_substeps: bool = False, wind=None,
                   paired: bool = False) -> Flat:
    """One body step h: the wing pitch in ``substeps`` (even) classical RK4 steps, then the body in one.

    The wings do not depend on the body, so they run first, at the short step their stiff pitch
    dynamics needs (damping rates of thousands of 1/s); the body's RK4 then takes their force and
    moment at the times its stages need (t, t + h/2, t + h), which fall on wing steps.  The body's
    fastest mode is its rotational damping, b_omega / J = 100 1/s.  The actuator lags, linear with
    the command held, are solved exactly: x(t + s) = x_c + (x(t) - x_c) exp(-rate s).

    The wing substeps are unrolled, or with ``scan_substeps`` run in a ``lax.scan`` (two nested: one per
    half of the step), a graph ``substeps`` times smaller, which compiles faster and runs faster
    (docs/api.md, "Compiled form").  XLA:CPU fuses each result of a compiled loop with everything it
    depends on, so a value that feeds several results is computed again for each.  So the scan keeps
    nothing but the pitch, the stroke at every stage is computed ahead of it, and the wrenches the body
    needs come from a ``lax.map`` whose results are kept.  Against one scan whose every substep also
    gave its wrench, 255 target seeks of 6 s ran 1.3-1.4 times faster with the paper's wings and 2.3
    times faster with body-relative ones (12.1 s -> 5.1-5.3 s, 2 cores).
    ``paired`` takes and gives the paired layout of :func:`flatten`: the body's vectors as arrays and
    both wings' pitch as (left, right) arrays (:func:`pitch_and_wrench`).  A single flight then runs
    about 1.8 times faster (82 kernels per body step, not 152); a vmapped batch runs faster without
    (its scalars are long vectors already).  The two agree to rounding.

    ``wind(t, position)`` is a world-frame wind field or None; the body's drag sees it at each of its
    stages' times, at the step's start position.  Body-relative wings (``model.span`` set) need the
    body's motion through the air during the wing substeps, before the body step is taken: it is
    extrapolated linearly from the step's start, with the body's acceleration there (the wings'
    wrench at t gives it), so that the coupling error is second order in h, like the rest of the step.

    The scanned substeps take their sines and cosines from :func:`wingbeat.physics.trig.sincos`,
    arithmetic that XLA:CPU vectorises, where the unrolled ones call the C library
    (``library_sincos``): in a loop body the arithmetic is compiled once and pays for itself (a batch
    of 1024 runs 1.7 times faster); unrolled, every copy of it lengthens the compile (used everywhere,
    it lengthened a trim's compile by 57 % and the suite by 77 s) while a single flight gains 8 %
    (docs/conventions.md, "Sine and cosine").  With LLVM's optimisation off (``compile_flags.SUITE``, the
    test suite) the arithmetic is not vectorised and only lengthens the compile, so the C library's is
    used there too (measured: the suite's compiling 227 -> 309 s with it).
    """
    sincos = vector_sincos if scan_substeps and optimising() else library_sincos
    hw = h / substeps
    b = s[:4]  # position, velocity, attitude, rates: arrays when paired, tuples of scalars when not
    if paired:  # one side whose fields are (left, right) arrays, and a command to match
        sides = (s.left,)
        pitch = (s.left.psi, s.left.psi_dot)
        cmd = cmd._replace(**{f: (getattr(cmd, f),) for f in PER_WING if getattr(cmd, f) is not None})
    else:
        sides = (s.left, s.right)
        pitch = _pitch(s)
    start_pitch = pitch

    # the wind at the step's start, middle and end, all at its start position (2 ms moves the body mm)
    winds = None if wind is None else [wind(t + c * h, b[0]) for c in (0.0, 0.5, 1.0)]

    def body(stage, b, wrench):  # stage 0, 1, 2: the step's start, middle, end
        wb = None if winds is None else world_to_body(b[2], winds[stage])
        d = _body_derivative(model, b, wrench, ext_force, ext_torque, wb)
        return tuple(jnp.stack(x) for x in d) if paired else d  # paired: each derivative one kernel

    wind_b = None if winds is None else world_to_body(b[2], winds[0])

    # scanned: exp(-rate sigma) of each lag at every stage, computed ahead.  In the scan each was a scalar
    # kernel of its own (XLA:CPU does not copy an exp into its consumers): 12 a substep, which took a third
    # of the substep's time (JAX profiler, 256 flights); a table's entries fuse into the kernels that use them
    decays = None  # scanned: the lag_decay at every stage

    def actuators(sigma, j=None):
        decay = None if decays is None or j is None else LagDecay(*(table[j] for table in decays))
        return lagged(model, sides, s.beta, cmd, sigma, decay)

    air_at, k1_body = None, None  # air_at(sigma): the body's motion through the air sigma after t
    if model.span is not None:
        air0 = air_motion(b, wind_b)
        k1_body = body(0, b, pitch_and_wrench(model, t, pitch, actuators(0.0), air0, paired, sincos)[1])
        accel = k1_body[1]
        if wind_b is not None:
            # d/dt (v - R^T w) = v' - R^T w' + omega x (R^T w): the wind's own change, and the body turning in it
            wind_rate = tuple((e - w) / h for e, w in zip(world_to_body(b[2], winds[2]), wind_b))
            (p, q, r), (wx, wy, wz) = b[3], wind_b
            turning = (q * wz - r * wy, r * wx - p * wz, p * wy - q * wx)
            accel = tuple(a - w + c for a, w, c in zip(accel, wind_rate, turning))

        def air_at(sigma):
            return AirMotion(tuple(v + sigma * a for v, a in zip(air0.velocity, accel)),
                             tuple(r + sigma * d for r, d in zip(air0.rates, k1_body[3])))

    strokes = None  # scanned: every stage's stroke_kinematics, computed ahead (see below)

    def stage(j, tabled=True):  # the wing stages fall on the half wing steps j hw / 2, j = 0 .. 2 substeps
        sigma = j * 0.5 * hw
        act = actuators(sigma, j)
        # the stroke from the tables computed ahead, or (None) computed here
        stroke = jax.tree_util.tree_map(lambda a: a[j], strokes) if tabled and strokes is not None else None
        return act, wing_kinematics(model, t + sigma, act, None if air_at is None else air_at(sigma), paired, stroke, sincos)

    def f(stage_, y):
        return pitch_and_wrench_given(model, stage_[1], y, stage_[0], paired, sincos)

    def wing_step(pitch, stages):
        """One RK4 substep from ``pitch``, with the stages of k1 .. k4 (start, middle, middle, end)."""
        k1, _ = f(stages[0], pitch)
        k2, _ = f(stages[1], _axpy(0.5 * hw, k1, pitch))
        k3, _ = f(stages[2], _axpy(0.5 * hw, k2, pitch))
        k4, _ = f(stages[3], _axpy(hw, k3, pitch))
        return _rk4_combine(pitch, k1, k2, k3, k4, hw)

    half = substeps // 2
    if scan_substeps:
        # each substep's stages computed in the scan, which keeps only the pitch: any other result
        # (the wrench at each substep) makes XLA:CPU compute the wings again for it.  The body's middle
        # stage needs the wrench at the pitch of the middle: the outer scan keeps that pitch.  The
        # stroke and its sine and cosine at every stage are computed ahead, once (in the scan, each
        # blade element's air would compute them again)
        sigmas = jnp.arange(2 * substeps + 1) * 0.5 * hw
        decays = lag_decay(model, sigmas)
        strokes = jax.vmap(lambda j: stroke_kinematics(model, t + j * 0.5 * hw, actuators(j * 0.5 * hw), paired, sincos))(
            jnp.arange(2 * substeps + 1))

        def substep(p, i):
            # k3's stage computed again, from an index XLA cannot see is k2's: shared, the middle's blade
            # elements' speeds (a sqrt, which XLA:CPU does not copy into consumers) were kernels of their
            # own, 6 a substep, a third of a body-relative batch's substep loop (JAX profiler, 256 flights)
            middle = 2 * i + 1
            return wing_step(p, [stage(2 * i), stage(middle), stage(lax.optimization_barrier(middle)),
                                 stage(2 * i + 2)]), None

        def half_steps(p, first):
            return lax.scan(substep, p, first + jnp.arange(half))[0], p

        pitch, kept = lax.scan(half_steps, pitch, jnp.arange(0, substeps, half))
        middle = jax.tree_util.tree_map(lambda a: a[1], kept)
    else:
        stages = [stage(j) for j in range(2 * substeps + 1)]  # each computed once
        middle = None
        for i in range(substeps):
            pitch = wing_step(pitch, [stages[2 * i], stages[2 * i + 1], stages[2 * i + 1], stages[2 * i + 2]])
            if i + 1 == half:
                middle = pitch
    # the wrenches the body's stages need: at the start (unless k1_body has it), the middle and the end.
    # Scanned, they are computed in a map, whose results are kept, each stage in it from its index:
    # any value computed outside and passed in would have XLA:CPU compute its inputs again for each.
    # The map computes its stages' strokes itself: read from the tables, they kept the tables' sine and
    # cosine of the stroke angle, which the paper's wings need only for the wrench, as kernels of their
    # own (two a body step, each [flights, 2 substeps + 1]: 1024 seeks 2.1 -> 1.4-1.7 CPU-s, one core)
    skip = 0 if k1_body is None else 1
    points = [(j, p) for j, p in zip((0, substeps, 2 * substeps), (start_pitch, middle, pitch))][skip:]
    if scan_substeps:
        stacked = jax.tree_util.tree_map(lambda *a: jnp.stack(a), *points)
        both = lax.map(lambda x: f(stage(x[0], tabled=False), x[1])[1], stacked)
        wrenches = [jax.tree_util.tree_map(lambda a, k=k: a[k], both) for k in range(len(points))]
        end = stage(2 * substeps)[0]
    else:
        wrenches = [f(stages[j], p)[1] for j, p in points]
        end = stages[-1][0]
    if skip:
        wrenches = [None] + wrenches

    k1 = body(0, b, wrenches[0]) if k1_body is None else k1_body
    k2 = body(1, _axpy(0.5 * h, k1, b), wrenches[1])
    k3 = body(1, _axpy(0.5 * h, k2, b), wrenches[1])
    k4 = body(2, _axpy(h, k3, b), wrenches[2])
    if paired:
        wings = [Wing(*pitch, *(None if x is None else x[0] for x in (end.k_rot, end.psi_0, end.amplitude, end.split))),
                 None]
    else:
        wings = [Wing(*p, k, p0, *(None, None) if end.amplitude is None else (end.amplitude[i], end.split[i]))
                 for i, (p, k, p0) in enumerate(zip(pitch, end.k_rot, end.psi_0))]
    return _normalised(Flat(*_rk4_combine(b, k1, k2, k3, k4, h), *wings, end.beta))


def mean_wrench_at_trim(model: VehicleModel, phi, psi, lift, thrust):
    """Both wings moving alike (arrays over one cycle): cycle means of force and moment, each (3,)."""
    force, torque = [0.0] * 3, [0.0] * 3
    for side in (LEFT, RIGHT):
        wf, wm = wing_wrench(model, side, jnp.sin(phi), jnp.cos(phi), jnp.sin(psi), jnp.cos(psi), lift, thrust)
        force = [a + b for a, b in zip(force, wf)]
        torque = [a + b for a, b in zip(torque, wm)]
    return jnp.stack([jnp.mean(a) for a in force]), jnp.stack([jnp.mean(a) for a in torque])
