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
