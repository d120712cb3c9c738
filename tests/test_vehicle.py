"""Eqs 34-35 geometry, open-loop vehicle behaviour and the hover trim."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.sim import trim as F
from wingbeat.physics.body import BodyState, euler_zxy, quaternion_zxy
from wingbeat.params import with_overrides
from wingbeat.physics.vehicle import LEFT, RIGHT, Command, VehicleState, vehicle_model, wing_wrench

from tolerances import FORMULA, STEPS_REL


def test_wing_wrench_matches_a_hand_calculation(params):
    vm = vehicle_model(params)
    z, r = vm.wing.z_cop, vm.r_cop
    phi, psi, lift, thrust = math.radians(30), math.radians(20), 0.02, 0.01
    for side in (LEFT, RIGHT):
        (fx, fy, fz), (mx, my, mz) = wing_wrench(vm, side, math.sin(phi), math.cos(phi), math.sin(psi),
                                                 math.cos(psi), lift, thrust)
        # by hand: the CoP swings about the root with phi and about the pitch axis with psi
        u = -5.8e-3 + r * math.sin(phi) + z * math.sin(psi) * math.cos(phi)  # CoP 5.8 mm behind the CoM
        y = side * (1.16e-2 / 2 + r * math.cos(phi) - z * math.sin(psi) * math.sin(phi))
        h = 2.89e-2 + z * (1 - math.cos(psi))
        force = np.array([thrust * math.cos(phi), -side * thrust * math.sin(phi), lift])
        np.testing.assert_allclose([fx, fy, fz], force, rtol=FORMULA)
        # atol: FORMULA of the moments' 1e-3 N m, for a component that cancels
        np.testing.assert_allclose([mx, my, mz], np.cross([u, y, h], force), rtol=FORMULA, atol=1e-15)
    assert r == pytest.approx(6.35e-2 - 1.16e-2 / 2)


def test_lever_arms_reproduce_table_2_at_rest(params):
    vm = vehicle_model(params)
    _, (mx, my, mz) = wing_wrench(vm, LEFT, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0)  # unit lift at phi = psi = 0
    # a unit lift at (U, R, H) gives the moment (R, -U, 0): Table 2's R(0) and U(0), the CoP behind
    # the CoM, so that lift alone pitches the nose down (a positive pitch moment; positive pitch is nose
    # down), which the trim's forward stroke bias cancels
    assert (mx, my, mz) == pytest.approx((6.35e-2, 5.8e-3, 0.0))


def _at_rest(setup, q=(1.0, 0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0)):
    body = BodyState(jnp.zeros(3), jnp.zeros(3), jnp.asarray(q), jnp.asarray(rates))
    return VehicleState(body, jnp.zeros(2), jnp.zeros(2), jnp.full(2, 3.7e-3), jnp.zeros(2), jnp.zeros(()))


def _still_command():
    return Command(jnp.full(2, 3.7e-3), jnp.zeros(2), jnp.zeros(()))


def test_free_fall_with_the_wings_still(params):
    p = with_overrides(params, stroke={"phi_0_deg": 0.0})
    s = F.setup(p, trimmed=False)
    end, samples = F.open_loop(s, _at_rest(s), _still_command(), 10)  # 0.4 s
    t = 10 / p.stroke.frequency_hz
    m, b, g = p.body.m_body, p.body.b_v, p.environment.g
    v_term = math.sqrt(m * g / b)
    fall = v_term**2 / g * math.log(math.cosh(g * t / v_term))  # quadratic drag, from rest
    assert float(end.body.position[2]) == pytest.approx(-fall, rel=1e-6)
    # exact zeros on any CPU (measured): still wings make no force, 0 * x = 0
    assert np.abs(np.asarray(end.body.position[:2])).max() < 1e-12
    assert np.abs(np.asarray(samples.angles)).max() < 1e-12


def test_tilted_body_falls_along_world_gravity_and_keeps_its_angles(params):
    p = with_overrides(params, stroke={"phi_0_deg": 0.0}, body={"b_v": 0.0})
    s = F.setup(p, trimmed=False)
    q = quaternion_zxy(math.radians(20), math.radians(-30), math.radians(50))
    end, _ = F.open_loop(s, _at_rest(s, q), _still_command(), 5)
    t = 5 / p.stroke.frequency_hz
    # RK4 is exact on a parabola: rounding only (measured 1e-16 m, 7e-15 deg)
    np.testing.assert_allclose(np.asarray(end.body.position), [0, 0, -0.5 * p.environment.g * t**2], atol=1e-10)
    np.testing.assert_allclose(np.degrees(np.asarray(euler_zxy(end.body.attitude))), [20, -30, 50], atol=1e-9)


def test_yaw_rate_decays_with_the_body_damping(params):
    p = with_overrides(params, stroke={"phi_0_deg": 0.0})
    s = F.setup(p, trimmed=False)
    w0 = 0.5
    end, samples = F.open_loop(s, _at_rest(s, rates=(0.0, 0.0, w0)), _still_command(), 2)
    tau = p.body.J_zz / p.body.b_omega
    t = 2 / p.stroke.frequency_hz
    # tau = 10 ms, the body's fastest mode: RK4 at the 2 ms body step, h / tau = 0.2 (measured 1.3e-4 after 8 tau)
    assert float(end.body.rates[2]) == pytest.approx(w0 * math.exp(-t / tau), rel=3e-4)
    fine = s._replace(steps_per_tick=4 * s.steps_per_tick)
    end_fine, _ = F.open_loop(fine, _at_rest(fine, rates=(0.0, 0.0, w0)), _still_command(), 2)
    assert float(end_fine.body.rates[2]) == pytest.approx(w0 * math.exp(-t / tau), rel=1e-6)  # fourth order
    yaw = float(euler_zxy(end.body.attitude)[2])
    assert yaw == pytest.approx(w0 * tau * (1 - math.exp(-t / tau)), rel=1e-7)


def test_actuator_lag_is_a_first_order_step_response(params):
    p = with_overrides(params, stroke={"phi_0_deg": 0.0})
    s = F.setup(p, trimmed=False)
    cmd = Command(jnp.full(2, 5.0e-3), jnp.radians(jnp.array([10.0, -10.0])), jnp.radians(jnp.asarray(5.0)))
    end, _ = F.open_loop(s, _at_rest(s), cmd, 1)
    t = 1 / p.stroke.frequency_hz
    c = p.controller
    np.testing.assert_allclose(np.asarray(end.k_rot), 5e-3 + (3.7e-3 - 5e-3) * math.exp(-c.k_crossover * t), rtol=1e-9)
    np.testing.assert_allclose(np.degrees(np.asarray(end.psi_0)), np.array([10, -10]) * (1 - math.exp(-c.psi0_crossover * t)), rtol=1e-9)
    assert math.degrees(float(end.beta)) == pytest.approx(5 * (1 - math.exp(-c.beta_crossover * t)), rel=1e-9)


@pytest.fixture(scope="module")
def trimmed():
    from wingbeat.params import load_params

    return F.setup(load_params())


def test_hover_trim_is_near_nominal_and_holds_altitude_open_loop(trimmed):
    s = trimmed
    assert s.trim.k_rot == pytest.approx(3.7e-3, rel=0.15)  # the paper's nominal stiffness hovers
    assert 0 < math.degrees(s.trim.beta) < 15  # the CoP is behind the CoM: the stroke is biased forwards
    vehicle = F.initial_vehicle(s, (0.0, 0.0, 0.0))
    end, samples = F.open_loop(s, vehicle, F.hover_command(s), 10)  # 10 strokes, no controller
    n = s.samples * s.steps_per_tick
    means = np.asarray(samples.position).reshape(10, n, 3).mean(axis=1)
    assert np.abs(means).max() < 1e-4  # cycle-mean position stays put within 0.1 mm
    assert np.degrees(np.abs(np.asarray(samples.angles))).max() < 1.0  # the 25 Hz shaking only


def test_pin_hover_trim(trimmed):
    """Regression pin (not an acceptance limit): today's trim to 1e-6 relative."""
    t = trimmed.trim
    assert t.k_rot == pytest.approx(0.004120148315955202, rel=1e-6)
    assert t.beta == pytest.approx(0.1128116631693229, rel=1e-6)
    assert t.psi_0 == pytest.approx(0.011779577893080428, rel=1e-6)


