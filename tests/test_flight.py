"""Closed-loop flights (Section 7): the experiments' acceptance numbers, numerics and the CLI."""

import json

import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr
from scipy.stats import binomtest

from wingbeat.sim import trim as F
from wingbeat.sim import plant as P
from wingbeat.sim import scenarios as S
from wingbeat.physics.body import BodyState
from wingbeat.cli import main
from wingbeat.params import load_params, with_overrides
from wingbeat.physics.vehicle import Command, VehicleState

from tolerances import FLIGHT_M

# Acceptance limits are what the model reaches now plus a stated margin: times + 0.25 s (about 6 % of the
# paper's 4 s), small distances and angles x 1.5.  The measured values are in the comments; the exact
# numbers are pinned separately (test_pin_*), so a change that moves them is seen even within the margin.
TIME_MARGIN_S = 0.25
SIZE_MARGIN = 1.5


@pytest.fixture(scope="module")
def setup():
    return F.setup(load_params())


def _fly(setup, **fields):
    sc = S.make_scenario(**fields)
    rec, wall = S.fly(setup, sc)
    return sc, rec, S.summarize(setup, sc, rec, wall)


@pytest.fixture(scope="module")
def takeoff(setup):
    return _fly(setup, name="hover-takeoff")


@pytest.fixture(scope="module")
def pitch_tracking(setup):
    return _fly(setup, name="pitch-tracking")


def test_hover_takeoff_climbs_one_metre_and_holds(setup, takeoff):
    sc, rec, summary = takeoff
    t = S.times(setup, sc)
    late = t >= 4.0
    assert np.abs(rec.position[late, 2] - 1.0).max() < 0.01
    assert summary["late_max_horizontal_drift_m"] < 0.0031 * SIZE_MARGIN  # measured 3.1 mm
    assert summary["max_abs_roll_deg"] < 0.1 and summary["max_abs_pitch_deg"] < 0.59 * SIZE_MARGIN  # 0, 0.59 deg
    assert summary["altitude_settled_s"] <= 3.29 + TIME_MARGIN_S  # measured 3.29 s
    assert not summary["crashed"] and summary["arrival_time_s"] <= 2.28 + TIME_MARGIN_S
    # the climb: the P speed law (Section 6.2) holds a steady 0.81 m/s against V_V = 1 m/s (drag and the
    # P law's steady error); stroke means over 1.4-2.2 s, away from the start and the 10 cm slow-down
    vz = _stroke_means(rec.velocity[140:220, 2])
    assert np.all(np.abs(vz - 0.807) < 0.02) and np.all(vz < setup.controller.V_V)


def test_pitch_tracking_follows_the_references_in_place(pitch_tracking):
    _, rec, summary = pitch_tracking
    assert summary["pitch_rms_error_deg"] < 0.66 * SIZE_MARGIN   # measured 0.66 deg
    assert summary["max_position_error_m"] < 0.014 * SIZE_MARGIN  # measured 1.4 cm


# Section 7.4's claim as a statistical one: the share of seeded 2 mm / 1 deg target seeks that arrive is
# above SECTION_7_4_FLOOR with 95 % confidence (the Wilson interval's lower end).  At the measured rate
# (0.8: 32 of the first 40 seeds), NOISE_SEEDS = 65 is the fewest flights for which that lower end clears
# 0.6 with at least 95 % probability (binomial; 40 seeds would give 73 %).  They ride in the section7
# batch: one compiled program for all, and 69 flights of 6 s run in well under a second.
SECTION_7_4_FLOOR = 0.6
NOISE_SEEDS = 65


@pytest.fixture(scope="module")
def section7(setup):
    """The 6 s target-seek (clean, mirrored, noisy) and perturbation flights, then NOISE_SEEDS noisy
    target seeks (seeds 0, 1, ...), in one vmapped batch."""
    scs = [S.make_scenario(name="target-seek"), S.make_scenario(name="target-seek", target_m=(1.0, -1.0, 1.0)),
           S.make_scenario(name="target-seek", noise_pos_mm=2.0, noise_ang_deg=1.0, seed=0),
           S.make_scenario(name="perturbation")]
    scs += [S.make_scenario(name="target-seek", noise_pos_mm=2.0, noise_ang_deg=1.0, seed=seed)
            for seed in range(NOISE_SEEDS)]
    batch = S.fly_batch(setup, scs, split=False)
    recs = [batch.at(i) for i in range(len(scs))]
    return [(rec, S.summarize(setup, sc, rec, 0.0)) for sc, rec in zip(scs, recs)]


