"""Actuator power and bandwidth: the stroke actuators and the TI joint muscles (issue 14).

**Stroke actuator.**  It drives the wing about its stroke axis against the aerodynamic moment and
the wing's stroke inertia J_phi (``wing.J_phi``):

    tau_stroke = J_phi phi'' - M_aero,   P_stroke = tau_stroke phi'

M_aero is the moment of the blade elements' horizontal force F_T (Eq 31) about the stroke axis:
each strip's force acts at its own radius, so the translational part (Eqs 23-24, strip force
proportional to c r^2) acts at r_trs = R_W int c r^3 / int c r^2 and the rotational part (Eq 25,
proportional to c^2 r) at r_rot = R_W int c^2 r^2 / int c^2 r.  The forces are the flight's own:
the paper's stroke-relative ones (Section 3), or with ``aero.body_relative`` the blade elements that
see the body's motion and the wind, each at its own radius (:func:`body_relative_stroke_moment`).

**Added mass** (``stroke_arms(params, added_mass=True)``, issue 26): the air the wing accelerates
normal to itself adds J_a = (pi/4) rho int c^2 r^2 dr (a flat plate's added mass per unit span,
(pi/4) rho c^2, at radius r) to the stroke inertia, 6.8 J_phi on the paper's wing.  It is the wing
held normal to its stroke (psi = 0); pitched by psi, the normal part of the stroke acceleration and
the moment arm of its reaction each take cos psi, so J_a is an upper bound, within cos^2 14 deg =
0.94 at the paper's hover.  The inertial power then bounds the actuator's cost two ways, as in the
insect-flight literature: with a perfect spring (elastic storage) negative power is stored and
returned, the cost is the mean of tau_stroke phi'; with none it is lost, the cost is the mean of
its positive part (:func:`stroke_cost`).

**TI joint actuators.**  The muscles of Fig 4 pull the input ends of the quadratic springs: muscle i
delivers P_i = F_i(delta_i) x_i' (Eqs 1-6, 13), with x_1,2 = x_c +- x_d, x_c from k_rot (Eq 14) and
x_d = R psi_0 (Eq 3).  Holding a setting costs no mechanical power; changing it does.  The spring
constants are the illustrative ones of ``[joint]`` (the paper gives none), so these numbers scale
with that choice.

**Bandwidth.**  f_95: the frequency below which 95 % of the power of an actuator's motion about its
mean lies, from its spectrum over the flight; and the highest stroke harmonic whose amplitude is at
least 1 % of the fundamental's in any one stroke cycle.

Flights are sampled after the fact (:func:`flight_samples`): each control tick's wing pitch is
integrated again from the recorded state with the same RK4 substeps and the same exact actuator
lags as the flight (``vehicle.multirate_step``), so the samples are the flight's own, at every
wing step.  Body-relative wings also see, in each body step, the body's motion through the air
extrapolated from the step's start as the flight's integrator does it, from the body states that
integrator gives over the tick (with the scenario's wind and impulse).  Means are over those samples (periodic integrands: the trapezoidal rule).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..physics.aero import SpanRule, body_relative_forces, wing_forces
from ..physics.body import BodyState, quaternion_zxy, world_to_body
from ..physics.joint import activations_for, deflections, spring_force
from ..params import Params
from ..physics.planform import Planform
from ..physics.vehicle import (LEFT, RIGHT, AirMotion, Command, VehicleModel, VehicleState, Wing, _axpy, _body_derivative,
                               _rk4_combine, air_motion, element_air, flatten, lagged, multirate_step, pitch_and_wrench,
                               wing_strokes)
from ..physics.wing import WingModel, cycle_history, stroke, stroke_acceleration


class StrokeArms(NamedTuple):
    """Where the stroke-plane forces act, and the wing's stroke inertia."""

    r_trs: float  # translational strip forces' centre, from the stroke axis [m]
    r_rot: float  # rotational (Eq 25) strip forces' centre [m]
    J_phi: float  # the wing's [kg m^2]
    J_added: float = 0.0  # the air's added mass (module docstring), when counted [kg m^2]


