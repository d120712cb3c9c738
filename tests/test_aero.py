"""Quasi-steady coefficients and signed forces, Eqs 18-20, 23-26, 30-31."""

import math

import numpy as np

from wingbeat.physics.aero import normal_coefficient, tangential_coefficient, wing_forces
from wingbeat.physics.wing import wing_model

from tolerances import FORMULA


def test_coefficients_known_values():
    assert math.isclose(normal_coefficient(1.0, 3.4), 3.4)
    assert math.isclose(normal_coefficient(math.sin(math.radians(30)), 3.4), 1.7)
    # Eq 19: 0.4 cos^2(2 alpha) for alpha <= 45 deg, 0 above
    a = math.radians(20)
    assert math.isclose(tangential_coefficient(math.sin(a), math.cos(a), 0.4, math.radians(45)),
                        0.4 * math.cos(2 * a) ** 2, rel_tol=FORMULA)
    a = math.radians(50)
    assert tangential_coefficient(math.sin(a), math.cos(a), 0.4, math.radians(45)) == 0.0  # exact: a where, no rounding


def test_forces_oppose_the_stroke_and_mirror(params):
    model = wing_model(params)
    # Wing moving towards +s with the trailing edge trailing (psi < 0): drag along -s, lift up.
    f = wing_forces(model, -0.6, 0.0, 150.0)
    assert f.thrust < 0 and f.lift > 0 and f.normal < 0
    # At psi = 0 the plate is square to the flow: pure drag, no lift.
    f0 = wing_forces(model, 0.0, 0.0, 150.0)
    assert abs(f0.lift) < 1e-15 and f0.thrust < 0  # exactly 0 on any CPU: sin(0) = 0 and C_T = 0 at 90 deg
    assert math.isclose(-f0.thrust, model.K_trs * 3.4 * 150.0**2, rel_tol=FORMULA)
    # Mirror: psi -> -psi, psi' -> -psi', phi' -> -phi' keeps lift and flips thrust.
    for psi, dpsi, dphi in ((-0.6, 3.0, 150.0), (0.9, -20.0, 80.0), (1.2, 5.0, -40.0)):
        a, b = wing_forces(model, psi, dpsi, dphi), wing_forces(model, -psi, -dpsi, -dphi)
        assert np.isclose(a.lift, b.lift, rtol=FORMULA) and np.isclose(a.thrust, -b.thrust, rtol=FORMULA)


def test_rotational_force_opposes_pitch_velocity(params):
    """Eq 25 as the paper states it: F_N,rot acts against the wing's pitch velocity."""
    model = wing_model(params)
    base = wing_forces(model, 0.3, 0.0, 120.0).normal
    for dpsi in (-50.0, 50.0):
        extra = wing_forces(model, 0.3, dpsi, 120.0).normal - base
        assert np.sign(extra) == -np.sign(dpsi)
        # extra is a difference of normal forces 6 times its size: a few ulps lost, far inside FORMULA
        assert math.isclose(abs(extra), model.K_rot * 120.0 * 50.0, rel_tol=FORMULA)


def test_tangential_force_near_the_c_t_cutoff_of_the_preset(params):
    """Eq 19 up to 45 deg exactly: at alpha = 42 deg C_T = 0.4 cos^2(84 deg) > 0, at 46 deg it is 0."""
    model = wing_model(params)
    # Python floats both sides, 45 * (pi / 180): one IEEE multiplication, correctly rounded on every CPU
    assert math.isclose(model.C_T_cutoff, math.radians(45), rel_tol=1e-15)
    for alpha, c_t in ((42.0, 0.4 * math.cos(math.radians(84)) ** 2), (46.0, 0.0)):
        psi = math.radians(90 - alpha)  # sin(alpha) = |cos psi|
        f = wing_forces(model, psi, 0.0, 150.0)
        f_t = -model.K_trs * c_t * 150.0**2
        f_n = -model.K_trs * 3.4 * math.sin(math.radians(alpha)) * 150.0**2
        assert math.isclose(float(f.tangential), f_t, rel_tol=FORMULA, abs_tol=0.0)
        # Eqs 30-31: both components projected on lift (z) and thrust (s)
        assert math.isclose(float(f.lift), f_n * math.sin(psi) - f_t * math.cos(psi), rel_tol=FORMULA)
        assert math.isclose(float(f.thrust), f_n * math.cos(psi) + f_t * math.sin(psi), rel_tol=FORMULA)
