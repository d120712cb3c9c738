"""Moving air (issue 11): body-relative blade elements, wind fields, sensors, the physical preset."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.sim import trim as F
from wingbeat.sim import scenarios as S
from wingbeat.physics.aero import span_rule
from wingbeat.physics.body import BodyState, quaternion_zxy, rotation_matrix
from wingbeat.params import load_params, with_dotted
from wingbeat.physics.planform import Planform
from wingbeat.sim.plant import Plant, SensorState, sense
from wingbeat.physics.vehicle import Actuators, AirMotion, Command, VehicleState, flatten, multirate_step, pitch_and_wrench, \
    vehicle_model
from wingbeat.physics.wind import dryden_series, wind_at, wind_field

from tolerances import FLIGHT_M, FORMULA


@pytest.fixture(scope="module")
def relative(params):
    return with_dotted(params, {"aero.body_relative": True})


@pytest.fixture(scope="module")
def physical():
    return F.setup(load_params("wingbeat-physical"))


def _leaves(out):
    (rates, (force, torque)) = out
    return np.array([float(x) for pair in rates for x in pair] + [float(x) for x in (*force, *torque)])


ACT = Actuators((3e-3, 2e-3), (0.1, -0.2), 0.05, 0.3)
PITCH = ((0.3, 20.0), (-0.5, -40.0))


@pytest.mark.parametrize("form", [{}, {"aero.model": "dickinson1999"}], ids=["mahjoubi2012", "dickinson1999"])
@pytest.mark.parametrize("t", [0.0, 0.003, 0.011, 0.027])  # both half-strokes: u . n of either sign
def test_body_relative_at_rest_in_still_air_is_the_papers_form(params, form, t):
    """The blade elements in still air sum to the stroke-relative closed form, with each aerodynamic form."""
    params = with_dotted(params, form)
    relative = with_dotted(params, {"aero.body_relative": True})
    paper = _leaves(pitch_and_wrench(vehicle_model(params), t, PITCH, ACT))
    still = _leaves(pitch_and_wrench(vehicle_model(relative), t, PITCH, ACT, AirMotion((0.0,) * 3, (0.0,) * 3)))
    # two formulas, the same numbers: measured 3e-16 of the largest component apart
    np.testing.assert_allclose(still, paper, rtol=FORMULA, atol=1e-15)
    moving = _leaves(pitch_and_wrench(vehicle_model(relative), t, PITCH, ACT, AirMotion((0.3, 0.0, 0.0), (0.0,) * 3)))
    assert np.abs(moving - paper).max() > 1e-4 * np.abs(paper).max()  # and the body's motion does reach it


def test_span_rule_integrates_chord_weighted_polynomials_exactly():
    planform = Planform.mahjoubi2012()
    rule = span_rule(planform, 3)
    for k in range(6):
        assert sum(w * x**k for w, x in zip(rule.weights, rule.nodes)) == pytest.approx(planform.moment(1, k), rel=1e-6)


def _moving_vehicle(model, velocity_world, q):
    body = BodyState(jnp.zeros(3), rotation_matrix(q).T @ jnp.asarray(velocity_world), q, jnp.array([0.4, -0.2, 0.3]))
    return flatten(VehicleState(body, jnp.array([0.3, -0.1]), jnp.array([5.0, -3.0]), jnp.full(2, 4e-3),
                                jnp.array([0.05, -0.02]), jnp.asarray(0.1)))


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.0), (0.4, -0.7, 1.9)])
def test_galilean_invariance_a_body_carried_by_the_wind_feels_still_air(relative, angles):
    """A body moving at w through a wind w feels the wing forces of a body at rest in still air, at any
    attitude, to rounding; flown on, it keeps the same wing pitch, rates and attitude, its velocity w
    apart (to 1e-8: RK4 integrates the body-frame velocity, in which the two differ)."""
    from wingbeat.physics.vehicle import air_motion, body_wind

    model = vehicle_model(relative)
    q = quaternion_zxy(*angles)
    w = jnp.array([0.8, -0.5, 0.3])
    cmd = Command(jnp.full(2, 4e-3), jnp.array([0.05, -0.02]), jnp.asarray(0.1))
    carried, still = _moving_vehicle(model, w, q), _moving_vehicle(model, jnp.zeros(3), q)
    air_c = air_motion(carried[:4], body_wind(lambda tt, p: tuple(w), 0.0, carried[:4]))
    forces_c = _leaves(pitch_and_wrench(model, 0.013, PITCH, ACT, air_c))
    forces_s = _leaves(pitch_and_wrench(model, 0.013, PITCH, ACT, air_motion(still[:4], None)))
    np.testing.assert_allclose(forces_c, forces_s, rtol=FORMULA, atol=1e-13)  # measured equal to the bit
    for i in range(5):
        t = i * 2e-3
        carried = multirate_step(model, t, carried, 2e-3, 10, cmd, wind=lambda tt, p: tuple(w))
        still = multirate_step(model, t, still, 2e-3, 10, cmd)
    for a, b in ((carried.left, still.left), (carried.right, still.right), (carried.rates, still.rates),
                 (carried.attitude, still.attitude)):
        np.testing.assert_allclose(np.array(a, float), np.array(b, float), rtol=1e-8, atol=1e-10)
    rot_c, rot_s = rotation_matrix(jnp.stack(carried.attitude)), rotation_matrix(jnp.stack(still.attitude))
    np.testing.assert_allclose(rot_c @ jnp.stack(carried.velocity) - rot_s @ jnp.stack(still.velocity), w, atol=1e-9)


def test_passive_damping_emerges_and_matches_the_counter_force_estimate(physical):
    from wingbeat.analysis.stability import counter_force_estimate, derivatives

    d = derivatives(physical)
    assert d.force_velocity[0, 0] < 0 and d.force_velocity[1, 1] < 0     # dF_x/du, dF_y/dv
    assert d.moment_rate[2, 2] < 0 and d.moment_rate[0, 0] < 0            # dM_z/dr, dM_x/dp
    estimate = counter_force_estimate(physical)
    assert d.force_velocity[0, 0] == pytest.approx(estimate["dFx_du"], rel=0.15)
    assert d.force_velocity[1, 1] == pytest.approx(estimate["dFy_dv"], rel=0.15)
    assert d.moment_rate[0, 0] == pytest.approx(estimate["dMx_dp"], rel=0.15)
    # the couplings, each block where it belongs: central differences of the mean wrench in u and in q
    import jax

    from wingbeat.analysis.stability import mean_wrench

    e_v, e_w = 1e-4, 1e-3
    points = jnp.array([[e_v, 0, 0, 0, 0, 0], [-e_v, 0, 0, 0, 0, 0], [0, 0, 0, 0, e_w, 0], [0, 0, 0, 0, -e_w, 0]])
    force, moment = (np.asarray(a) for a in
                     jax.jit(jax.vmap(lambda x: mean_wrench(physical, x[:3], x[3:])))(points))
    by_u = (force[0] - force[1]) / (2 * e_v), (moment[0] - moment[1]) / (2 * e_v)
    by_q = (force[2] - force[3]) / (2 * e_w), (moment[2] - moment[3]) / (2 * e_w)
    for got, fd in ((d.force_velocity[:, 0], by_u[0]), (d.moment_velocity[:, 0], by_u[1]),
                    (d.force_rate[:, 1], by_q[0]), (d.moment_rate[:, 1], by_q[1])):
        np.testing.assert_allclose(got, fd, rtol=0, atol=1e-3 * np.abs(fd).max())  # smooth in v, omega: error ~ e^2


def test_physical_inertia_is_a_rigid_bodys_and_the_stated_geometrys():
    b = load_params("wingbeat-physical").body
    jxx, jyy, jzz = b.inertia_diagonal
    assert jxx <= jyy + jzz and jyy <= jzz + jxx and jzz <= jxx + jyy
    # the same geometry by brute force: a cylinder of point masses and two point-mass wings
    n = 60
    x = (np.arange(n) + 0.5) / n * b.length - b.length / 2
    r = b.W_body / 2
    yy, zz = np.meshgrid(np.linspace(-r, r, 81), np.linspace(-r, r, 81))
    inside = yy**2 + zz**2 <= r * r
    pts = np.array([(xi, y, z) for xi in x for y, z in zip(yy[inside], zz[inside])])
    m_body = b.m_body - 2 * b.wing_mass
    masses = np.r_[np.full(len(pts), m_body / len(pts)), b.wing_mass, b.wing_mass]
    pts = np.r_[pts, [(b.U_0, b.R_0, b.H_0), (b.U_0, -b.R_0, b.H_0)]]
    pts = pts - (masses[:, None] * pts).sum(axis=0) / masses.sum()
    tensor = sum(m * (p @ p * np.eye(3) - np.outer(p, p)) for m, p in zip(masses, pts))
    np.testing.assert_allclose(np.diag(tensor), (jxx, jyy, jzz), rtol=0.02)
    assert abs(tensor[0, 2]) < 0.02 * jxx  # the product of inertia Eq 36 drops


@pytest.mark.parametrize("vectorised", [False, True])
def test_gust_peak_and_timing_are_exact(vectorised, monkeypatch):
    """Both cosines: the C library's (the suite's), and trig's (where LLVM optimises, as users run)."""
    from wingbeat.physics import wind

    monkeypatch.setattr(wind, "optimising", lambda: vectorised)
    field = wind_field(gust_peak=(1.2, -0.4, 0.2), gust_start=1.0, gust_length=0.4, duration=3.0)
    at = lambda t: np.array(wind_at(field, t, (0.0, 0.0, 0.0)), float)  # noqa: E731
    # cos at pi and pi / 2, to an ulp or two of another libm (measured exact and 1.4e-15)
    np.testing.assert_allclose(at(1.2), (1.2, -0.4, 0.2), rtol=FORMULA)
    np.testing.assert_allclose(at(1.1), 0.5 * np.array((1.2, -0.4, 0.2)), rtol=FORMULA)
    assert not at(0.999).any() and not at(1.0).any() and not at(1.4001).any()  # exact zeros outside the gust