def added_mass_inertia(params: Params) -> float:
    """J_a = (pi/4) rho int_0^R c(r)^2 r^2 dr [kg m^2]: the air's added mass about the stroke axis."""
    return math.pi / 4 * params.environment.rho * params.wing.R_W**5 * Planform.from_wing(params.wing).moment(2, 2)


def stroke_arms(params: Params, added_mass: bool = False) -> StrokeArms:
    """The arms and the stroke inertia; ``added_mass`` counts the air's (:func:`added_mass_inertia`)."""
    planform = Planform.from_wing(params.wing)
    r = params.wing.R_W
    return StrokeArms(r * planform.moment(1, 3) / planform.moment(1, 2),
                      r * planform.moment(2, 2) / planform.moment(2, 1), params.wing.J_phi,
                      added_mass_inertia(params) if added_mass else 0.0)


def aero_stroke_moment(wing: WingModel, arms: StrokeArms, psi, psi_dot, phi_dot, thrust):
    """M_aero about the stroke axis, positive towards phi rising (module docstring)."""
    f_rot_s = -wing.K_rot * jnp.abs(phi_dot) * psi_dot * jnp.cos(psi)  # Eq 25's part of F_T
    return arms.r_trs * (thrust - f_rot_s) + arms.r_rot * f_rot_s


def body_relative_stroke_moment(wing: WingModel, span: SpanRule, sin_psi, cos_psi, psi_dot, phi_dot, air):
    """M_aero of body-relative blade elements (``air`` as :func:`wingbeat.physics.aero.body_relative_forces`
    takes it): each element's horizontal force times its radius, summed.

    ``body_relative_forces`` sums its elements with the span rule's weights a_i and scales the sums
    by constants of the rule, K_trs / (R^2 sum a x^2) for the translational (and tangential) parts
    and K_rot / (R sum a c x) for the rotational one.  With weights a_i x_i the sums are the moments'
    (divided by R_W), scaled by those constants with x one power higher: the ratios of the two
    scales undo that.  The translational part is the forces at psi' = 0 (Eq 25's part vanishes)."""
    x, a, c = (np.asarray(v) for v in (span.nodes, span.weights, span.chords))
    moments = span._replace(weights=tuple(map(float, a * x)))
    r_trs = span.radius * np.sum(a * x**3) / np.sum(a * x**2)
    r_rot = span.radius * np.sum(a * c * x**2) / np.sum(a * c * x)
    trs = body_relative_forces(wing, moments, sin_psi, cos_psi, 0.0 * psi_dot, phi_dot, air).thrust
    both = body_relative_forces(wing, moments, sin_psi, cos_psi, psi_dot, phi_dot, air).thrust
    return float(r_trs) * trs + float(r_rot) * (both - trs)


def stroke_power(wing: WingModel, arms: StrokeArms, psi, psi_dot, phi_dot, phi_ddot, thrust):
    """(total, aerodynamic, inertial) stroke actuator power tau_stroke phi' [W]."""
    return powers(aero_stroke_moment(wing, arms, psi, psi_dot, phi_dot, thrust), arms, phi_dot, phi_ddot)


def powers(moment, arms: StrokeArms, phi_dot, phi_ddot):
    """(total, aerodynamic, inertial) tau_stroke phi' from M_aero: -M_aero phi' + J phi'' phi' [W]."""
    aero = -moment * phi_dot
    inertial = (arms.J_phi + arms.J_added) * phi_ddot * phi_dot
    return aero + inertial, aero, inertial


def stroke_cost(power, storage: str, axis=None):
    """Mean stroke actuator power with a perfect spring (``storage="spring"``: negative power is
    stored and returned, the mean of ``power``) or none (``"none"``: it is lost, the mean of its
    positive part): the two bounds of elastic storage (module docstring)."""
    if storage not in ("spring", "none"):
        raise InputError(f"storage: must be 'spring' or 'none' (got {storage!r})")
    return np.mean(power if storage == "spring" else np.maximum(power, 0.0), axis=axis)


