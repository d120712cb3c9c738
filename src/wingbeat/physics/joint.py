"""Muscle-joint model of Section 2.2 (Fig 4, Eqs 1-15).

Two identical quadratic springs, F(delta) = A delta^2 / 2 + B delta + C (Eq 13), pull on a pulley of
radius R.  Co-activation x_c sets the joint stiffness, differential activation x_d the set point.
"""

from __future__ import annotations

import jax.numpy as jnp

from ..params import Joint


def activations(x1, x2):
    """Co-activation and differential activation from the two input displacements (Eqs 1-2)."""
    return 0.5 * (x1 + x2), 0.5 * (x1 - x2)


def spring_force(joint: Joint, delta):
    """Force of one quadratic spring at deflection delta (Eq 13)."""
    return 0.5 * joint.A * delta**2 + joint.B * delta + joint.C


def spring_stiffness(joint: Joint, delta):
    """sigma(delta) = dF/d delta = A delta + B (Eqs 7, 12)."""
    return joint.A * delta + joint.B


def deflections(joint: Joint, x_c, x_d, psi):
    """Spring deflections at pitch angle psi (Eqs 3-6): delta_1,2 = x_c -+ R (psi - psi_0)."""
    R = joint.pulley_radius
    d_psi = psi - x_d / R
    return x_c - R * d_psi, x_c + R * d_psi


def joint_torque(joint: Joint, x_c, x_d, psi):
    """Torque of the spring pair on the pulley, tau = R [F_2(delta_2) - F_1(delta_1)] (Eq 8)."""
    d1, d2 = deflections(joint, x_c, x_d, psi)
    return joint.pulley_radius * (spring_force(joint, d2) - spring_force(joint, d1))


def stiffness_from_springs(joint: Joint, x_c, x_d, psi):
    """k_rot = R^2 [sigma_1 + sigma_2] at the current deflection (Eq 9)."""
    d1, d2 = deflections(joint, x_c, x_d, psi)
    return joint.pulley_radius**2 * (spring_stiffness(joint, d1) + spring_stiffness(joint, d2))


def impedance(joint: Joint, x_c, x_d):
    """(k_rot, psi_0) from the activations: k_rot = 2 R^2 (A x_c + B) (Eq 14), psi_0 = x_d / R (Eq 3)."""
    R = joint.pulley_radius
    return 2 * R**2 * (joint.A * x_c + joint.B), x_d / R


def activations_for(joint: Joint, k_rot, psi_0):
    """Inverse of :func:`impedance`: the (x_c, x_d) that give stiffness k_rot and set point psi_0.

    Needs A > 0 (with linear springs, A = 0, the stiffness cannot be tuned: Eq 9).
    """
    if joint.A <= 0:
        raise ValueError("joint.A must be > 0 to tune stiffness: linear springs give constant k_rot (Eq 9)")
    R = joint.pulley_radius
    return (jnp.asarray(k_rot) / (2 * R**2) - joint.B) / joint.A, jnp.asarray(psi_0) * R
