"""Actuator power (wingbeat.power) against independent computations: finite differences, separate force parts."""

import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.analysis import power as PW
from wingbeat.physics.aero import wing_forces
from wingbeat.physics.joint import activations_for, spring_force
from wingbeat.physics.wing import wing_model


@pytest.mark.parametrize("k_rot, psi_0, k_dot, psi0_dot, psi", [
    (3.7e-3, 0.12, 2e-3, 0.9, 0.21),
    (2.1e-3, -0.2, -1.5e-3, -0.6, -0.35),
])
def test_muscle_power_is_force_times_the_finite_difference_of_its_input(params, k_rot, psi_0, k_dot, psi0_dot, psi):
    """Muscle i pulls its input end x_i (x_1,2 = x_c +- x_d, Eqs 1-2) with the force of its spring at
    delta_1 = x_1 - R psi, delta_2 = x_2 + R psi (Eqs 3-6): P_i = F(delta_i) dx_i/dt, dx_i/dt here by
    central differences of the inputs of a joint whose k_rot and psi_0 both change.  Central differences
    of these (near-linear) maps are exact to ~1e-9 relative; the bound is 1e-6."""
    j = params.joint
    R = j.pulley_radius

    def inputs(t):
        x_c, x_d = (float(v) for v in activations_for(j, k_rot + k_dot * t, psi_0 + psi0_dot * t))
        return np.array([x_c + x_d, x_c - x_d])

    h = 1e-4
    rates = (inputs(h) - inputs(-h)) / (2 * h)
    x1, x2 = inputs(0.0)
    forces = np.array([float(spring_force(j, x1 - R * psi)), float(spring_force(j, x2 + R * psi))])
    expected = forces * rates
    assert np.all(np.abs(rates) > 0) and abs(rates[0] - rates[1]) > 0.1 * np.abs(rates).max()  # both parts matter
    got = np.array([float(p) for p in PW.muscle_power(j, k_rot, psi_0, k_dot, psi0_dot, psi)])
    np.testing.assert_allclose(got, expected, rtol=1e-6)


@pytest.mark.parametrize("psi, psi_dot, phi_dot", [(0.7, 35.0, -20.0), (-0.4, -60.0, 28.0), (1.1, 12.0, 9.0)])
def test_stroke_moment_splits_thrust_into_its_translational_and_rotational_parts(params, psi, psi_dot, phi_dot):
    """M_aero = r_trs T_trs + r_rot T_rot: the thrust of the translational forces alone (K_rot = 0)
    acts at r_trs, that of the rotational force alone (K_trs = 0, Eq 25) at r_rot (module docstring).
    The parts come from wing_forces with the other part switched off, not from the power module."""
    wing = wing_model(params)
    arms = PW.stroke_arms(params)
    assert abs(arms.r_trs - arms.r_rot) > 0.05 * arms.r_trs  # the split matters
    full = wing_forces(wing, psi, psi_dot, phi_dot).thrust
    trs = wing_forces(wing._replace(K_rot=0.0), psi, psi_dot, phi_dot).thrust
    rot = wing_forces(wing._replace(K_trs=0.0), psi, psi_dot, phi_dot).thrust
    assert float(full) == pytest.approx(float(trs + rot), rel=1e-12)
    assert abs(float(rot)) > 0.05 * abs(float(full))
    expected = arms.r_trs * float(trs) + arms.r_rot * float(rot)
    got = float(PW.aero_stroke_moment(wing, arms, jnp.asarray(psi), jnp.asarray(psi_dot), jnp.asarray(phi_dot), full))
    assert got == pytest.approx(expected, rel=1e-10)
