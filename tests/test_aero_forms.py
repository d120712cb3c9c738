"""The aerodynamics' other forms (issue 26): Dickinson et al. 1999's coefficients and the added mass of a flat plate."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.errors import InputError
from wingbeat.params import SANE_DICKINSON_C_ROT, derived_values, load_params
from wingbeat.physics.aero import added_mass_forces, dickinson_coefficients, wing_forces
from wingbeat.physics.vehicle import Actuators, vehicle_model, wing_stroke_accelerations
from wingbeat.physics.wing import cycle_average, periodic_state, pitch_response, wing_model
from wingbeat.report import model_form

from tolerances import FORMULA


def test_dickinson_1999_coefficients_at_three_angles_to_four_digits():
    # by hand from C_L = 0.225 + 1.58 sin(2.13 a - 7.20 deg), C_D = 1.92 - 1.55 cos(2.04 a - 9.82 deg):
    #  a = 10: C_L = 0.225 + 1.58 sin(14.10) = 0.225 + 1.58 * 0.24362 = 0.6099; C_D = 1.92 - 1.55 cos(10.58) = 0.3964
    #  a = 45: C_L = 0.225 + 1.58 sin(88.65) = 0.225 + 1.58 * 0.99972 = 1.8046; C_D = 1.92 - 1.55 * 0.13952 = 1.7037
    #  a = 76: C_L = 0.225 + 1.58 sin(154.68) = 0.225 + 1.58 * 0.42766 = 0.9007; C_D = 1.92 + 1.55 * 0.82135 = 3.1931
    for alpha, c_l, c_d in ((10.0, 0.6099, 0.3964), (45.0, 1.8046, 1.7037), (76.0, 0.9007, 3.1931)):
        got = dickinson_coefficients(math.radians(alpha))
        assert abs(float(got[0]) - c_l) < 5e-5 and abs(float(got[1]) - c_d) < 5e-5  # four digits, rounded


def test_dickinson_forces_are_lift_across_and_drag_along_the_stroke(params):
    """Stroke-relative flow is horizontal: F_L = K C_L phi'^2 up, F_T = -K C_D phi' |phi'| against the stroke."""
    p = load_params(overrides={"aero.model": "dickinson1999"})
    model = wing_model(p)
    for psi_deg, phi_dot in ((-14.0, 150.0), (30.0, -90.0), (-60.0, 40.0)):  # trailing edge trailing: lift up
        c_l, c_d = dickinson_coefficients(math.radians(90 - abs(psi_deg)))
        f = wing_forces(model, math.radians(psi_deg), 0.0, phi_dot)
        assert math.isclose(float(f.lift), model.K_trs * float(c_l) * phi_dot**2, rel_tol=FORMULA)
        assert math.isclose(float(f.thrust), -model.K_trs * float(c_d) * phi_dot * abs(phi_dot), rel_tol=FORMULA)
    # Sane & Dickinson 2002's C_rot, pi (3/4 - 0) on their scale, is twice that on Eq 20's; the paper's pi is not used
    assert math.isclose(model.K_rot / wing_model(params).K_rot, SANE_DICKINSON_C_ROT / math.pi, rel_tol=FORMULA)
    assert derived_values(p) == {"aero.C_rot": SANE_DICKINSON_C_ROT} and derived_values(params) == {}


def test_the_default_form_is_the_papers_code_and_the_shared_structure_agrees():
    p = load_params()
    assert wing_model(p).form is None  # the default takes the code it always took
    a, b = (periodic_state(wing_model(p, switchable=s), 1.4e-3, 0.0, steps=136) for s in (False, True))
    # two programs, one motion: the weight-0 blend and zero added mass add exact zeros; only the thrust's
    # round-off residue (1e-11 N of terms 1e-2 N) may differ in its last bits
    assert float(a.mean_lift) == float(b.mean_lift) or math.isclose(a.mean_lift, b.mean_lift, rel_tol=FORMULA)
    assert abs(float(a.mean_thrust) - float(b.mean_thrust)) < FORMULA * 1e-2


def _plate():
    """A rectangular flat plate of chord c = 0.27 R_W and span R_W = 8 cm, with added mass."""
    p = load_params(overrides={"wing.planform": "rectangle", "aero.added_mass": True})
    return p, wing_model(p)