def test_dryden_turbulence_has_its_intensity_and_correlation_time():
    sigma, scale, speed, dt = 0.5, 2.0, 1.0, 0.02
    u = dryden_series(sigma, scale, speed, dt, 1_000_000, np.random.default_rng(7))
    np.testing.assert_allclose(u.std(axis=0), sigma, rtol=0.1)
    lon = u[:, 0] - u[:, 0].mean()
    lags = np.arange(0, 2 * round(scale / speed / dt))
    acf = np.array([np.mean(lon[: len(lon) - lags[-1]] * lon[k: len(lon) - lags[-1] + k]) for k in lags]) / lon.var()
    correlation_time = lags[np.argmax(acf < math.exp(-1))] * dt  # exp(-V tau / L) falls to 1/e at L / V
    assert correlation_time == pytest.approx(scale / speed, rel=0.1)


def test_the_same_seed_gives_the_same_wind():
    a, b, c = (wind_field(sigma=0.3, duration=2.0, seed=s) for s in (4, 4, 5))
    np.testing.assert_array_equal(a.turbulence, b.turbulence)  # one program, the same seed: to the bit
    assert np.abs(a.turbulence - c.turbulence).max() > 0.01


def test_sense_delays_by_a_fraction_of_a_tick_linearly(params):
    plant = Plant(None, None, 0.01, 0.5, 1, 2).with_sensors(0.025)
    assert (plant.latency_ticks, plant.latency_fraction) == (2, pytest.approx(0.5))
    readings = [np.full(6, float(k)) for k in range(4)]  # the true reading at tick k is k
    history = SensorState(np.tile(readings[0], (plant.latency_ticks + 2, 1)), readings[0])
    body = lambda k: VehicleState(BodyState(jnp.full(3, float(k)), None, jnp.array([1.0, 0, 0, 0]), None),  # noqa: E731
                                  None, None, None, None, None)
    for k in range(4):
        history, m = sense(plant, history, body(k), jnp.zeros(6), k)
    assert float(m.position[0]) == pytest.approx(3 - 2.5)  # tick 3, seen 2.5 ticks late