class CyclePower(NamedTuple):
    """One wing's stroke power over a periodic cycle (at the start of each RK4 step)."""

    t: jnp.ndarray
    power: jnp.ndarray     # tau_stroke phi' [W]
    aero: jnp.ndarray      # -M_aero phi' [W]
    inertial: jnp.ndarray  # J_phi phi'' phi' [W]


def cycle_power(wing: WingModel, arms: StrokeArms, k_rot, psi_0, state, steps: int) -> CyclePower:
    """Stroke power over the periodic cycle from ``state`` (``wing.periodic_state(...).state``); traceable."""
    t, _, psi, psi_dot, forces = cycle_history(wing, k_rot, psi_0, state, steps)
    phi_dot = stroke(wing, t)[1]
    return CyclePower(t, *stroke_power(wing, arms, psi, psi_dot, phi_dot, stroke_acceleration(wing, t), forces.thrust))


def muscle_power(joint, k_rot, psi_0, k_rot_dot, psi0_dot, psi):
    """(P_1, P_2): each muscle's F_i(delta_i) x_i' for a joint changing at (k_rot', psi_0') (Eqs 1-6, 13-14) [W]."""
    x_c, x_d = activations_for(joint, k_rot, psi_0)
    x_c_dot = k_rot_dot / (2 * joint.pulley_radius**2 * joint.A)  # Eq 14
    x_d_dot = joint.pulley_radius * psi0_dot                      # Eq 3
    d1, d2 = deflections(joint, x_c, x_d, psi)
    return spring_force(joint, d1) * (x_c_dot + x_d_dot), spring_force(joint, d2) * (x_c_dot - x_d_dot)


class Samples(NamedTuple):
    """A flight at every wing step (leading axes: tick, step; then left, right where it applies)."""

    t: np.ndarray
    phi: np.ndarray           # (..., 2) stroke angle [rad]
    waveform: np.ndarray      # (..., 2) (phi - beta) / amplitude: the stroke's shape, without bias and amplitude
    psi: np.ndarray           # (..., 2) pitch [rad]
    stroke_power: np.ndarray  # (..., 2) tau_stroke phi' per wing [W]
    muscles: np.ndarray       # (..., 2, 2) each wing's two muscles' power [W]
    x: np.ndarray             # (..., 2, 2) the muscles' input displacements x_1, x_2 [m]
    end_psi: np.ndarray       # (ticks, 2) pitch integrated to the end of each tick [rad]
    aero_moment: np.ndarray   # (..., 2) M_aero about the stroke axis [N m]
    phi_dot: np.ndarray       # (..., 2) [rad/s]
    phi_ddot: np.ndarray      # (..., 2) [rad/s^2]
    lift: np.ndarray          # (..., 2) each wing's F_L and F_T (Eqs 30-31), as the flight's wings feel them [N]
    thrust: np.ndarray

    def power(self, arms: StrokeArms) -> np.ndarray:
        """tau_stroke phi' per wing [W] with the stroke inertia of ``arms`` (with added mass, say)."""
        return powers(self.aero_moment, arms, self.phi_dot, self.phi_ddot)[0]


def _wing_aero(vm: VehicleModel, arms: StrokeArms, side, pitch, stroke_, air: AirMotion | None):
    """(forces, M_aero) of one wing as the flight's integrator has them (``vehicle.pitch_and_wrench``)."""
    (psi, psi_dot), (phi, phi_dot) = pitch, stroke_
    if vm.span is None:
        forces = wing_forces(vm.wing, psi, psi_dot, phi_dot)
        return forces, aero_stroke_moment(vm.wing, arms, psi, psi_dot, phi_dot, forces.thrust)
    trig = jnp.sin(psi), jnp.cos(psi)
    elements = element_air(vm, side, jnp.sin(phi), jnp.cos(phi), air)
    return (body_relative_forces(vm.wing, vm.span, *trig, psi_dot, phi_dot, elements),
            body_relative_stroke_moment(vm.wing, vm.span, *trig, psi_dot, phi_dot, elements))


