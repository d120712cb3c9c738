"""Quasi-steady aerodynamics of one wing (Section 3, Eqs 16-26, and Eqs 30-31).

Signs (docs/conventions.md): in the stroke plane, s points the way the wing moves when phi grows
and z points up; psi is the pitch angle from the vertical, positive when the trailing edge swings
towards +s.  The chord runs from the pitch axis (leading edge, on top) to the trailing edge along
d = (sin psi, -cos psi); the wing normal is n = (cos psi, sin psi).  Forces are signed components:
F_N along n, F_Tn along d, F_L along +z, F_T along +s.

The paper writes its forces as magnitudes within one half-stroke with alpha_r = pi/2 - psi.  Here
the angle of attack is the acute angle between chord and flow, so sin(alpha) = |cos psi| and
cos(alpha) = |sin psi|: both half-strokes and both wing orientations use the same expressions, and
psi_0 -> -psi_0 mirrors the stroke exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp


class WingForces(NamedTuple):
    normal: jnp.ndarray      # F_N  [N], along the wing normal n (Eq 26)
    tangential: jnp.ndarray  # F_Tn [N], along the chord d (Eq 24)
    lift: jnp.ndarray        # F_L  [N], vertical (Eq 30)
    thrust: jnp.ndarray      # F_T  [N], horizontal, along +s (Eq 31)


def normal_coefficient(sin_alpha, C_N_max):
    """Delayed-stall normal coefficient C_N = 3.4 sin(alpha) (Eq 18)."""
    return C_N_max * sin_alpha


def tangential_coefficient(sin_alpha, cos_alpha, C_T_max, cutoff):
    """C_T = 0.4 cos^2(2 alpha) for 0 <= alpha <= 45 deg, else 0 (Eq 19); cos 2a = cos^2 a - sin^2 a."""
    cos_2alpha = cos_alpha**2 - sin_alpha**2
    return jnp.where(sin_alpha <= jnp.sin(cutoff), C_T_max * cos_2alpha**2, 0.0)


def wing_forces(model, psi, psi_dot, phi_dot) -> WingForces:
    """Blade-element forces on one wing at pitch psi, pitch rate psi' and stroke rate phi'.

    Eq 23: F_N,trs = 0.0442 rho C_N phi'^2 R^4, opposing the wing's normal velocity (sign of phi' cos psi).
    Eq 24: F_Tn = 0.0442 rho C_T phi'^2 R^4, opposing its chordwise velocity (sign of phi' sin psi).
    Eq 25: F_N,rot = 0.0595 rho alpha' phi' R^4, "in the opposite direction of the wing's pitch
           velocity": alpha' = -psi' in the favourable half-stroke orientation, so F_N,rot = -K |phi'| psi'.
    Eq 26: F_N = F_N,trs + F_N,rot.  Eqs 30-31 project onto lift (z) and thrust (s).
    """
    return wing_forces_trig(model, jnp.sin(psi), jnp.cos(psi), psi_dot, phi_dot)


def wing_forces_trig(model, sin_psi, cos_psi, psi_dot, phi_dot) -> WingForces:
    """:func:`wing_forces` from sin psi and cos psi, for callers that need them too."""
    sin_alpha, cos_alpha = jnp.abs(cos_psi), jnp.abs(sin_psi)
    dyn = phi_dot * jnp.abs(phi_dot)  # phi'^2 with the sign of phi'
    f_trs = -model.K_trs * normal_coefficient(sin_alpha, model.C_N_max) * dyn * jnp.sign(cos_psi)
    f_rot = -model.K_rot * jnp.abs(phi_dot) * psi_dot
    f_n = f_trs + f_rot
    f_t = (-model.K_trs * tangential_coefficient(sin_alpha, cos_alpha, model.C_T_max, model.C_T_cutoff)
           * dyn * jnp.sign(sin_psi))
    lift = f_n * sin_psi - f_t * cos_psi
    thrust = f_n * cos_psi + f_t * sin_psi
    return WingForces(f_n, f_t, lift, thrust)


class SpanRule(NamedTuple):
    """Blade-element stations for body-relative aerodynamics (``aero.body_relative``).

    A Gauss rule on the span with the chord as weight function: ``sum(weights * f(nodes))``
    integrates ``c(r) f(r)`` exactly for polynomials f of degree < 2 len(nodes) (r, c divided by R_W).
    """

    nodes: tuple        # r_i / R_W
    weights: tuple      # a_i
    chords: tuple       # c(r_i) / R_W
    radius: float       # R_W [m]


def span_rule(planform, nodes: int) -> SpanRule:
    """The Gauss rule of :class:`SpanRule` for a planform (Stieltjes on a fine Gauss-Legendre grid)."""
    import numpy as np

    x, w = np.polynomial.legendre.leggauss(400)
    r, weight = 0.5 * (x + 1.0), 0.5 * w * np.array([planform.chord(v) for v in 0.5 * (x + 1.0)])
    # Stieltjes: three-term recurrence of the polynomials orthogonal under weight, then Golub-Welsch
    alpha, beta, p_prev, p = [], [], np.zeros_like(r), np.ones_like(r)
    for k in range(nodes):
        norm = np.sum(weight * p * p)
        alpha.append(np.sum(weight * r * p * p) / norm)
        beta.append(norm / np.sum(weight * p_prev * p_prev) if k else np.sum(weight))
        p_prev, p = p, (r - alpha[-1]) * p - (beta[-1] if k else 0.0) * p_prev
    jacobi = np.diag(alpha) + np.diag(np.sqrt(beta[1:]), 1) + np.diag(np.sqrt(beta[1:]), -1)
    values, vectors = np.linalg.eigh(jacobi)
    weights = beta[0] * vectors[0] ** 2
    return SpanRule(tuple(map(float, values)), tuple(map(float, weights)),
                    tuple(float(planform.chord(v)) for v in values), 1.0)


def body_relative_forces(model, span: SpanRule, sin_psi, cos_psi, psi_dot, phi_dot, air) -> WingForces:
    """Blade-element forces with each element's own air velocity (``aero.body_relative``).

    ``air = (a_s, a_z, b_s, b_z)``: the body's motion and the wind give the element at r / R_W = x
    the velocity relative to the air u = (R_W x phi' + a_s + R_W x b_s, a_z + R_W x b_z) in the
    wing's chordwise plane (s, z), spanwise flow dropped (docs/conventions.md, "Moving air").  Each
    element then feels, against its velocity,

        F_N,trs = K C_N,max |u| (u . n),   F_Tn = K C_T(alpha) |u|^2 sign(u . d),   F_N,rot = K_rot |u| psi'

    with sin(alpha) = |u . n| / |u| (Eqs 16-20, C_N = C_N,max sin alpha), summed with the span rule
    and scaled by the paper's constants (Eqs 23-25), so that with u = R_W x phi' s the sums are exactly
    the paper's forms, to rounding (:func:`wing_forces`).  The pitch torque keeps the lumped z_CoP (Eq 27).
    """
    a_s, a_z, b_s, b_z = air
    r = span.radius
    trs_scale = model.K_trs / (r * r * sum(w * x * x for w, x in zip(span.weights, span.nodes)))
    rot_scale = model.K_rot / (r * sum(w * c * x for w, c, x in zip(span.weights, span.chords, span.nodes)))
    sin_cut = jnp.sin(model.C_T_cutoff)
    f_trs = f_t = f_rot = 0.0
    for x, w, c in zip(span.nodes, span.weights, span.chords):
        u_s = r * x * (phi_dot + b_s) + a_s
        u_z = a_z + r * x * b_z
        u_n = u_s * cos_psi + u_z * sin_psi   # along n = (cos psi, sin psi)
        u_d = u_s * sin_psi - u_z * cos_psi   # along d = (sin psi, -cos psi)
        speed2 = u_s * u_s + u_z * u_z
        moving = speed2 > 0
        safe2 = jnp.where(moving, speed2, 1.0)  # sqrt and division with finite derivatives at rest
        speed = jnp.where(moving, jnp.sqrt(safe2), 0.0)
        f_trs = f_trs - w * speed * u_n
        cos_2alpha_u2 = u_d * u_d - u_n * u_n  # |u|^2 cos(2 alpha)
        ct_u2 = jnp.where(jnp.abs(u_n) <= sin_cut * speed, cos_2alpha_u2 * cos_2alpha_u2 / safe2, 0.0)  # |u|^2 cos^2 2a
        f_t = f_t - w * ct_u2 * jnp.sign(u_d)
        f_rot = f_rot - w * c * speed * psi_dot
    f_n = trs_scale * model.C_N_max * f_trs + rot_scale * f_rot
    f_t = trs_scale * model.C_T_max * f_t
    lift = f_n * sin_psi - f_t * cos_psi
    thrust = f_n * cos_psi + f_t * sin_psi
    return WingForces(f_n, f_t, lift, thrust)
