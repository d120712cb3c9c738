"""Stroke-averaged aerodynamic derivatives of body motion: the flapping counter-force and torque.

With body-relative blade elements (``aero.body_relative``), a body moving through the air changes
each element's airspeed and angle of attack, and so the wings' mean force and moment: the passive
damping that Table 2's b_v and b_omega stand in for (Hedrick, Cheng & Deng 2009).  Here the body is
held level at the hover trim with a constant velocity v and rate omega (body frame); the wing pitch
runs to its periodic state under that motion, and the wrench of both wings (Eqs 34-35) is averaged
over one stroke.  Its Jacobian at v = omega = 0, by forward-mode differentiation, gives the
stability derivatives dF/dv and dM/domega.  docs/reproduction.md, section 11, compares them with
Table 2 and with the first-order estimate of :func:`counter_force_estimate`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import cache
from ..physics.vehicle import Actuators, AirMotion, pitch_and_wrench
from ..physics.wing import cycle_history
from ..sim.trim import Setup


def mean_wrench(setup: Setup, velocity, rates, cycles: int = 12):
    """Mean body-frame (force, moment) of both wings over one stroke, the body held level at the hover
    trim and moving at ``velocity`` [m/s] and ``rates`` [rad/s] (body frame) through still air.

    The pitch starts from the trim's periodic state and runs ``cycles`` strokes (the pitch forgets
    its start within a few: its damping rate is thousands of 1/s); the last one is averaged."""
    vm, trim = setup.vehicle, setup.trim
    steps = setup.samples * setup.steps_per_tick * setup.substeps
    h = 2 * math.pi / vm.wing.omega / steps
    act = Actuators((trim.k_rot,) * 2, (trim.psi_0,) * 2, trim.beta, 0.0)
    air = AirMotion(tuple(velocity[i] for i in range(3)), tuple(rates[i] for i in range(3)))

    def rate(t, y):
        dy, wrench = pitch_and_wrench(vm, t, y, act, air)
        return dy, jnp.concatenate([jnp.stack(wrench[0]), jnp.stack(wrench[1])])

    def step(y, i):
        t = i * h
        add = lambda a, b, c: jax.tree_util.tree_map(lambda u, v: u + c * v, a, b)  # noqa: E731
        k1, w = rate(t, y)
        k2, _ = rate(t + h / 2, add(y, k1, h / 2))
        k3, _ = rate(t + h / 2, add(y, k2, h / 2))
        k4, _ = rate(t + h, add(y, k3, h))
        y = jax.tree_util.tree_map(lambda a, b, c, d, e: a + h / 6 * (b + 2 * c + 2 * d + e), y, k1, k2, k3, k4)
        return y, w

    start = ((jnp.asarray(trim.state.psi)[0], jnp.asarray(trim.state.psi_dot)[0]),) * 2
    y, _ = lax.scan(step, start, jnp.arange((cycles - 1) * steps))
    _, w = lax.scan(step, y, jnp.arange((cycles - 1) * steps, cycles * steps))
    # the left-point samples of one whole cycle: a trapezoid rule on a periodic signal
    w = w.mean(axis=0)
    return w[:3], w[3:]


class Derivatives(NamedTuple):
    """Stroke-averaged derivatives of the wings' mean wrench at hover, body frame (SI)."""

    force_velocity: np.ndarray  # (3, 3) dF_i / dv_j [N s/m]
    moment_rate: np.ndarray     # (3, 3) dM_i / domega_j [N m s]
    force_rate: np.ndarray      # (3, 3) dF_i / domega_j [N s]
    moment_velocity: np.ndarray  # (3, 3) dM_i / dv_j [N s]


def derivatives(setup: Setup, cycles: int = 12) -> Derivatives:
    """:func:`mean_wrench`'s Jacobian at v = omega = 0 (jax.jacfwd), one compiled call (traced once, ever:
    the vehicle and the trim are its arguments, :func:`wingbeat.cache.exported_call`)."""
    def jacobian(vehicle, trim):
        s = setup._replace(vehicle=vehicle, trim=trim)
        return jax.jacfwd(lambda x: jnp.concatenate(mean_wrench(s, x[:3], x[3:], cycles)))(jnp.zeros(6))

    name = f"damping-derivatives-{setup.samples}-{setup.steps_per_tick}-{setup.substeps}-{cycles}"
    jac = np.asarray(cache.exported_call(name, jacobian, jax.jit(jacobian), (setup.vehicle, setup.trim)))
    return Derivatives(jac[:3, :3], jac[3:, 3:], jac[:3, 3:], jac[3:, :3])