def test_latency_bias_and_sample_hold_in_a_flight(params):
    setup = F.setup(params)
    sc = S.make_scenario(name="perturbation", duration_s=1.3, latency_s=0.03, sensor_rate_hz=25.0,
                         bias_pos_mm=(1.0, -2.0, 3.0), bias_ang_deg=(0.5, 0.0, -0.5))
    rec, _ = S.fly(setup, sc)
    k = np.arange(len(rec.position))
    sample = k - k % 4                   # 25 Hz of a 100 Hz loop: a new sample every 4th tick, held
    seen = np.maximum(sample - 3, 0)     # 30 ms late; before the start, the hover it started from
    bias = np.r_[np.array([1.0, -2.0, 3.0]) * 1e-3]
    # a delayed copy plus the bias, one addition as here (measured equal to the bit)
    np.testing.assert_allclose(rec.measured_position, rec.position[seen] + bias, atol=1e-12)
    np.testing.assert_allclose(rec.measured_angles[:, [0, 2]], rec.angles[seen][:, [0, 2]] + np.radians([0.5, -0.5]),
                               atol=1e-12)
    assert np.abs(np.diff(rec.measured_position[100:], axis=0)).max() > 1e-5  # it does see the blow


def test_batched_windy_flights_equal_single_flights(params):
    setup = F.setup(params)
    scs = [S.make_scenario(name="perturbation", duration_s=1.0, gust_m_s=(0.5, 0.2, 0.0), gust_start_s=0.2,
                           gust_length_s=0.4, seed=1),
           S.make_scenario(name="perturbation", duration_s=1.0, turbulence_m_s=0.4, seed=2),
           S.make_scenario(name="perturbation", duration_s=1.0, seed=3)]
    batch = S.fly_batch(setup, scs)
    for i, sc in enumerate(scs[:2]):
        single, _ = S.fly(setup, sc)
        # two programs (vmapped, paired wings): measured 7e-17 m apart
        np.testing.assert_allclose(batch.position[i], single.position, rtol=0, atol=FLIGHT_M)
    assert np.linalg.norm(batch.wind[0], axis=-1).max() == pytest.approx(math.hypot(0.5, 0.2), rel=1e-3)
    # drag acts on the airspeed: the gust pushes the vehicle downwind
    downwind = batch.position[0, 40:, 0].mean() - batch.position[2, 40:, 0].mean()  # the wing beat's shaking averages out
    assert downwind > 5e-4, downwind


@pytest.mark.parametrize("args, field", [
    (["--turbulence", "-1"], "--turbulence"),
    (["--gust", "1,0,0", "--gust-start", "2", "--gust-length", "2"], "gust"),
    (["--wind", "nan,0,0"], "--wind"),
    (["--latency", "2"], "--latency"),
    (["--latency", "-0.01"], "--latency"),
])
def test_bad_wind_or_sensor_input_is_one_line_and_exit_2(tmp_path, capsys, args, field):
    from wingbeat.cli import main

    assert main(["fly", "target-seek", "--out", str(tmp_path), "--duration", "3", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err and "Traceback" not in err


def test_config_sections_set_the_wind_and_sensors(tmp_path):
    from wingbeat.sim.scenario_config import flight_fields

    import tomllib

    data = tomllib.loads('[wind]\nsteady_m_s = [0.5, 0, 0]\n[sensors]\nlatency_s = 0.02\nrate_hz = 50\n')
    assert flight_fields(data) == {"wind_m_s": (0.5, 0, 0), "latency_s": 0.02, "sensor_rate_hz": 50}
    from wingbeat.errors import InputError

    with pytest.raises(InputError, match=r"\[wind\] speed"):
        flight_fields({"wind": {"speed": 1}})