def _tick_samples(vm: VehicleModel, arms: StrokeArms, joint, n: int, h, t0, start: tuple, beta, cmd: Command,
                  air=None, substeps: int = 1):
    """One tick's samples: ``start`` the two :class:`Wing` states at its start, the command held.

    ``air`` (body-relative wings): per body step of ``substeps`` wing steps, the body's motion through
    the air at its start and its rate, (velocity, rates, their rates), each (steps, 3)."""
    def at(i, sigma, pitch):
        act = lagged(vm, start, beta, cmd, sigma)
        moving = None
        if air is not None:  # the body step's own extrapolation (vehicle.multirate_step)
            j = i // substeps
            local = sigma - j * substeps * h
            moving = AirMotion(tuple(air[0][j] + local * air[2][j]), tuple(air[1][j] + local * air[3][j]))
        rates, _ = pitch_and_wrench(vm, t0 + sigma, pitch, act, moving)
        return act, rates, moving

    def step(pitch, i):
        sigma = i * h
        act, k1, moving = at(i, sigma, pitch)
        strokes = wing_strokes(vm, t0 + sigma, act)
        # phi'' by forward mode through the stroke and its lags (the shape's and bias's changes included)
        accel = jax.jvp(lambda s: jnp.stack([p[1] for p in wing_strokes(vm, t0 + s, lagged(vm, start, beta, cmd, s))]),
                        (sigma,), (jnp.ones_like(sigma),))[1]
        out = []
        for w, side, wing_pitch, (phi, phi_dot), phi_ddot, k, p0 in zip(range(2), (LEFT, RIGHT), pitch, strokes, accel,
                                                                        act.k_rot, act.psi_0):
            psi, psi_dot = wing_pitch
            forces, moment = _wing_aero(vm, arms, side, wing_pitch, (phi, phi_dot), moving)
            k_dot = vm.k_rate * (cmd.k_rot[w] - k)
            p0_dot = vm.psi0_rate * (cmd.psi_0[w] - p0)
            muscles = jnp.stack(muscle_power(joint, k, p0, k_dot, p0_dot, psi))
            x_c, x_d = activations_for(joint, k, p0)
            amplitude = (act.amplitude[w] if act.amplitude is not None else
                         vm.wing.phi_0 if vm.strokes is None else vm.strokes[w][0])
            power = powers(moment, arms, phi_dot, phi_ddot)[0]
            out.append((phi, (phi - act.beta) / amplitude, psi, power, muscles, jnp.stack([x_c + x_d, x_c - x_d]),
                        moment, phi_dot, phi_ddot, forces.lift, forces.thrust))
        sample = tuple(jnp.stack(parts) for parts in zip(*out))  # wing first
        _, k2, _ = at(i, sigma + 0.5 * h, _axpy(0.5 * h, k1, pitch))
        _, k3, _ = at(i, sigma + 0.5 * h, _axpy(0.5 * h, k2, pitch))
        _, k4, _ = at(i, sigma + h, _axpy(h, k3, pitch))
        return _rk4_combine(pitch, k1, k2, k3, k4, h), (t0 + sigma, *sample)

    pitch = tuple((w.psi, w.psi_dot) for w in start)
    end, samples = jax.lax.scan(step, pitch, jnp.arange(n))
    return (*samples[:7], jnp.stack([end[0][0], end[1][0]]), *samples[7:])


