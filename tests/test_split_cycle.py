"""Issue 14: split-cycle stroke waveforms, the split-cycle vehicle and controller, actuator power."""

import math

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad

from wingbeat.analysis import power as PW
from wingbeat.sim import scenarios as S
from wingbeat.api import flight_setup
from wingbeat.cli import main
from wingbeat.params import load_params
from wingbeat.physics.planform import Planform
from wingbeat.control.split_cycle import split_cycle_controller
from wingbeat.physics.wing import cycle_average, periodic_state, stroke, stroke_acceleration, wing_model

from tolerances import FORMULA

PARAMS = load_params()
MODEL = wing_model(PARAMS)
PERIOD = 2 * math.pi / MODEL.omega
STEPS = 200


# --------------------------------------------------------------------------- the waveform
def test_split_one_half_is_the_sinusoid_to_the_last_bit():
    t = jnp.linspace(0.0, 3 * PERIOD, 3001)
    phi, phi_dot = stroke(MODEL, t, 0.1)
    # the same operations, one at a time and in the same order (split_phase gives theta_w = theta exactly):
    # equal to the bit on any CPU
    assert jnp.all(phi == MODEL.phi_0 * jnp.cos(MODEL.omega * t) + 0.1)
    assert jnp.all(phi_dot == -MODEL.phi_0 * MODEL.omega * jnp.sin(MODEL.omega * t))


@pytest.mark.parametrize("split", [0.25, 0.4, 0.6, 0.75])
def test_any_split_keeps_the_period_and_reverses_smoothly(split):
    model = MODEL._replace(split=split)
    t = jnp.linspace(0.0, PERIOD, 2001)
    phi, phi_dot = stroke(model, t)
    later, later_dot = stroke(model, t + 2 * PERIOD)
    assert np.allclose(phi, later, atol=1e-12) and np.allclose(phi_dot, later_dot, atol=1e-9)
    # the reversals: +amplitude at 0, -amplitude after the downstroke's split * period, phi' = 0 at both
    for when, extreme in ((0.0, model.phi_0), (split * PERIOD, -model.phi_0), (PERIOD, model.phi_0)):
        angle, rate = stroke(model, jnp.asarray(when))
        assert abs(angle - extreme) < FORMULA and abs(rate) < 1e-9  # angle: a cosine at its extreme, ~1e-16 rad
    # continuous, with phi' its derivative (central differences, away from the kinks of phi'')
    eps = 1e-7
    for when in np.linspace(0.01, 0.99, 23) * PERIOD:
        numeric = (stroke(model, when + eps)[0] - stroke(model, when - eps)[0]) / (2 * eps)
        assert abs(numeric - stroke(model, when)[1]) < 1e-6 * model.phi_0 * model.omega
    # the downstroke (phi falling) lasts split * period
    falling = np.asarray(phi_dot) < 0
    assert abs(falling.mean() - split) < 2e-3


def _means(split, k_rot=3.7e-3, psi_0=0.0, tol=1e-9):
    st = periodic_state(MODEL._replace(split=split), k_rot, psi_0, steps=STEPS, max_cycles=300, tol=tol)
    return float(st.mean_lift), float(st.mean_thrust)


def test_mirrored_split_flips_thrust_and_keeps_lift():
    lift, thrust = _means(0.4)
    lift_m, thrust_m = _means(0.6)
    assert abs(thrust) > 0.1 * PARAMS.weight  # a 0.1 split change thrusts strongly
    # periodic solves at tol=1e-9: measured 2e-12 and 6e-14 apart, far below the solve's own tolerance
    assert abs(thrust + thrust_m) < 1e-9 * abs(thrust) and abs(lift - lift_m) < 1e-9 * lift
    assert thrust > 0  # a faster downstroke (the backward sweep) thrusts forwards


def test_symmetric_split_gives_no_mean_thrust():
    lift, thrust = _means(0.5)
    # not round-off: what the periodic solve leaves at its tol=1e-9 (it stops at a residual of 2.7e-11 rad)
    # is 3.9e-13 of the weight, 9e-17 solved to the last bit.  1e-10 is 250 times the solve's leftover and a
    # billionth of the thrust a 0.1 change of split makes (test_mirrored_split_flips_thrust_and_keeps_lift)
    assert lift > 0.4 * PARAMS.weight and abs(thrust) < 1e-10 * PARAMS.weight