def counter_force_estimate(setup: Setup) -> dict[str, float]:
    """First-order flapping counter-force and counter-torque of both wings at the hover trim.

    Linearise the translational normal force F_N = K C_N,max |u| (u . n) of each blade element in the
    body's motion, with the wing pitch psi(t) of the unperturbed periodic cycle (its own response and
    the tangential and rotational forces dropped), and average over a stroke (docs/reproduction.md,
    section 11).  A forward velocity u adds u cos(phi) to each element's stroke-wise speed, so
    d(|u| u_n) = 2 |r phi'| u cos(phi) cos(psi), and

        dF_x/du = -4 K C_N,max (m_1 / (R_W m_2)) < |phi'| cos^2(phi) cos^2(psi) >,
        dF_y/dv = -4 K C_N,max (m_1 / (R_W m_2)) < |phi'| sin^2(phi) cos^2(psi) >,

    with m_k = int c(x) x^k dx over the span (x = r / R_W).  A roll rate p does two things.  It moves
    the element at x up at side p (W/2 + x R_W cos(phi)), which changes its angle of attack and so the
    lift, acting at the lever side (W/2 + r_CoP cos(phi)) of Eq 35; and it moves the wing root, H_0 above
    the CoM, sideways at -p H_0, which changes the thrust, whose sideways part acts at the height H_0:

        dM_x/dp = -2 K C_N,max < |phi'| [ sin^2(psi) (cos(phi) + W m_1 / (2 R_W m_2)) (W/2 + r_CoP cos(phi))
                                          + 2 (m_1 / (R_W m_2)) H_0^2 sin^2(phi) cos^2(psi) ] >.

    Every term is proportional to |phi'|, so to the flapping frequency: Hedrick et al.'s scaling."""
    vm, trim = setup.vehicle, setup.trim
    steps = 4000
    t = np.arange(steps) / steps * 2 * math.pi / vm.wing.omega
    phi = vm.wing.phi_0 * np.cos(vm.wing.omega * t) + trim.beta
    phi_dot = np.abs(vm.wing.phi_0 * vm.wing.omega * np.sin(vm.wing.omega * t))
    psi = _trim_pitch(setup, t)
    span = vm.span
    m1 = sum(w * x for w, x in zip(span.weights, span.nodes))
    m2 = sum(w * x * x for w, x in zip(span.weights, span.nodes))
    kc = vm.wing.K_trs * vm.wing.C_N_max
    ratio = m1 / (span.radius * m2)
    lever = vm.half_width + vm.r_cop * np.cos(phi)
    lift_part = np.sin(psi)**2 * (np.cos(phi) + vm.half_width * ratio) * lever
    thrust_part = 2 * ratio * vm.H_0**2 * np.sin(phi)**2 * np.cos(psi)**2
    return {
        "dFx_du": float(-4 * kc * ratio * np.mean(phi_dot * np.cos(phi)**2 * np.cos(psi)**2)),
        "dFy_dv": float(-4 * kc * ratio * np.mean(phi_dot * np.sin(phi)**2 * np.cos(psi)**2)),
        "dMx_dp": float(-2 * kc * np.mean(phi_dot * (lift_part + thrust_part))),
    }


def _trim_pitch(setup: Setup, t):
    """The periodic pitch of the hovering wings at times t of a stroke (the trim's wing state)."""
    trim = setup.trim
    steps = setup.samples * setup.steps_per_tick * setup.substeps
    state = jnp.stack([jnp.asarray(trim.state.psi)[0], jnp.asarray(trim.state.psi_dot)[0]])
    tt, _, psi, _, _ = cycle_history(setup.vehicle.wing, trim.k_rot, trim.psi_0, state, steps=steps)
    return np.interp(t, np.asarray(tt), np.asarray(psi), period=2 * math.pi / setup.vehicle.wing.omega)


__all__ = ["mean_wrench", "Derivatives", "derivatives", "counter_force_estimate"]