def _tick_air(vm: VehicleModel, plant, t0, state: VehicleState, cmd: Command, field, impulse):
    """The body's motion through the air in each body step of one tick as ``vehicle.multirate_step``
    gives it to the wings (at the step's start, and its rate there), along the body states that
    integrator, and the tick's impulse (``plant.tick``), give."""
    h = plant.dt / plant.steps_per_tick
    t = t0 + jnp.arange(plant.steps_per_tick) * h
    overlap = jnp.clip(jnp.minimum(t + h, impulse.start + impulse.duration) - jnp.maximum(t, impulse.start), 0.0, h) / h

    def body_step(s, xs):
        ti, push = xs
        b = s[:4]
        force, torque = tuple(push * impulse.force), tuple(push * impulse.torque)
        wind_b = None if field is None else world_to_body(b[2], field(ti, b[0]))
        air0 = air_motion(b, wind_b)
        act = lagged(vm, (s.left, s.right), s.beta, cmd, 0.0)
        wrench = pitch_and_wrench(vm, ti, ((s.left.psi, s.left.psi_dot), (s.right.psi, s.right.psi_dot)), act, air0)[1]
        k1 = _body_derivative(vm, b, wrench, force, torque, wind_b)
        accel = k1[1]
        if wind_b is not None:  # as multirate_step: the wind's own change, and the body turning in it
            wind_rate = tuple((e - w) / h for e, w in zip(world_to_body(b[2], field(ti + h, b[0])), wind_b))
            (p, q, r), (wx, wy, wz) = b[3], wind_b
            turning = (q * wz - r * wy, r * wx - p * wz, p * wy - q * wx)
            accel = tuple(a - w + c for a, w, c in zip(accel, wind_rate, turning))
        nxt = multirate_step(vm, ti, s, h, plant.substeps, cmd, force, torque, scan_substeps=True, wind=field)
        return nxt, tuple(jnp.stack(v) for v in (air0.velocity, air0.rates, accel, k1[3]))

    return jax.lax.scan(body_step, flatten(state), (t, overlap))[1]


def _recorded_state(rec_tick) -> VehicleState:
    """The vehicle state a record holds at a tick's start (its velocity back in the body frame)."""
    q = quaternion_zxy(*rec_tick["angles"])
    body = BodyState(rec_tick["position"], jnp.stack(world_to_body(q, rec_tick["velocity"])), q, rec_tick["rates"])
    return VehicleState(body, rec_tick["psi"], rec_tick["psi_dot"], rec_tick["k_rot"], rec_tick["psi_0"],
                        rec_tick["beta"], rec_tick.get("amplitude"), rec_tick.get("split"))


def flight_samples(setup, params: Params, rec, scenario=None, added_mass: bool = False) -> Samples:
    """Every wing step of a flight (one ``plant.Record``, numpy), integrated again tick by tick.

    ``scenario``: the flight's (:func:`wingbeat.sim.scenarios.make_scenario`), for its wind and impulse,
    which body-relative wings feel through the body's motion (``aero.body_relative``); None: still
    air and no impulse.  ``added_mass``: the stroke power counts the air's added mass."""
    from ..sim import scenarios as S
    from ..sim.plant import NO_IMPULSE, tick_wind
    from ..sim.trim import plant as flight_plant

    n = setup.steps_per_tick * setup.substeps
    h = setup.controller.dt / n
    vm = setup.vehicle
    arms = stroke_arms(params, added_mass)
    shaped = rec.amplitude is not None
    relative = vm.span is not None
    if relative and scenario is None and np.any(np.asarray(rec.wind) != 0):
        raise InputError("scenario: this body-relative flight flew in wind; pass its scenario to flight_samples")
    windy = relative and scenario is not None and scenario.has_wind
    wind = S.wind(setup, scenario) if windy else None
    impulse = S.impulse(scenario) if relative and scenario is not None else NO_IMPULSE
    plant = flight_plant(setup)
    dt = setup.controller.dt

    def tick(i, r):
        start = tuple(Wing(r["psi"][w], r["psi_dot"][w], r["k_rot"][w], r["psi_0"][w],
                           *((r["amplitude"][w], r["split"][w]) if shaped else (None, None))) for w in range(2))
        cmd = Command(r["command_k_rot"], r["command_psi_0"], r["command_beta"],
                      *((r["command_amplitude"], r["command_split"]) if shaped else (None, None)))
        air = None
        if relative:
            field = None if wind is None else tick_wind(wind, i * dt, dt, r["position"])
            air = _tick_air(vm, plant, i * dt, _recorded_state(r), cmd, field, impulse)
        return _tick_samples(vm, arms, params.joint, n, h, i * dt, start, r["beta"], cmd, air, setup.substeps)

    fields = ["position", "velocity", "angles", "rates", "psi", "psi_dot", "k_rot", "psi_0", "beta", "command_k_rot",
              "command_psi_0", "command_beta"]
    if shaped:
        fields += ["amplitude", "split", "command_amplitude", "command_split"]
    records = {f: np.asarray(getattr(rec, f)) for f in fields}
    # the compiled samples of this vehicle, kept for its next flight: tracing them again costs 2-3 s and
    # reading the executable back 1-1.5 s (the TI-against-SC report samples 9 flights of 3 vehicles).
    # A flight in wind or with an impulse has them compiled in: it compiles its own.
    memo = None if (wind is not None or scenario is not None) else _memo_key(setup, params, added_mass, shaped)
    samples = _compiled_samples.get(memo) if memo is not None else None
    if samples is None:
        samples = jax.jit(jax.vmap(tick))
        if memo is not None:
            _compiled_samples[memo] = samples
    out = samples(np.arange(len(rec.crash), dtype=float), records)
    return Samples(*(np.asarray(a) for a in out))


