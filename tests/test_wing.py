"""Wing-pitch dynamics and the periodic steady state, Eqs 29-31."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from wingbeat.physics.aero import wing_forces
from wingbeat.analysis.forcemap import force_map, point_forces
from wingbeat.params import load_params, with_overrides
from wingbeat.report.reproduce import section4_numbers
from wingbeat.physics.wing import cycle_history_jit, periodic_state_jit, stable_steps, wing_model


def test_mirror_symmetry_of_the_set_point(params):
    """psi_0 -> -psi_0 keeps the mean lift and flips the mean thrust; psi_0 = 0 gives no thrust."""
    for k in (8e-4, 1.4e-3, 4e-3):
        for p in (5.0, 15.0, 30.0):
            a, b = point_forces(params, k, p), point_forces(params, k, -p)
            # periodic solves (numerics.periodic_tol = 1e-8 rad): measured 1.7e-9 and 7.9e-9 apart, set by where
            # each solve stops, not by round-off
            assert math.isclose(a["mean_lift_N"], b["mean_lift_N"], rel_tol=1e-8)
            assert math.isclose(a["mean_thrust_N"], -b["mean_thrust_N"], rel_tol=1e-7)
        assert abs(point_forces(params, k, 0.0)["mean_thrust_per_weight"]) < 1e-8


def test_negative_set_point_gives_positive_thrust(params):
    """The paper's Fig 8: psi_0 < 0 drives the wing towards +s (increasing stroke angle)."""
    assert point_forces(params, 1.4e-3, -15.0)["mean_thrust_per_weight"] > 0.1


def test_independent_of_the_initial_pitch(params):
    model = wing_model(params)
    steps = stable_steps(model, 1.4e-3, params.numerics.steps_per_cycle)
    lifts = [periodic_state_jit(model, 1.4e-3, math.radians(-10), steps=steps, psi_init=math.radians(p)).mean_lift
             for p in (-70.0, -10.0, 0.0, 45.0)]
    assert np.ptp(lifts) < 1e-8 * abs(lifts[0])


def test_halving_the_step_changes_nothing_that_matters(params):
    """Mean forces (in body weights) move by less than 1e-4 when the RK4 step is halved."""
    base = point_forces(params, 1.4e-3, -15.0)
    n = base["steps_per_cycle"]
    fine = point_forces(with_overrides(params, numerics={"steps_per_cycle": 2 * n}), 1.4e-3, -15.0)
    assert fine["steps_per_cycle"] == 2 * n
    for key in ("mean_lift_per_weight", "mean_thrust_per_weight"):
        assert abs(fine[key] - base[key]) < 1e-4


def test_quasi_static_limit():
    """As J -> 0 (no damping, no rotational force) psi tracks the root of k (psi - psi_0) = z_CoP F_N."""
    p = with_overrides(load_params("mahjoubi2012-printed"), wing={"J_psi": 1e-12, "b_psi": 1e-8},
                       aero={"C_rot": 0.0})
    model = wing_model(p)
    k, psi0 = 1.4e-3, math.radians(-10)
    steps = stable_steps(model, k, 64)
    st = periodic_state_jit(model, k, psi0, steps=steps)
    t, phi, psi, _, forces = cycle_history_jit(model, k, psi0, st.state, steps=steps)

    def balance(x, rate):
        return k * (x - psi0) - model.z_cop * float(wing_forces(model, x, 0.0, rate).normal)

    rates = -model.phi_0 * model.omega * np.sin(model.omega * np.asarray(t))
    root = np.array([brentq(balance, -1.5, 1.5, args=(r,)) for r in rates])
    assert np.max(np.abs(np.asarray(psi) - root)) < math.radians(0.3)
    static_lift = np.mean([float(wing_forces(model, x, 0.0, r).lift) for x, r in zip(root, rates)])
    assert math.isclose(float(st.mean_lift), static_lift, rel_tol=5e-3)


@pytest.fixture(scope="module")
def section4(params):
    return section4_numbers(params)


def test_default_preset_reproduces_section_4(section4):
    """The acceptance numbers of the force analysis: measured deviation x 1.5 (lift +1.6 %, lift at 15 deg
    +1.9 %, thrust +0.6 %, k* +3.3 %).  Four of them are fitted (docs/reproduction.md)."""
    n = section4
    assert abs(n["lift0"] / 0.7252 - 1) < 0.025
    assert abs(n["thrust0"]) < 1e-6
    for key in ("lift_m15", "lift_p15"):
        assert abs(n[key] / 0.6366 - 1) < 0.03
    for key, sign in (("thrust_m15", 1), ("thrust_p15", -1)):
        assert abs(n[key] / (sign * 0.3098) - 1) < 0.01
    assert abs(n["k_star"] / 1.4e-3 - 1) < 0.05
    # predicted, not fitted: Section 6.2, the nominal stiffness lifts the vehicle, the stiffest one does not
    assert n["lift_nominal"] > 0.5 and n["lift_kmax"] < 0.5
    assert n["lift_loss15"] <= 0.13  # Section 4.2: "no larger than 13 %" within +-15 deg (measured 12.0 %)