def test_off_trim_stiffness_climbs_or_sinks(trimmed):
    s = trimmed
    vehicle = F.initial_vehicle(s, (0.0, 0.0, 0.0))
    heights = []
    for k in (s.trim.k_rot * 0.9, s.trim.k_rot * 1.1):
        cmd = F.hover_command(s)._replace(k_rot=jnp.full(2, k))
        end, _ = F.open_loop(s, vehicle._replace(k_rot=jnp.full(2, k)), cmd, 10)
        heights.append(float(end.body.position[2]))
    assert heights[0] > 1e-3 and heights[1] < -1e-3  # softer joints lift more (Fig 10a)


def test_multirate_step_agrees_with_classical_rk4_of_the_whole_vehicle(trimmed):
    from jax import lax

    from wingbeat.physics.vehicle import flatten, rk4_step, unflatten

    s = trimmed
    vehicle = F.initial_vehicle(s, (0.0, 0.0, 0.0))
    cmd = F.hover_command(s)._replace(k_rot=jnp.full(2, 3.9e-3), psi_0=jnp.array([0.1, -0.05]),
                                      beta=jnp.asarray(0.15))  # off trim: it climbs, surges, yaws and pitches
    end, _ = F.open_loop(s, vehicle, cmd, 10)  # 10 strokes, the flights' integrator
    h = s.controller.dt / 68  # the coupled system, 272 steps per stroke
    ref, _ = lax.scan(lambda st, i: (rk4_step(s.vehicle, i * h, st, h, cmd), None), flatten(vehicle),
                      jnp.arange(10 * s.samples * 68))
    ref = unflatten(ref)
    assert np.abs(np.asarray(ref.body.position)).max() > 0.01  # it did move
    assert np.abs(np.asarray(end.body.position - ref.body.position)).max() < 5e-5  # measured 1.7e-5 m
    assert np.abs(np.asarray(end.body.attitude - ref.body.attitude)).max() < 1e-5
    assert np.abs(np.asarray(end.psi - ref.psi)).max() < 1e-5
    np.testing.assert_allclose(np.asarray(end.k_rot), np.asarray(ref.k_rot), rtol=FORMULA)  # lags solved exactly