_compiled_samples: dict = {}  # _memo_key -> flight_samples' jitted function, in this process


def _memo_key(setup, params: Params, added_mass: bool, shaped: bool) -> str:
    """Everything flight_samples' compiled function holds as constants: the vehicle model's values, the
    steps, the joint and the arms (the parameters), and whether the stroke shape is recorded."""
    import hashlib

    digest = hashlib.sha256(params.model_dump_json().encode())
    leaves, tree = jax.tree_util.tree_flatten((setup.vehicle, setup.controller.dt, setup.steps_per_tick, setup.substeps))
    digest.update(f"{tree}|{added_mass}|{shaped}".encode())
    for leaf in leaves:
        a = np.asarray(leaf)
        digest.update(f"{a.dtype}{a.shape}".encode() + a.tobytes())
    return digest.hexdigest()


def f95(signal, dt: float, fraction: float = 0.95) -> float:
    """The frequency [Hz] below which ``fraction`` of the power of ``signal`` about its mean lies."""
    x = np.asarray(signal, float) - np.mean(signal)
    spectrum = np.abs(np.fft.rfft(x)) ** 2
    if spectrum.sum() == 0:
        return 0.0
    cumulative = np.cumsum(spectrum) / spectrum.sum()
    return float(np.fft.rfftfreq(len(x), dt)[np.searchsorted(cumulative, fraction)])


def highest_harmonic(signal, samples_per_cycle: int, threshold: float = 0.01) -> int:
    """The highest harmonic of the stroke that any one whole cycle of ``signal`` needs: the highest
    whose amplitude is at least ``threshold`` of that cycle's fundamental.  Pass the waveform
    ((phi - beta) / amplitude, ``Samples.waveform``): the slowly changing bias and amplitude are not
    the shape, and within one cycle they would leak into every harmonic."""
    cycles = len(signal) // samples_per_cycle
    x = np.asarray(signal[: cycles * samples_per_cycle], float).reshape(cycles, samples_per_cycle)
    amplitude = np.abs(np.fft.rfft(x, axis=1))[:, 1:]  # harmonics 1, 2, ... of each cycle
    needed = amplitude >= threshold * amplitude[:, :1]
    return int(max((np.flatnonzero(row)[-1] + 1 for row, a in zip(needed, amplitude) if a[0] > 0), default=0))


__all__ = ["StrokeArms", "stroke_arms", "added_mass_inertia", "aero_stroke_moment", "body_relative_stroke_moment",
           "stroke_power", "powers", "stroke_cost", "CyclePower", "cycle_power", "muscle_power", "Samples",
           "flight_samples", "f95", "highest_harmonic"]