def test_added_mass_of_a_flat_plate_pitching_and_sweeping_against_the_closed_form():
    """Classical 2-D added masses (Newman 1977, Sec 4.13): a plate of chord c has pi rho c^2/4 per span
    normal to itself at its mid-chord and pi rho c^4/128 of pitch inertia about it.  A plate pitching
    about its leading edge, sweeping at phi(t) = Phi cos(w t) with psi(t) = Psi sin(w t): its mid-chord's
    normal velocity is r phi' cos psi + (c/2) psi', and integrating over the span 0..R of the rectangle
    F = -(pi/4) rho c^2 [R^2/2 (phi'' cos psi - phi' psi' sin psi) + R c/2 psi''],
    M = (c/2) F - (pi/128) rho c^4 R psi''.
    """
    p, model = _plate()
    rho, R = p.environment.rho, p.wing.R_W
    c = p.wing.rectangle_chord_ratio * R
    Phi, Psi, w = 1.0, 0.6, 2 * math.pi * 25
    for t in (0.0013, 0.0071, 0.0167, 0.031):
        phi_dot, phi_ddot = -Phi * w * math.sin(w * t), -Phi * w * w * math.cos(w * t)
        psi, psi_dot, psi_ddot = Psi * math.sin(w * t), Psi * w * math.cos(w * t), -Psi * w * w * math.sin(w * t)
        force = -math.pi / 4 * rho * c**2 * (R**2 / 2 * (phi_ddot * math.cos(psi) - phi_dot * psi_dot * math.sin(psi))
                                              + R * c / 2 * psi_ddot)
        moment = c / 2 * force - math.pi / 128 * rho * c**4 * R * psi_ddot
        got = added_mass_forces(model.form.added_mass, math.sin(psi), math.cos(psi), psi_dot, psi_ddot, phi_dot, phi_ddot)
        # the planform's span integrals are Gauss-Legendre sums, exact for the rectangle; then ~20 operations
        assert math.isclose(float(got[0]), force, rel_tol=FORMULA) and math.isclose(float(got[1]), moment, rel_tol=FORMULA)
    # the pitch inertia about the leading edge: (pi/4) rho c^2 (c/2)^2 + (pi/128) rho c^4 = (9 pi / 128) rho c^4 per span
    assert math.isclose(model.form.added_mass.inertia, 9 * math.pi / 128 * rho * c**4 * R, rel_tol=FORMULA)


def test_the_pitch_equation_carries_the_added_mass_moment():
    """Eq 29 with the air's moment: J psi'' = z_CoP F_N - b psi' - k (psi - psi_0) + M_am(psi''), at the psi'' it returns."""
    _, model = _plate()
    psi, psi_dot, phi_dot, phi_ddot, k, psi0 = 0.3, -40.0, 120.0, -9000.0, 4e-3, 0.05
    f = wing_forces(model, psi, psi_dot, phi_dot)
    psi_ddot, total = pitch_response(model, k, psi0, psi, math.sin(psi), math.cos(psi), psi_dot, phi_dot, phi_ddot, f)
    f_am, m_am = added_mass_forces(model.form.added_mass, math.sin(psi), math.cos(psi), psi_dot, psi_ddot, phi_dot, phi_ddot)
    torque = model.z_cop * f.normal - model.b * psi_dot - k * (psi - psi0) + m_am
    assert math.isclose(model.J * float(psi_ddot), float(torque), rel_tol=1e-9, abs_tol=1e-9 * abs(float(m_am)))  # terms cancel
    # the air's force acts along the wing normal n = (cos psi, sin psi) in (s, z): on F_N, and on lift and thrust by n
    assert math.isclose(float(total.normal), float(f.normal + f_am), rel_tol=FORMULA)
    assert float(total.tangential) == float(f.tangential)
    assert math.isclose(float(total.lift), float(f.lift + f_am * math.sin(psi)), rel_tol=FORMULA)
    assert math.isclose(float(total.thrust), float(f.thrust + f_am * math.cos(psi)), rel_tol=FORMULA)


