"""Muscle-joint model, Eqs 1-15."""

import jax
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wingbeat.physics.joint import activations, activations_for, impedance, joint_torque, stiffness_from_springs
from wingbeat.params import Joint

from tolerances import FORMULA

pos = st.floats(1e-4, 1e3)


@settings(max_examples=200, deadline=None)
@given(R=st.floats(1e-4, 1e-2), A=st.floats(0, 1e7), B=st.floats(0, 1e3), C=st.floats(-10, 10),
       x_c=st.floats(0, 5e-3), x_d=st.floats(-1e-3, 1e-3), psi=st.floats(-1.5, 1.5))
def test_spring_pair_torque_is_a_torsional_spring(R, A, B, C, x_c, x_d, psi):
    """Eq 15: R [F(delta_2) - F(delta_1)] = k_rot (psi - psi_0) with k_rot, psi_0 from Eqs 14 and 3."""
    joint = Joint(pulley_radius=R, A=A, B=B, C=C)
    k_rot, psi_0 = impedance(joint, x_c, x_d)
    tau = joint_torque(joint, x_c, x_d, psi)
    expected = k_rot * (psi - psi_0)
    assert np.isclose(tau, expected, rtol=1e-9, atol=1e-12 * (abs(A) * 1e-4 + B + abs(C) + 1) * R)


def test_stiffness_is_the_torque_derivative_and_independent_of_deflection():
    """Eq 9 equals d tau / d psi, and with quadratic springs it does not depend on psi (Eq 10)."""
    joint = Joint(pulley_radius=1e-3, A=1e6, B=200.0, C=0.3)
    x_c, x_d = 1.5e-3, 2e-4
    for psi in (-0.8, 0.0, 0.4, 1.2):
        dtau = jax.grad(lambda p: joint_torque(joint, x_c, x_d, p))(psi)
        assert np.isclose(dtau, stiffness_from_springs(joint, x_c, x_d, psi), rtol=FORMULA)
        assert np.isclose(dtau, impedance(joint, x_c, x_d)[0], rtol=FORMULA)


def test_linear_springs_give_a_constant_stiffness():
    """Eq 9 with sigma constant (A = 0): co-activation no longer changes k_rot."""
    joint = Joint(pulley_radius=2e-3, A=0.0, B=150.0)
    ks = [impedance(joint, x_c, 0.0)[0] for x_c in (0.0, 1e-3, 4e-3)]
    assert np.allclose(ks, 2 * joint.pulley_radius**2 * joint.B, rtol=FORMULA)
    quadratic = Joint(pulley_radius=2e-3, A=1e6, B=150.0)
    assert impedance(quadratic, 4e-3, 0.0)[0] > impedance(quadratic, 1e-3, 0.0)[0]


def test_activations_round_trip():
    joint = Joint()
    x1, x2 = 2.1e-3, 1.3e-3
    x_c, x_d = activations(x1, x2)
    assert np.isclose(x_c + x_d, x1) and np.isclose(x_c - x_d, x2)
    k, p0 = impedance(joint, x_c, x_d)
    back = activations_for(joint, k, p0)
    assert np.allclose(back, (x_c, x_d), rtol=FORMULA)
