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

``aero.model = "dickinson1999"`` replaces the coefficients of Eqs 18-20 by Dickinson, Lehmann & Sane
(1999)'s fits and Sane & Dickinson (2002)'s C_rot; ``aero.added_mass`` adds the force and pitch moment
of the air the wing accelerates (Sane & Dickinson 2001; Whitney & Wood 2010): docs/conventions.md,
"Aerodynamic model form".  The paper's form is the default and takes exactly the code it always took.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp


class AddedMass(NamedTuple):
    """Added-mass constants of one wing (:func:`added_mass_forces`), each a span integral [SI]."""

    force: float         # (pi/4) rho int c^2 r dr      [kg m]: normal force per unit of the stroke's normal acceleration
    force_pitch: float   # (pi/8) rho int c^3 dr        [kg m]: normal force per unit of psi''
    moment: float        # (pi/8) rho int c^3 r dr      [kg m^2]: pitch moment per unit of the normal acceleration
    inertia: float       # (9 pi/128) rho int c^4 dr    [kg m^2]: the added pitch inertia about the leading edge


class AeroForm(NamedTuple):
    """The model-form choices as numbers, in :class:`wingbeat.physics.wing.WingModel` (None there: the paper's
    form, and the code it always took).

    Every other choice of ``aero.model`` and ``aero.added_mass`` takes this one form, so that all share one
    compiled program (the report flies them in one batch): ``dickinson`` weighs Dickinson's coefficients
    against the paper's, C = (1 - w) C_paper + w C_Dickinson (0 or 1: each term then exact), and the
    added-mass constants are zeros when it is off (the terms then add exact zeros)."""

    dickinson: float
    added_mass: AddedMass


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


DICKINSON_LIFT = (0.225, 1.58, 2.13, -7.20)    # C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg)
DICKINSON_DRAG = (1.92, -1.55, 2.04, -9.82)    # C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)
DICKINSON_CN_SLOPE = 3.74  # max |dC_N/d alpha| of the fits over 0..90 deg (3.7316, on a 1e5-point grid), for stable_steps


def dickinson_coefficients(alpha):
    """(C_L, C_D) of Dickinson, Lehmann & Sane (1999)'s robofly fits at the angle of attack alpha [rad]."""
    deg = jnp.pi / 180
    a, b, k, shift = DICKINSON_LIFT
    c_l = a + b * jnp.sin(k * alpha + shift * deg)
    a, b, k, shift = DICKINSON_DRAG
    c_d = a + b * jnp.cos(k * alpha + shift * deg)
    return c_l, c_d


def dickinson_normal_tangential(sin_alpha, cos_alpha):
    """(C_N, C_T) of the 1999 fits, the force along the normal and the chord (both against the plate's motion).

    Lift is perpendicular to the flow, drag against it: C_N = C_L cos a + C_D sin a, C_T = C_D cos a -
    C_L sin a (C_T < 0: leading-edge suction).  ``sin_alpha``, ``cos_alpha`` >= 0, not both 0."""
    c_l, c_d = dickinson_coefficients(jnp.arctan2(sin_alpha, cos_alpha))
    return c_l * cos_alpha + c_d * sin_alpha, c_d * cos_alpha - c_l * sin_alpha


def added_mass_forces(am: AddedMass, sin_psi, cos_psi, psi_dot, psi_ddot, phi_dot, phi_ddot):
    """(F_N, M): the added-mass normal force [N] along n and pitch moment [N m] in the +psi sense.

    Each blade element is a flat plate of chord c pitching about its leading edge.  Its mid-chord
    moves along n at v = r phi' cos psi + (c/2) psi'; the air it accelerates, (pi/4) rho c^2 per span
    (plus (pi/128) rho c^4 of pitch inertia about the mid-chord), pushes back (Sane & Dickinson 2001,
    Whitney & Wood 2010):

        dF_N = -(pi/4) rho c^2 v' dr,   dM = (c/2) dF_N - (pi/128) rho c^4 psi'' dr,
        v' = r a_n + (c/2) psi'',   a_n = phi'' cos psi - phi' psi' sin psi.
    """
    a_n = phi_ddot * cos_psi - phi_dot * psi_dot * sin_psi
    return -am.force * a_n - am.force_pitch * psi_ddot, -am.moment * a_n - am.inertia * psi_ddot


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
    """:func:`wing_forces` from sin psi and cos psi, for callers that need them too.

    Without added mass: :func:`wingbeat.physics.wing.pitch_response` adds it."""
    sin_alpha, cos_alpha = jnp.abs(cos_psi), jnp.abs(sin_psi)
    dyn = phi_dot * jnp.abs(phi_dot)  # phi'^2 with the sign of phi'
    if model.form is not None:  # the same signs, the coefficients weighed (AeroForm)
        w = model.form.dickinson
        c_n, c_t = dickinson_normal_tangential(sin_alpha, cos_alpha)
        c_n = (1.0 - w) * normal_coefficient(sin_alpha, model.C_N_max) + w * c_n
        c_t = (1.0 - w) * tangential_coefficient(sin_alpha, cos_alpha, model.C_T_max, model.C_T_cutoff) + w * c_t
        f_n = -model.K_trs * c_n * dyn * jnp.sign(cos_psi) - model.K_rot * jnp.abs(phi_dot) * psi_dot
        f_t = -model.K_trs * c_t * dyn * jnp.sign(sin_psi)
        return WingForces(f_n, f_t, f_n * sin_psi - f_t * cos_psi, f_n * cos_psi + f_t * sin_psi)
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