def test_set_split_cycle_makes_thrust_at_zero_set_point(capsys):
    assert main(["forces", "--k-rot", "3.7e-3", "--psi0", "0", "--json", "--set", "stroke.split_cycle=0.55"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["mean_thrust_per_weight"] < -0.1  # the slower downstroke thrusts backwards


def test_split_is_differentiable_in_the_periodic_state():
    import jax

    def thrust(split):
        return cycle_average(MODEL._replace(split=split), 3.7e-3, 0.0, steps=STEPS).thrust

    split = 0.4537  # no RK4 stage on a reversal, where the discrete map has a kink in the split
    slope = jax.grad(thrust)(split)
    numeric = (_means(split + 1e-6, tol=1e-14)[1] - _means(split - 1e-6, tol=1e-14)[1]) / 2e-6
    assert slope < 0 and abs(slope - numeric) < 1e-5 * abs(numeric)


def test_configured_per_wing_strokes_reach_the_vehicle():
    """A larger left stroke rolls the vehicle right-wing-down (positive roll), its mirror the other way,
    open loop from the default trim; the common split moves it along x (Eq 34)."""
    from wingbeat.sim import trim as F

    hover = flight_setup(PARAMS)
    command = F.hover_command(hover)

    def rates(**stroke):
        p = load_params(overrides={f"stroke.{k}": v for k, v in stroke.items()})
        s = F.setup(p, trimmed=False)
        assert s.vehicle.strokes is not None
        _, samples = F.open_loop(s, hover.trim.state, command, cycles=2)
        return samples.rates[-1], samples.velocity[-1]

    (roll_left, *_), _ = rates(amplitude_offset_deg=3.0)
    (roll_right, *_), _ = rates(amplitude_offset_deg=-3.0)
    assert roll_left > 0.05 and abs(roll_left + roll_right) < 1e-6 * roll_left
    _, (forwards, *_) = rates(split_cycle=0.47)  # a faster downstroke thrusts forwards
    _, (sinusoid, *_) = rates(split_cycle=0.5, amplitude_offset_deg=1e-9)  # the same phase of the 25 Hz shaking
    assert forwards - sinusoid > 0.05


def test_stroke_rate_includes_the_changing_shape():
    """phi' of a wing whose amplitude, split and bias are moving through their lags is d phi / dt."""
    from wingbeat.physics.vehicle import Command, Wing, lagged, vehicle_model, wing_strokes

    vm = vehicle_model(PARAMS)
    sides = (Wing(0.1, 2.0, 4e-3, 0.0, 1.0, 0.5), Wing(-0.1, 1.0, 4e-3, 0.0, 1.1, 0.45))
    cmd = Command(jnp.full(2, 4e-3), jnp.zeros(2), 0.2, jnp.array([1.2, 0.9]), jnp.array([0.42, 0.55]))
    t0, eps = 0.0137, 1e-7

    def phi(sigma):
        return jnp.stack([p[0] for p in wing_strokes(vm, t0 + sigma, lagged(vm, sides, 0.05, cmd, sigma))])

    for sigma in (0.0, 0.003, 0.007):
        rate = jnp.stack([p[1] for p in wing_strokes(vm, t0 + sigma, lagged(vm, sides, 0.05, cmd, sigma))])
        numeric = (phi(sigma + eps) - phi(sigma - eps)) / (2 * eps)
        assert np.allclose(rate, numeric, rtol=1e-6, atol=1e-5)


def test_stroke_shape_lags_are_first_order_step_responses():
    from wingbeat.sim import trim as F

    s = flight_setup(PARAMS, "split-cycle")
    cmd = F.hover_command(s)._replace(amplitude=jnp.array([1.2, 0.9]), split=jnp.array([0.45, 0.55]))
    end, _ = F.open_loop(s, s.trim.state, cmd, 1)
    decay = math.exp(-PARAMS.split_cycle.crossover / PARAMS.stroke.frequency_hz)
    np.testing.assert_allclose(end.amplitude, [1.2, 0.9] + (s.trim.amplitude - np.array([1.2, 0.9])) * decay, rtol=1e-9)
    np.testing.assert_allclose(end.split, [0.45, 0.55] + (s.trim.split - np.array([0.45, 0.55])) * decay, rtol=1e-9)


# --------------------------------------------------------------------------- power
def test_stroke_power_matches_an_independent_blade_element_quadrature():
    """Pitch held fixed, sinusoidal stroke: the mean of -M_aero phi' against a double quadrature over
    the span and the cycle of each strip's horizontal force times its radius times phi' (Eqs 16-19)."""
    psi = 0.3
    arms = PW.stroke_arms(PARAMS)
    t = jnp.linspace(0.0, PERIOD, 4000, endpoint=False)
    from wingbeat.physics.aero import wing_forces

    _, phi_dot = stroke(MODEL, t)
    f = wing_forces(MODEL, jnp.full_like(t, psi), jnp.zeros_like(t), phi_dot)
    _, aero, _ = PW.stroke_power(MODEL, arms, psi, 0.0, phi_dot, stroke_acceleration(MODEL, t), f.thrust)
    ours = float(jnp.mean(aero))

    planform, R, a = Planform.from_wing(PARAMS.wing), PARAMS.wing.R_W, PARAMS.aero
    sin_a, cos_a = abs(math.cos(psi)), abs(math.sin(psi))
    c_n = a.C_N_max * sin_a
    cos2a = cos_a**2 - sin_a**2
    c_t = a.C_T_max * cos2a**2 if sin_a <= math.sin(math.radians(a.C_T_cutoff_deg)) else 0.0
    rho = PARAMS.environment.rho

    def strip_power(r, time):  # r in m; the strip's horizontal force opposes its motion
        rate = -MODEL.phi_0 * MODEL.omega * math.sin(MODEL.omega * time)
        u = r * rate
        q = 0.5 * rho * planform.chord(r / R) * R * u * abs(u)
        f_s = -c_n * q * math.copysign(1, math.cos(psi)) * math.cos(psi) - c_t * q * math.copysign(1, math.sin(psi)) * math.sin(psi)
        return -f_s * r * rate

    span = lambda time: quad(strip_power, 0.0, R, args=(time,), epsabs=0, epsrel=1e-12, limit=200)[0]  # noqa: E731
    theirs = quad(span, 0.0, PERIOD, epsabs=0, epsrel=1e-10, limit=200)[0] / PERIOD
    assert ours > 0 and abs(ours - theirs) < 1e-6 * theirs


@pytest.mark.parametrize("split", [0.5, 0.35])
def test_inertial_stroke_power_averages_to_zero(split):
    still = MODEL._replace(split=split, K_trs=0.0, K_rot=0.0)  # aerodynamics off
    arms = PW.stroke_arms(PARAMS)
    t = jnp.linspace(0.0, PERIOD, 20000, endpoint=False)
    _, phi_dot = stroke(still, t)
    total, aero, inertial = PW.stroke_power(still, arms, 0.0, 0.0, phi_dot, stroke_acceleration(still, t), 0.0)
    assert jnp.all(aero == 0.0) and jnp.allclose(total, inertial)  # K_trs = K_rot = 0: exact zeros
    assert abs(float(jnp.mean(inertial))) < 1e-7 * float(jnp.mean(jnp.abs(inertial)))


def test_periodic_cycle_power_is_the_aerodynamic_power():
    """Over a periodic cycle (split 0.4, pitching freely) the inertial part cancels: the mean stroke
    power is the mean aerodynamic power, and it is positive: the wing is driven, not driving."""
    model = MODEL._replace(split=0.4)
    st = periodic_state(model, 3.7e-3, 0.0, steps=STEPS)
    cp = PW.cycle_power(model, PW.stroke_arms(PARAMS), 3.7e-3, 0.0, st.state, STEPS)
    assert abs(float(jnp.mean(cp.inertial))) < 1e-9 * float(jnp.mean(jnp.abs(cp.inertial)))
    # power = aero + inertial: 1e-12 W is FORMULA of the 0.87 W (measured 1e-16 W)
    assert float(jnp.mean(cp.aero)) > 0 and abs(float(jnp.mean(cp.power) - jnp.mean(cp.aero))) < 1e-12


def test_the_stroke_maps_power_columns_are_the_cycles_mean_positive_mean_and_peak():
    """wingbeat.analysis.forcemap.stroke_map's power columns against the periodic cycle's power series,
    reduced here: the mean, the mean of its positive part (no regeneration) and its peak.  Near each
    reversal the decelerating stroke's inertia gives power back, so the positive mean exceeds the mean."""
    from wingbeat.analysis.forcemap import stroke_map
    from wingbeat.physics.wing import stable_steps

    k = 4.12e-3
    ds = stroke_map(PARAMS, [0.5], [60.0], k, progress=False)  # one point: the default wing's own stroke
    steps = stable_steps(MODEL, k, PARAMS.numerics.steps_per_cycle)
    st = periodic_state(MODEL, k, 0.0, steps=steps)
    power = np.asarray(PW.cycle_power(MODEL, PW.stroke_arms(PARAMS), k, 0.0, st.state, steps).power) / PARAMS.weight
    assert power.min() < 0 < power.max()
    expected = {"mean": power.mean(), "positive": np.maximum(power, 0.0).mean(), "peak": power.max()}
    for name, value in expected.items():
        got = float(ds[f"{name}_stroke_power_per_weight"].values[0, 0])
        assert math.isclose(got, value, rel_tol=1e-9), (name, got, value)  # the same cycle, two programs
    assert expected["positive"] > expected["mean"] * (1 + 1e-6)


def test_muscle_power_is_spring_force_times_input_rate():
    """Holding a joint costs no mechanical power; stiffening it works against both springs (Eqs 1-14)."""
    j = PARAMS.joint
    held = PW.muscle_power(j, 3.7e-3, 0.1, 0.0, 0.0, 0.2)
    assert held[0] == 0.0 and held[1] == 0.0  # no input rate: exact zeros
    p1, p2 = PW.muscle_power(j, 3.7e-3, 0.0, 1e-2, 0.0, 0.0)
    from wingbeat.physics.joint import activations_for, spring_force

    x_c, _ = activations_for(j, 3.7e-3, 0.0)
    expected = spring_force(j, x_c) * 1e-2 / (2 * j.pulley_radius**2 * j.A)
    assert abs(p1 - expected) < FORMULA * expected and abs(p2 - expected) < FORMULA * expected


# --------------------------------------------------------------------------- the split-cycle vehicle
@pytest.fixture(scope="module")
def sc_flights():
    """Hover-takeoff, the (1, 1, 1) target seek and the Section 7.5 blow, split-cycle controller."""
    s = flight_setup(PARAMS, "split-cycle")
    scs = [S.make_scenario(name="hover-takeoff"), S.make_scenario(name="target-seek"), S.make_scenario(name="perturbation")]
    batch = S.fly_batch(s, scs, split=False, controller=split_cycle_controller(PARAMS))
    return s, [(sc, batch.at(i), S.summarize(s, sc, batch.at(i), 0.0)) for i, sc in enumerate(scs)]


def test_split_cycle_trim_hovers_on_its_stroke_shape(sc_flights):
    s, _ = sc_flights
    assert s.scheme == "split-cycle" and s.trim.residual < 1e-9
    assert abs(math.degrees(s.trim.amplitude) - 60.0) < 0.1 and abs(s.trim.split - 0.5) < 0.01  # the TI trim's stroke
    assert s.trim.k_rot == PARAMS.split_cycle.k_rot and s.trim.psi_0 == 0.0  # the preset's values, passed through


def test_split_cycle_flies_to_the_paper_controllers_limits(sc_flights):
    """test_flight's acceptance limits of the paper's controller (its measured value + 0.25 s, or x 1.5),
    met by the split-cycle controller."""
    s, ((_, takeoff, sum_t), (_, seek, sum_s), (_, blow, sum_b)) = sc_flights
    t = np.arange(len(takeoff.crash)) * s.controller.dt
    tick = 1e-9  # times are whole ticks: 253 x 0.01 s is 2.5300000000000002
    assert np.abs(takeoff.position[t >= 4.0, 2] - 1.0).max() < 0.01 and sum_t["arrival_time_s"] <= 2.28 + 0.25 + tick
    assert sum_s["arrival_time_s"] <= 4.16 + 0.25 + tick and sum_s["final_error_m"] < 0.0112 * 1.5
    assert np.linalg.norm(blow.position[t >= 5.0], axis=1).max() < 0.05 and sum_b["arrival_time_s"] <= 4.12 + 0.25 + tick
    assert not any(x["crashed"] for x in (sum_t, sum_s, sum_b))
    # it steers with the stroke alone: joints passive and fixed, the shapes changed
    # a lag already at its target stays there exactly: target + (x - target) * decay, x - target = 0
    assert np.all(seek.k_rot == PARAMS.split_cycle.k_rot) and np.all(seek.psi_0 == 0.0)
    assert np.ptp(seek.amplitude[:, 0] - seek.amplitude[:, 1]) > 0.01 and np.ptp(seek.split.mean(axis=1)) > 1e-3


def test_power_samples_are_the_flights_own(sc_flights):
    """Re-integrating each tick from its record lands on the next tick's recorded pitch."""
    s, flights = sc_flights
    _, seek, _ = flights[1]
    samples = PW.flight_samples(s, PARAMS, seek)
    assert np.abs(samples.end_psi[:-1] - seek.psi[1:]).max() < 1e-9
    assert samples.stroke_power.shape == (len(seek.crash), s.steps_per_tick * s.substeps, 2)
    assert np.all(samples.muscles == 0.0)  # passive joints: no muscle work (exact zeros)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("args, field", [
    (["forces", "--k-rot", "3.7e-3", "--psi0", "0", "--set", "stroke.split_cycle=0.85"], "split_cycle"),
    (["forces", "--k-rot", "3.7e-3", "--psi0", "0", "--set", "stroke.split_cycle=abc"], "split_cycle"),
    (["forces", "--k-rot", "3.7e-3", "--psi0", "0", "--set", "stroke.amplitude_offset_deg=40"], "amplitude"),
    (["forcemap", "--split-cycle", "0.1:0.5:3", "--amplitude-deg", "30:60:2", "--out", "x.nc"], "--split-cycle"),
    (["forcemap", "--split-cycle", "0.3:0.7:3", "--amplitude-deg", "30:95:2", "--out", "x.nc"], "--amplitude-deg"),
    (["forcemap", "--split-cycle", "0.3:0.7:3", "--amplitude-deg", "0:60:2", "--out", "x.nc"], "--amplitude-deg"),
    (["forcemap", "--split-cycle", "0.3:0.7:3", "--out", "x.nc"], "--amplitude-deg"),
    (["forcemap", "--split-cycle", "0.3:0.7:3", "--amplitude-deg", "30:60:2", "--log-k", "--out", "x.nc"], "--log-k"),
    (["fly", "hover-takeoff", "--controller", "split-cycle", "--set", "stroke.split_cycle=0.45", "--out", "flight"],
     "stroke.split_cycle"),
])
def test_bad_stroke_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, field):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err and "Traceback" not in err
    assert not (tmp_path / "x.nc").exists()


def test_flight_title_names_the_controller_and_the_stroke():
    from wingbeat.figures.plots import flight_title
    from wingbeat.sim.scenario_config import make_scenario

    seek = make_scenario(name="target-seek").model_dump(mode="json")
    stroke = PARAMS.stroke.model_dump()
    assert flight_title(seek, "mahjoubi2012", stroke).endswith("(as Figs 15-16)")
    sc = flight_title(seek, "split-cycle", stroke)
    assert "controller split-cycle" in sc and "(as" not in sc
    shaped = flight_title(seek, "mahjoubi2012", {**stroke, "split_cycle": 0.55})
    assert "stroke split 0.55" in shaped and "(as" not in shaped