def test_the_vehicle_sees_the_stroke_acceleration_with_its_lagged_bias():
    """phi'' of Eq 37 while the bias lags towards its command: -phi_0 w^2 cos(w t) - rate beta'."""
    vm = vehicle_model(load_params(overrides={"aero.added_mass": True}))
    w, t, beta_dot = vm.wing, 0.0123, 0.7
    act = Actuators((4e-3, 4e-3), (0.0, 0.0), jnp.asarray(0.1), jnp.asarray(beta_dot))
    got = wing_stroke_accelerations(vm, t, act)
    want = -w.phi_0 * w.omega**2 * math.cos(w.omega * t) - vm.beta_rate * beta_dot
    assert all(math.isclose(float(a), want, rel_tol=FORMULA) for a in got)


@pytest.mark.parametrize("overrides", [{"aero.model": "dickinson1999", "aero.added_mass": True}])
def test_the_other_forms_differentiate_like_the_papers(overrides):
    model = wing_model(load_params(overrides=overrides))
    lift = lambda k: cycle_average(model, k, 0.0, steps=160).lift  # noqa: E731
    h = 1e-7
    fd = (lift(4e-3 + h) - lift(4e-3 - h)) / (2 * h)
    # implicit derivative against a central difference: truncation ~h^2 and the solve's 1e-9 tolerance / h
    assert math.isclose(float(jax.grad(lift)(4e-3)), float(fd), rel_tol=1e-5)


def test_a_bad_form_names_its_parameter():
    with pytest.raises(InputError, match="aero.model"):
        load_params(sets=["aero.model=vortex-lattice"])
    assert load_params(sets=["aero.added_mass=true"]).aero.added_mass is True


def _results(noisy, k_star, **per_variant):
    """A model-form summary as compute() writes it, with made-up numbers (``per_variant``: a field's four values)."""
    flights = lambda reached: {"takeoff_settled_s": 3.0, "seek_arrival_s": 4.0, "seek_final_error_m": 0.01,  # noqa: E731
                               "perturbation_arrival_s": 4.0, "crashed": [], "noisy_reached": reached}
    out = {"seeds": 4, "variants": [
        {"model": m, "added_mass": a, "k_rot": 4e-3, "beta_deg": 6.0, "psi0_deg": 0.5, "k_star": k, "lift_nominal": 0.52,
         "lift_kmax": 0.2, "mahjoubi2012": flights(n), "full-authority": flights(4)}
        for (m, a), n, k in zip(model_form.VARIANTS, noisy, k_star)]}
    for field, values in per_variant.items():
        for variant, value in zip(out["variants"], values):
            variant[field] = value
    return out


def test_the_verdicts_follow_the_numbers():
    text = model_form.text(_results((3, 2, 1, 0), (1.4e-3, 1.45e-3, 1.7e-3, 1.3e-3)))
    lines = {line.split(":")[0]: line for line in text.splitlines() if line.startswith("- ")}
    seek = next(v for k, v in lines.items() if k.startswith("- 7.4") and "paper's controller" in k)
    assert "yes / yes / no / no" in seek and "not robust: fails with `dickinson1999`, fails with `dickinson1999` + added" in seek
    k_star = next(v for k, v in lines.items() if k.startswith("- k* is"))
    assert "yes / yes / no / yes" in k_star and "not robust" in k_star
    assert "**robust to model form**" in next(v for k, v in lines.items() if "full-authority" in k and "7.4" in k)


def test_each_aerodynamic_verdict_reads_its_own_numbers():
    """The force-map verdicts, yes or no per variant, worked out by hand from made-up numbers on both sides
    of each threshold: lift at 3.7e-3 above 0.5 weights, at k_max below 0.5, and k_trim above k*."""
    text = model_form.text(_results((4, 4, 4, 4), (1.4e-3, 1.45e-3, 1.5e-3, 1.3e-3), k_rot=(2e-3, 1e-3, 4e-3, 1.2e-3),
                                    lift_nominal=(0.52, 0.48, 0.6, 0.501), lift_kmax=(0.2, 0.55, 0.3, 0.499)))
    lines = {line.split(":")[0]: line for line in text.splitlines() if line.startswith("- ")}
    expected = {"- the nominal stiffness": "yes / no / yes / yes", "- the stiffest joint": "yes / no / yes / yes",
                "- hover needs a stiffer joint": "yes / no / yes / no"}
    for start, verdicts in expected.items():
        line = next(v for k, v in lines.items() if k.startswith(start))
        assert f": {verdicts}." in line and "not robust" in line, line