def test_target_seek_reorients_and_arrives_as_in_section_7_3(section7):
    _, summary = section7[0]
    assert summary["reorient_time_s"] <= 2.53 + TIME_MARGIN_S  # paper: 2.4 s; measured 2.53 s
    assert summary["arrival_time_s"] <= 4.16 + TIME_MARGIN_S   # paper: 4 s; measured 4.16 s
    assert summary["final_error_m"] < 0.0112 * SIZE_MARGIN      # measured 1.1 cm
    assert summary["max_abs_roll_deg"] < 0.32 * SIZE_MARGIN     # measured 0.32 deg
    assert not summary["crashed"]


def _stroke_means(x):
    """Means over each stroke cycle (4 control ticks): the 25 Hz shaking removed."""
    return x[: len(x) // 4 * 4].reshape(-1, 4, *x.shape[1:]).mean(axis=1)


def test_target_seek_cruises_and_brakes_within_10_cm(section7):
    rec, _ = section7[0]
    error = _stroke_means(np.linalg.norm(rec.position[:, :2] - 1.0, axis=1))
    speed = np.linalg.norm(_stroke_means(rec.velocity[:, :2]), axis=1)
    cruise = (error > 0.2) & (np.arange(len(error)) >= 3.0 * 25)  # after the turn, before the slow-down
    # P speed law (Section 6.3): a steady cruise below V_H = 1 m/s (measured 0.69-0.76 m/s)
    assert cruise.sum() >= 5 and np.all((speed[cruise] > 0.65) & (speed[cruise] < 0.8))
    # "decreased within 10 cm": the reference V error / 0.1 m falls below the cruise speed only at 7 cm,
    # so the controller brakes (psi_0 > 0) late: the vehicle passes 1.2 cm from the target at 0.6 m/s,
    # overshoots by 4.2 cm (inside the 5 cm arrival radius) and stops 0.16 s after its closest pass
    command = np.degrees(_stroke_means(rec.command_psi_0.mean(axis=1)))
    first = np.flatnonzero(error < 0.1)[0]
    closest = first + int(np.argmax(np.diff(error[first:]) > 0))  # the first pass: where the error turns
    assert error[closest] < 0.02 and command[first:closest + 1].max() > 5.0  # braking before the target
    assert error[closest:closest + 10].max() < 0.05  # measured overshoot 4.2 cm
    assert speed[closest:closest + 5].min() < 0.05   # stopped within 0.2 s (measured 0.16 s, 0.03 m/s)


def test_mirrored_target_mirrors_the_flight(section7):
    (left, _), (right, _) = section7[0], section7[1]
    flip = np.array([1.0, -1.0, 1.0])
    np.testing.assert_allclose(right.position, left.position * flip, rtol=0, atol=1e-9)
    np.testing.assert_allclose(right.angles, left.angles * np.array([-1.0, 1.0, -1.0]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(right.psi_0, left.psi_0[:, ::-1], rtol=0, atol=1e-9)  # the wings swap roles


def test_section_7_4_noise_success_rate_is_above_the_floor_with_95_percent_confidence(section7):
    """Section 7.4, 2 mm / 1 deg of noise: the share of NOISE_SEEDS seeded 6 s target seeks that arrive, not one seed."""
    arrived = [s["arrival_time_s"] is not None and not s["crashed"] for _, s in section7[4:]]
    assert len(arrived) == NOISE_SEEDS
    lower = binomtest(sum(arrived), len(arrived)).proportion_ci(confidence_level=0.95, method="wilson").low
    assert lower >= SECTION_7_4_FLOOR, (sum(arrived), lower)


def test_roll_attenuation_of_eq_38_reduces_roll_in_closed_loop(setup, section7):
    """The same Section 7.5 blow with controller.eta = 0 leaves a larger roll and does not recover."""
    rec, summary = section7[3]
    plain = setup._replace(controller=setup.controller._replace(eta=0.0))
    sc = S.make_scenario(name="perturbation")
    off, _ = S.fly(plain, sc)
    t = S.times(setup, sc)
    after = t >= 2.0
    with_eta, without = (np.degrees(np.abs(r.angles[after, 0])).mean() for r in (rec, off))
    assert without > 3 * with_eta  # measured 0.73 against 0.14 deg
    assert summary["arrival_time_s"] is not None and S.summarize(plain, sc, off, 0.0)["arrival_time_s"] is None


def test_perturbation_recovers_within_5_cm_by_5_s(section7):
    rec, summary = section7[3]
    t = np.arange(len(rec.position)) * 0.01
    assert np.linalg.norm(rec.position[t >= 5.0], axis=1).max() < 0.05
    assert summary["arrival_time_s"] <= 4.12 + TIME_MARGIN_S  # paper: hovering by 4 s; measured 4.12 s
    stroke_means = rec.velocity[t >= 5.0][:100].reshape(25, 4, 3).mean(axis=1)  # without the 25 Hz shaking
    assert np.abs(stroke_means[:, :2]).max() < 0.1 and np.abs(stroke_means[:, 2]).max() < 0.2  # hovering
    assert summary["max_abs_roll_deg"] > 1.0  # the blow did tip it


# --------------------------------------------------------------------------- regression pins
# Not acceptance limits: the numbers the model gives today, to ~1e-6 relative, so that any change that
# moves them (physics, numerics, a controller constant) is seen.  Update them only with a reason.
PIN = 1e-6
SECTION7_PINS = [  # (final position [m], arrival s, reorient s, largest roll deg) of the section7 flights
    ((1.0055090191106717, 0.9915212014665525, 1.0048378793492776), 4.16, 2.53, 0.32460333807338926),
    ((1.0055090191106717, -0.9915212014665525, 1.0048378793492776), 4.16, 2.53, 0.32460333807338926),
    ((1.0160972749797412, 0.979256422903198, 0.9922797102296236), 4.60, 2.85, 0.4507977635238782),
    ((0.005918014215039471, 0.02202185373959617, 0.0037349984050288054), 4.12, None, 2.1779418918403053),
]


def test_pin_section_7_flights(section7):
    for (rec, summary), (position, arrival, reorient, roll) in zip(section7, SECTION7_PINS):
        np.testing.assert_allclose(rec.position[-1], position, rtol=PIN, atol=1e-9)
        assert summary["arrival_time_s"] == pytest.approx(arrival, abs=1e-9)
        assert summary.get("reorient_time_s") == (None if reorient is None else pytest.approx(reorient, abs=1e-9))
        assert summary["max_abs_roll_deg"] == pytest.approx(roll, rel=PIN)


def test_pin_section_7_takeoff_and_pitch_tracking(takeoff, pitch_tracking):
    up, pitch = takeoff[2], pitch_tracking[2]
    assert (up["altitude_settled_s"], up["arrival_time_s"]) == (pytest.approx(3.29, abs=1e-9), pytest.approx(2.28, abs=1e-9))
    assert up["late_max_horizontal_drift_m"] == pytest.approx(0.0031326086416623563, rel=PIN)
    assert up["max_abs_pitch_deg"] == pytest.approx(0.5938363273262092, rel=PIN)
    assert pitch["pitch_rms_error_deg"] == pytest.approx(0.6589434045954581, rel=PIN)
    assert pitch["max_position_error_m"] == pytest.approx(0.013764824644901532, rel=PIN)


def test_step_halving_changes_a_flight_by_a_tenth_of_a_millimetre(setup):
    fine = setup._replace(steps_per_tick=2 * setup.steps_per_tick)  # both the wing and the body step halved
    _, coarse_rec, _ = _fly(setup, name="target-seek", duration_s=2.0)
    _, fine_rec, _ = _fly(fine, name="target-seek", duration_s=2.0)
    assert np.abs(coarse_rec.position - fine_rec.position).max() < 1e-4  # measured 2.5e-5 m
    assert np.degrees(np.abs(coarse_rec.angles - fine_rec.angles)).max() < 5e-3  # measured 4e-4 deg


def test_noise_is_a_pure_function_of_the_seed(setup):
    runs = [_fly(setup, name="target-seek", duration_s=1.5, noise_pos_mm=2, noise_ang_deg=1, seed=s)[1]
            for s in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0].position, runs[1].position)  # one program, the same inputs: to the bit
    assert np.abs(runs[0].position - runs[2].position).max() > 1e-4
    clean = _fly(setup, name="target-seek", duration_s=1.5)[1]
    np.testing.assert_array_equal(clean.measured_position, clean.position)  # noise only in what is measured (x + 0 = x)


@pytest.mark.source_guard  # fails on any code edit of a trim source: not a physics check (tools/mutants.py skips it)
def test_the_shipped_trim_is_what_the_code_solves(params, monkeypatch, tmp_path):
    """wingbeat/presets/trims.json saves a newcomer's first flight the trim solve.  It must be what
    solve_trim gives now: if this fails, the default preset or the code of a module of
    trim.TRIM_SOURCES (comments do not count) changed; run `make trims` and commit the file."""
    s = F.setup(params, trimmed=False)
    shipped = F.shipped_trims().get(F.shipped_trim_key(s, params))
    assert shipped is not None, ("no shipped trim for the default preset and today's trim sources: run `make trims` "
                                 "and commit src/wingbeat/presets/trims.json")
    fresh, stored = F.solve_trim(s, params), F._trim_from_json(shipped["trim"])
    # Each quantity at 1e-8 of its own size (k_rot by k_rot, the body's velocity by its speed, ...), never
    # by a round-off residue's (a velocity's y component is 1e-19 of it).  The trim's Newton loop stops
    # once its step is below 1e-10 of the solution, so another CPU, rounding its last bits differently,
    # may stop one step earlier or later: 1e-8 is a hundred times what that can move.
    quantities = {"k_rot": (fresh.k_rot, stored.k_rot), "beta": (fresh.beta, stored.beta),
                  "psi_0": (fresh.psi_0, stored.psi_0),
                  **{f"state.{k}": (a, b) for k, a, b in zip(fresh.state._fields, fresh.state, stored.state)
                     if k != "body" and a is not None},
                  **{f"state.body.{k}": (a, b) for k, a, b in zip(fresh.state.body._fields, fresh.state.body,
                                                                    stored.state.body)}}
    for name, (a, b) in quantities.items():
        a, b = np.asarray(a, float), np.asarray(b, float)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-8 * np.abs(a).max() + 1e-300, err_msg=name)
    # what the trim is for: both leave the vehicle hovering (the residual is a mean acceleration
    # [m/s^2] or pitch rate [rad/s]: its size, not its digits, is what another CPU keeps) ...
    assert fresh.residual < 1e-9 and stored.residual < 1e-9
    # ... and fly the same first 0.1 s (closed loop; measured: equal to the last bit on this machine)
    short = S.make_scenario(name="target-seek", duration_s=0.1)
    flights = [S.fly(s._replace(trim=t), short)[0] for t in (fresh, stored)]
    np.testing.assert_allclose(flights[1].position, flights[0].position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(flights[1].angles, flights[0].angles, rtol=0, atol=1e-9)
    # and an empty cache does not solve it again
    monkeypatch.setenv("WINGBEAT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(F, "solve_trim", lambda *a: pytest.fail("solved the shipped trim again"))
    assert F._trim_json(F.setup(params).trim) == shipped["trim"]
    # with the cache off everything is computed, the shipped trim too (tools/mutants.py relies on it)
    monkeypatch.setenv("WINGBEAT_CACHE_DIR", "off")
    class Solved(Exception):
        pass

    def solve(*args):
        raise Solved

    monkeypatch.setattr(F, "solve_trim", solve)
    with pytest.raises(Solved):
        F.setup(params)


def test_a_flight_is_the_start_of_a_longer_one(setup):
    """fly flies its ticks in segments (scenarios.SEGMENT_TICKS), each a scan of chunks
    (plant.TICKS_PER_CHUNK), the last ones padded: where segments and chunks end changes no record, and
    the extra ticks leave none behind."""
    short, _ = S.fly(setup, S.make_scenario(name="target-seek", duration_s=0.1))  # 11 ticks: one segment
    long, _ = S.fly(setup, S.make_scenario(name="target-seek", duration_s=0.4))  # 41 ticks: two
    assert short.position.shape[0] == 11 and long.position.shape[0] == 41
    assert S.SEGMENT_TICKS < 41 and S.SEGMENT_TICKS % 8 == 0
    for a, b in zip(short, long):
        if a is not None and not isinstance(a, dict):
            np.testing.assert_array_equal(a, b[:11])  # the same segment program, run once or twice: to the bit


def test_advance_flies_whole_chunks_from_a_state_with_its_sensors_and_batches_one_length(setup):
    """What advance and fly_batch refuse, each in one line naming the argument."""
    from wingbeat.errors import InputError

    plant = S.flight_plant(setup, S.make_scenario(name="hover-takeoff"))
    ctrl = S.paper_controller(setup)
    start = P.flight_state(ctrl, *S._start(setup), jnp.zeros(3))
    inputs = S.flight_inputs(setup, S.make_scenario(name="hover-takeoff", duration_s=0.1))  # 11 ticks
    with pytest.raises(InputError, match="inputs: advance flies whole chunks of 8 ticks, got 11"):
        P.advance(plant, ctrl, start, 0.0, inputs)
    delayed = plant.with_sensors(latency_s=0.02)
    eight = P.Inputs(*(a[:8] for a in inputs))
    with pytest.raises(InputError, match="with_sensors"):
        P.advance(delayed, ctrl, start, 0.0, eight)
    assert P.with_sensors(delayed, start).sensor.history.shape == (4, 6)  # 2 ticks late: this one and 3 before
    with pytest.raises(InputError, match="duration_s: the flights of one batch need the same duration"):
        S.fly_batch(setup, [S.make_scenario(name="hover-takeoff", duration_s=d) for d in (0.1, 0.2)])


def test_batched_flights_equal_single_flights(setup):
    scs = [S.make_scenario(name="perturbation", duration_s=1.2, seed=s, noise_pos_mm=1.0) for s in (1, 2)]
    batch = S.fly_batch(setup, scs)
    for i, sc in enumerate(scs):
        single, _ = S.fly(setup, sc)
        # two programs (vmapped, paired wings): measured 3e-17 m apart
        np.testing.assert_allclose(batch.position[i], single.position, rtol=0, atol=FLIGHT_M)


def test_scanned_and_unrolled_wing_substeps_fly_the_same_flight(setup):
    """Plant.unrolled_substeps: flights run the wing substeps in a scan, unrolled on request; the same
    integrator compiled two ways, so the same closed-loop flight to rounding."""
    import dataclasses

    sc = S.make_scenario(name="perturbation", duration_s=0.5, seed=3, noise_pos_mm=1.0)
    controller = S.paper_controller(setup)
    plant = S.flight_plant(setup, sc)
    vehicle, trim = S._start(setup)
    start = P.flight_state(controller, vehicle, trim, jnp.zeros(3))
    scanned, unrolled = (P.rollout(dataclasses.replace(plant, unrolled_substeps=u), controller, start,
                                   S.flight_inputs(setup, sc), S.impulse(sc)) for u in (False, True))
    assert np.abs(np.asarray(scanned.position[-1])).max() > 1e-3  # it moved
    np.testing.assert_allclose(unrolled.position, scanned.position, rtol=0, atol=FLIGHT_M)
    np.testing.assert_allclose(unrolled.k_rot, scanned.k_rot, rtol=1e-9)


def test_impulse_changes_momentum_by_force_times_duration():
    p = with_overrides(load_params(), stroke={"phi_0_deg": 0.0}, body={"b_v": 0.0})
    s = F.setup(p, trimmed=False)
    vehicle = VehicleState(BodyState(jnp.zeros(3), jnp.zeros(3), jnp.array([1.0, 0, 0, 0]), jnp.zeros(3)),
                           jnp.zeros(2), jnp.zeros(2), jnp.full(2, 3.7e-3), jnp.zeros(2), jnp.zeros(()))
    controller = S.paper_controller(s)
    trim = Command(jnp.full(2, 3.7e-3), jnp.zeros(2), jnp.zeros(()))
    n = 30
    inputs = P.Inputs(jnp.zeros((n, 3)), jnp.zeros(n), jnp.zeros((n, 6)))
    force = jnp.array([0.2, -0.1, 0.0])
    impulse = P.Impulse(jnp.asarray(0.0533), jnp.asarray(7e-3), force, jnp.zeros(3))  # not on a step
    rec = P.rollout(F.plant(s), controller, P.flight_state(controller, vehicle, trim, jnp.zeros(3)), inputs, impulse)
    v = np.asarray(rec.velocity[-1])
    np.testing.assert_allclose(v[:2], np.asarray(force[:2]) * 7e-3 / p.body.m_body, rtol=1e-9)


def test_crash_is_detected_and_reported(setup):
    sc = S.make_scenario(name="perturbation", duration_s=1.5, impulse_torque_Nm=(3.0, 0.0, 0.0))
    rec, _ = S.fly(setup, sc)
    summary = S.summarize(setup, sc, rec, 0.0)
    assert summary["crashed"] and 1.0 <= summary["crash_time_s"] < 1.5
    assert "tilted" in summary["crash_reason"] and "roll, pitch, yaw" in summary["crash_reason"]


def test_a_crash_is_dated_by_its_last_state_before_the_limit():
    """The crash flag is first set at the tick after the step that crossed the limit (that step is undone:
    the state is frozen at its start).  So the crash lies between the ticks before and at the flag, and the
    last state reported is the one before it: flag first at t = 0.05 s -> 0.04 s, by hand."""
    from types import SimpleNamespace

    t = np.arange(8) * 0.01
    crash = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    rec = SimpleNamespace(crash=crash, position=np.arange(24.0).reshape(8, 3) / 100, angles=np.zeros((8, 3)))
    time_s, reason = S._crash(t, rec)
    assert time_s == pytest.approx(0.04)
    assert "between t = 0.04 and 0.05 s" in reason and "last state at 0.04 s: position [0.12, 0.13, 0.14] m" in reason
    assert S._crash(t, SimpleNamespace(crash=np.zeros(8, int))) == (None, None)


def test_fly_writes_trajectory_figure_and_summary(tmp_path, capsys):
    assert main(["fly", "hover-takeoff", "--duration", "1.5", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("scenario", "sim_time_s", "wall_time_s", "target_m", "final_position_m", "final_error_m",
                "arrival_time_s", "max_abs_roll_deg", "max_abs_pitch_deg", "crashed", "crash_reason"):
        assert key in summary
    assert summary["target_m"] == [0.0, 0.0, 1.0] and summary["sim_time_s"] == 1.5
    ds = xr.load_dataset(tmp_path / "trajectory.nc")
    assert ds.sizes["time"] == 151 and ds.position.attrs["units"] == "m"
    for name in ("velocity", "angles_deg", "rates", "beta_deg", "k_rot", "psi0_deg", "target", "pitch_ref_deg",
                 "measured_position", "measured_angles_deg"):
        assert name in ds
    assert (tmp_path / "figure.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text()) == summary


def test_crashed_flight_exits_3(tmp_path, capsys):
    # the perturbation tilts the body by about 2 deg: a 0.8 deg crash threshold makes that a crash
    code = main(["fly", "perturbation", "--duration", "1.5", "--out", str(tmp_path),
                 "--set", "controller.crash_tilt_deg=0.8"])
    err = capsys.readouterr().err
    assert code == 3 and "crashed" in err and "tilted" in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["crashed"] is True and summary["crash_time_s"] >= 1.0


@pytest.mark.parametrize("args, field", [
    (["target-seek", "--target", "1,nan,1"], "--target"),
    (["target-seek", "--target", "150,0,1"], "--target"),
    (["target-seek", "--target", "1,1"], "--target"),
    (["target-seek", "--noise-pos", "-2"], "--noise-pos"),
    (["target-seek", "--noise-ang", "nan"], "--noise-ang"),
    (["target-seek", "--duration", "0"], "--duration"),
    (["loop-the-loop"], "SCENARIO"),
])
def test_bad_flight_input_is_one_line_and_exit_2(tmp_path, capsys, args, field):
    assert main(["fly", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err and "Traceback" not in err