class ElementFlow(NamedTuple):
    """Each span station's air velocity u = (u_s, u_z) in the wing's chordwise plane and its size: the
    part of :func:`body_relative_forces` that the wing's pitch does not change (tuples, one per station).

    A flight's integrator computes it once for each of its stage times, ahead of the pitch."""

    u_s: tuple
    u_z: tuple
    speed2: tuple  # |u|^2
    safe2: tuple   # |u|^2, or 1 at rest: sqrt and division with finite derivatives there
    speed: tuple   # |u|, 0 at rest


def element_flow(span: SpanRule, phi_dot, air) -> ElementFlow:
    """The :class:`ElementFlow` of a wing at stroke rate phi' in ``air = (a_s, a_z, b_s, b_z)``
    (:func:`body_relative_forces`)."""
    a_s, a_z, b_s, b_z = air
    r = span.radius
    u_s = tuple(r * x * (phi_dot + b_s) + a_s for x in span.nodes)
    u_z = tuple(a_z + r * x * b_z for x in span.nodes)
    speed2 = tuple(us * us + uz * uz for us, uz in zip(u_s, u_z))
    safe2 = tuple(jnp.where(v > 0, v, 1.0) for v in speed2)
    return ElementFlow(u_s, u_z, speed2, safe2, tuple(jnp.where(v > 0, jnp.sqrt(q), 0.0) for v, q in zip(speed2, safe2)))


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
    With Dickinson's coefficients F_N,trs = -K C_N(alpha) |u|^2 sign(u . n) and C_T(alpha) of
    :func:`dickinson_normal_tangential`.
    """
    return flow_forces(model, span, element_flow(span, phi_dot, air), sin_psi, cos_psi, psi_dot)


def flow_forces(model, span: SpanRule, flow: ElementFlow, sin_psi, cos_psi, psi_dot) -> WingForces:
    """:func:`body_relative_forces` from the wing's :class:`ElementFlow`: the part that its pitch changes."""
    r = span.radius
    trs_scale = model.K_trs / (r * r * sum(w * x * x for w, x in zip(span.weights, span.nodes)))
    rot_scale = model.K_rot / (r * sum(w * c * x for w, c, x in zip(span.weights, span.chords, span.nodes)))
    sin_cut = jnp.sin(model.C_T_cutoff)
    f_trs = f_t = f_rot = 0.0
    for w, c, u_s, u_z, speed2, safe2, speed in zip(span.weights, span.chords, *flow):
        u_n = u_s * cos_psi + u_z * sin_psi   # along n = (cos psi, sin psi)
        u_d = u_s * sin_psi - u_z * cos_psi   # along d = (sin psi, -cos psi)
        cos_2alpha_u2 = u_d * u_d - u_n * u_n  # |u|^2 cos(2 alpha)
        ct_u2 = jnp.where(jnp.abs(u_n) <= sin_cut * speed, cos_2alpha_u2 * cos_2alpha_u2 / safe2, 0.0)  # |u|^2 cos^2 2a
        if model.form is None:
            f_trs = f_trs - w * speed * u_n
            f_t = f_t - w * ct_u2 * jnp.sign(u_d)
        else:  # C_N,max and C_T,max inside the sums, each weighed against Dickinson's (AeroForm)
            d = model.form.dickinson
            moving = speed2 > 0
            safe = jnp.where(moving, speed, 1.0)
            c_n, c_t = dickinson_normal_tangential(jnp.where(moving, jnp.abs(u_n), 1.0) / safe, jnp.abs(u_d) / safe)
            f_trs = f_trs - w * ((1.0 - d) * model.C_N_max * speed * u_n + d * c_n * speed2 * jnp.sign(u_n))
            f_t = f_t - w * ((1.0 - d) * model.C_T_max * ct_u2 + d * c_t * speed2) * jnp.sign(u_d)
        f_rot = f_rot - w * c * speed * psi_dot
    if model.form is not None:
        f_n, f_t = trs_scale * f_trs + rot_scale * f_rot, trs_scale * f_t
    else:
        f_n = trs_scale * model.C_N_max * f_trs + rot_scale * f_rot
        f_t = trs_scale * model.C_T_max * f_t
    lift = f_n * sin_psi - f_t * cos_psi
    thrust = f_n * cos_psi + f_t * sin_psi
    return WingForces(f_n, f_t, lift, thrust)