def _shaped(state: VehicleState, amplitude, split) -> VehicleState:
    return state._replace(amplitude=jnp.asarray(amplitude), split=jnp.asarray(split))


@pytest.mark.parametrize("case", ["paper", "body-relative in wind", "configured strokes", "commanded strokes",
                                  "commanded strokes, substeps scanned", "body-relative in wind, substeps scanned",
                                  "commanded strokes, substeps scanned, vectorised sine",
                                  "body-relative in wind, substeps scanned, vectorised sine"])
def test_paired_wings_integrate_the_same_vehicle(params, case, monkeypatch):
    """Both wings as one (left, right) pair of arrays (what single flights run) against one wing at a
    time (what vmapped batches run): the same formulas, so the same state to rounding.  "vectorised
    sine": the scanned substeps with trig.sincos, as they run where LLVM optimises (the suite turns it
    off, and multirate_step then takes the C library's)."""
    from wingbeat.params import with_dotted
    from wingbeat.physics import vehicle
    from wingbeat.physics.vehicle import flatten, multirate_step, unflatten

    scanned = "scanned" in case
    if case.endswith("vectorised sine"):
        monkeypatch.setattr(vehicle, "optimising", lambda: True)
    case = case.split(",")[0]
    p = {"paper": params, "commanded strokes": params,
         "body-relative in wind": with_dotted(params, {"aero.body_relative": True}),
         "configured strokes": with_dotted(params, {"stroke.split_cycle": 0.45, "stroke.amplitude_offset_deg": 3.0,
                                                    "stroke.split_offset": 0.02})}[case]
    model = vehicle_model(p)
    body = BodyState(jnp.zeros(3), jnp.array([0.2, -0.1, 0.05]), quaternion_zxy(0.1, -0.05, 0.2), jnp.array([0.4, -0.2, 0.3]))
    state = VehicleState(body, jnp.array([0.3, -0.1]), jnp.array([5.0, -3.0]), jnp.full(2, 4e-3),
                         jnp.array([0.05, -0.02]), jnp.asarray(0.1))
    cmd = Command(jnp.array([3.5e-3, 4.5e-3]), jnp.array([0.1, -0.2]), jnp.asarray(0.15))
    if case == "commanded strokes":
        state = _shaped(state, [1.0, 1.05], [0.5, 0.47])
        cmd = cmd._replace(amplitude=jnp.array([1.1, 0.95]), split=jnp.array([0.45, 0.55]))
    wind = (lambda t, position: (0.5, -0.3, 0.2 * t)) if case == "body-relative in wind" else None
    single, paired = flatten(state), flatten(state, paired=True)
    for i in range(5):  # 5 body steps: 10 ms, a quarter stroke
        single = multirate_step(model, i * 2e-3, single, 2e-3, 10, cmd, wind=wind)
        paired = multirate_step(model, i * 2e-3, paired, 2e-3, 10, cmd, wind=wind, paired=True, scan_substeps=scanned)
    leaves = lambda s: np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(s)])  # noqa: E731
    a, b = leaves(unflatten(single)), leaves(unflatten(paired))
    assert np.abs(a - leaves(state)).max() > 1e-3  # it moved
    # two programs, 5 body steps: measured 2.6e-15 of each component apart
    np.testing.assert_allclose(b, a, rtol=STEPS_REL, atol=STEPS_REL / 10)
