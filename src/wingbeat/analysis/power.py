"""Actuator power and bandwidth: the stroke actuators and the TI joint muscles (issue 14).

**Stroke actuator.**  It drives the wing about its stroke axis against the aerodynamic moment and
the wing's stroke inertia J_phi (``wing.J_phi``):

    tau_stroke = J_phi phi'' - M_aero,   P_stroke = tau_stroke phi'

M_aero is the moment of the blade elements' horizontal force F_T (Eq 31) about the stroke axis:
each strip's force acts at its own radius, so the translational part (Eqs 23-24, strip force
proportional to c r^2) acts at r_trs = R_W int c r^3 / int c r^2 and the rotational part (Eq 25,
proportional to c^2 r) at r_rot = R_W int c^2 r^2 / int c^2 r.  The forces are the paper's
stroke-relative ones (Section 3), also when ``aero.body_relative`` is on.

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
wing step.  Means are over those samples (periodic integrands: the trapezoidal rule).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..physics.aero import wing_forces
from ..physics.joint import activations_for, deflections, spring_force
from ..params import Params
from ..physics.planform import Planform
from ..physics.vehicle import Command, VehicleModel, Wing, _axpy, _rk4_combine, lagged, pitch_and_wrench, wing_strokes
from ..physics.wing import WingModel, cycle_history, stroke, stroke_acceleration


class StrokeArms(NamedTuple):
    """Where the stroke-plane forces act, and the wing's stroke inertia."""

    r_trs: float  # translational strip forces' centre, from the stroke axis [m]
    r_rot: float  # rotational (Eq 25) strip forces' centre [m]
    J_phi: float  # [kg m^2]


def stroke_arms(params: Params) -> StrokeArms:
    planform = Planform.from_wing(params.wing)
    r = params.wing.R_W
    return StrokeArms(r * planform.moment(1, 3) / planform.moment(1, 2),
                      r * planform.moment(2, 2) / planform.moment(2, 1), params.wing.J_phi)


def aero_stroke_moment(wing: WingModel, arms: StrokeArms, psi, psi_dot, phi_dot, thrust):
    """M_aero about the stroke axis, positive towards phi rising (module docstring)."""
    f_rot_s = -wing.K_rot * jnp.abs(phi_dot) * psi_dot * jnp.cos(psi)  # Eq 25's part of F_T
    return arms.r_trs * (thrust - f_rot_s) + arms.r_rot * f_rot_s


def stroke_power(wing: WingModel, arms: StrokeArms, psi, psi_dot, phi_dot, phi_ddot, thrust):
    """(total, aerodynamic, inertial) stroke actuator power tau_stroke phi' [W]."""
    aero = -aero_stroke_moment(wing, arms, psi, psi_dot, phi_dot, thrust) * phi_dot
    inertial = arms.J_phi * phi_ddot * phi_dot
    return aero + inertial, aero, inertial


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


def _tick_samples(vm: VehicleModel, arms: StrokeArms, joint, n: int, h, t0, start: tuple, beta, cmd: Command):
    """One tick's samples: ``start`` the two :class:`Wing` states at its start, the command held."""
    def at(sigma, pitch):
        act = lagged(vm, start, beta, cmd, sigma)
        rates, _ = pitch_and_wrench(vm, t0 + sigma, pitch, act)
        return act, rates

    def step(pitch, i):
        sigma = i * h
        act, k1 = at(sigma, pitch)
        strokes = wing_strokes(vm, t0 + sigma, act)
        # phi'' by forward mode through the stroke and its lags (the shape's and bias's changes included)
        accel = jax.jvp(lambda s: jnp.stack([p[1] for p in wing_strokes(vm, t0 + s, lagged(vm, start, beta, cmd, s))]),
                        (sigma,), (jnp.ones_like(sigma),))[1]
        out = []
        for w, (psi, psi_dot), (phi, phi_dot), phi_ddot, k, p0 in zip(range(2), pitch, strokes, accel, act.k_rot, act.psi_0):
            thrust = wing_forces(vm.wing, psi, psi_dot, phi_dot).thrust
            k_dot = vm.k_rate * (cmd.k_rot[w] - k)
            p0_dot = vm.psi0_rate * (cmd.psi_0[w] - p0)
            muscles = jnp.stack(muscle_power(joint, k, p0, k_dot, p0_dot, psi))
            x_c, x_d = activations_for(joint, k, p0)
            amplitude = (act.amplitude[w] if act.amplitude is not None else
                         vm.wing.phi_0 if vm.strokes is None else vm.strokes[w][0])
            power = stroke_power(vm.wing, arms, psi, psi_dot, phi_dot, phi_ddot, thrust)[0]
            out.append((phi, (phi - act.beta) / amplitude, psi, power, muscles, jnp.stack([x_c + x_d, x_c - x_d])))
        sample = tuple(jnp.stack(parts) for parts in zip(*out))  # wing first
        _, k2 = at(sigma + 0.5 * h, _axpy(0.5 * h, k1, pitch))
        _, k3 = at(sigma + 0.5 * h, _axpy(0.5 * h, k2, pitch))
        _, k4 = at(sigma + h, _axpy(h, k3, pitch))
        return _rk4_combine(pitch, k1, k2, k3, k4, h), (t0 + sigma, *sample)

    pitch = tuple((w.psi, w.psi_dot) for w in start)
    end, samples = jax.lax.scan(step, pitch, jnp.arange(n, dtype=float))
    return (*samples, jnp.stack([end[0][0], end[1][0]]))


def flight_samples(setup, params: Params, rec) -> Samples:
    """Every wing step of a flight (one ``plant.Record``, numpy), integrated again tick by tick."""
    n = setup.steps_per_tick * setup.substeps
    h = setup.controller.dt / n
    vm = setup.vehicle
    arms = stroke_arms(params)
    shaped = rec.amplitude is not None

    def tick(i, psi, psi_dot, k, p0, beta, ck, cp, cb, amp, split, camp, csplit):
        start = tuple(Wing(psi[w], psi_dot[w], k[w], p0[w], *((amp[w], split[w]) if shaped else (None, None)))
                      for w in range(2))
        cmd = Command(ck, cp, cb, *((camp, csplit) if shaped else (None, None)))
        return _tick_samples(vm, arms, params.joint, n, h, i * setup.controller.dt, start, beta, cmd)

    ticks = len(rec.crash)
    none = np.zeros((ticks, 2))
    args = (np.arange(ticks, dtype=float), rec.psi, rec.psi_dot, rec.k_rot, rec.psi_0, rec.beta, rec.command_k_rot,
            rec.command_psi_0, rec.command_beta, *((rec.amplitude, rec.split, rec.command_amplitude, rec.command_split)
                                                   if shaped else (none,) * 4))
    out = jax.jit(jax.vmap(tick))(*args)
    return Samples(*(np.asarray(a) for a in out))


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


__all__ = ["StrokeArms", "stroke_arms", "aero_stroke_moment", "stroke_power", "CyclePower", "cycle_power",
           "muscle_power", "Samples", "flight_samples", "f95", "highest_harmonic"]