def test_shape_of_figs_9_10(params):
    """Fig 10b: psi_0 between +-40 deg gives ever more thrust (odd in psi_0), the most near 40 deg; Fig 10a:
    at psi_0 = 0 stiffness changes lift but not thrust; lift falls off monotonically with |psi_0|."""
    psi0 = np.arange(0.0, 50.0, 5.0)
    ds = force_map(params, [1.4e-3, 3.7e-3], psi0, progress=False)
    thrust, lift = ds.mean_thrust_per_weight.values, ds.mean_lift_per_weight.values
    forwards = -thrust[0]  # at k*; psi_0 > 0 thrusts backwards
    assert np.all(np.diff(forwards[psi0 <= 40]) > 0) and forwards[psi0 == 45] < forwards[psi0 == 40]
    assert np.all(np.diff(lift, axis=1) < 0)
    assert np.abs(thrust[:, 0]).max() < 1e-6 and lift[0, 0] - lift[1, 0] > 0.2


# --------------------------------------------------------------------------- regression pins
# Not acceptance limits: today's numbers to 1e-6 relative, so that a change that moves them is seen.
SECTION4_PINS = {"lift0": 0.7365396382608285, "lift_m15": 0.6483871706436369, "lift_p15": 0.6483871698069394,
                 "thrust_m15": 0.31176039527123917, "thrust_p15": -0.3117603944345455, "k_star": 0.0014467838315105628,
                 "lift_loss15": 0.1196846223538508, "lift_nominal": 0.5202003205659557, "lift_kmax": 0.2055373465321592}


def test_pin_section_4_numbers(section4, params):
    for key, value in SECTION4_PINS.items():
        assert section4[key] == pytest.approx(value, rel=1e-6), key
    at40 = point_forces(params, 1.4e-3, 40.0)  # the wing pitches beyond 45 deg: C_T acts
    assert at40["mean_lift_per_weight"] == pytest.approx(0.19221577040612092, rel=1e-6)
    assert at40["mean_thrust_per_weight"] == pytest.approx(-0.5607522032840582, rel=1e-6)
    assert max(at40["psi_max_deg"], -at40["psi_min_deg"]) > 45


def test_printed_inertia_leaves_the_wing_almost_still():
    """Why the printed J_psi = 1.5e-4 kg m^2 cannot be the paper's: the wing hardly pitches."""
    r = point_forces(load_params("mahjoubi2012-printed"), 1.4e-3, 0.0)
    assert r["psi_max_deg"] - r["psi_min_deg"] < 1.0
    assert abs(r["mean_lift_per_weight"]) < 0.01


def test_force_map_is_batched_point_forces(params):
    ks, ps = np.array([9e-4, 1.4e-3, 3e-3]), np.array([-20.0, 0.0, 20.0])
    ds = force_map(params, ks, ps, chunk_rows=2, progress=False)
    assert ds.mean_lift_per_weight.dims == ("k_rot", "psi0")
    for i, k in enumerate(ks):
        for j, p in enumerate(ps):
            one = point_forces(params, float(k), float(p))
            assert math.isclose(float(ds.mean_lift_per_weight[i, j]), one["mean_lift_per_weight"], rel_tol=1e-9)
    assert np.allclose(ds.mean_thrust_per_weight[:, 0], -ds.mean_thrust_per_weight[:, 2], rtol=1e-7)


def test_same_inputs_same_numbers(params):
    a = point_forces(params, 2e-3, 7.0)
    b = point_forces(load_params(), 2e-3, 7.0)
    assert a == b  # one program on the same inputs (or read back from the cache): to the bit


def test_stable_steps_keep_rk4_inside_its_stability_region():
    """The step count puts h |lambda| at or below 2.5 (RK4's real-axis limit is 2.785) for the pitch's
    linearisation at peak stroke rate, at k = 0 and k_max, and is a multiple of 4, worked out here by hand."""
    p = load_params("mahjoubi2012-printed")
    for J, k_max in ((1e-10, 1.11e-2), (3e-10, 4e-3), (1e-9, 1.11e-2)):
        model = wing_model(with_overrides(p, wing={"J_psi": J}))
        rate = model.phi_0 * model.omega  # split 0.5: the peak stroke rate
        k_aero = model.z_cop * model.K_trs * model.C_N_max * rate**2
        b = model.b + model.z_cop * model.K_rot * rate
        lam = max(abs(r) for k in (0.0, k_max) for r in np.roots([J, b, k + k_aero]))  # J s^2 + b s + k = 0
        least = 2 * math.pi / model.omega * lam / 2.5  # steps per cycle that keep h |lambda| <= 2.5
        steps = stable_steps(model, k_max, 8)
        assert steps % 4 == 0 and least <= steps < least + 4, (J, steps, least)
    assert stable_steps(wing_model(load_params()), 1e-3, 4000) == 4000  # never fewer than asked for


@pytest.mark.parametrize("k", [1e-4, 2e-2])
def test_stiffness_range_ends_are_stable(params, k):
    r = point_forces(params, k, 45.0)
    assert math.isfinite(r["mean_lift_N"]) and r["periodic"]
