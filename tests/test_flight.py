"""Closed-loop flights (Section 7): the experiments' acceptance numbers, numerics and the CLI."""

import json

import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from wingbeat import flight as F
from wingbeat import plant as P
from wingbeat import scenarios as S
from wingbeat.body import BodyState
from wingbeat.cli import main
from wingbeat.params import load_params, with_overrides
from wingbeat.vehicle import Command, VehicleState


@pytest.fixture(scope="module")
def setup():
    return F.setup(load_params())


def _fly(setup, **fields):
    sc = S.make_scenario(**fields)
    rec, wall = S.fly(setup, sc)
    return sc, rec, S.summarize(setup, sc, rec, wall)


def test_hover_takeoff_climbs_one_metre_and_holds(setup):
    sc, rec, summary = _fly(setup, name="hover-takeoff")
    t = S.times(setup, sc)
    late = t >= 4.0
    assert np.abs(rec.position[late, 2] - 1.0).max() < 0.01
    assert np.linalg.norm(rec.position[late, :2], axis=1).max() < 0.05
    assert summary["max_abs_roll_deg"] < 5 and summary["max_abs_pitch_deg"] < 5
    assert not summary["crashed"] and summary["arrival_time_s"] < 4.0


def test_pitch_tracking_follows_the_references_in_place(setup):
    _, rec, summary = _fly(setup, name="pitch-tracking")
    assert summary["pitch_rms_error_deg"] < 1.0
    assert summary["max_position_error_m"] < 0.10


@pytest.fixture(scope="module")
def section7(setup):
    """The 6 s target-seek (clean, mirrored, noisy) and perturbation flights, in one vmapped batch."""
    scs = [S.make_scenario(name="target-seek"), S.make_scenario(name="target-seek", target_m=(1.0, -1.0, 1.0)),
           S.make_scenario(name="target-seek", noise_pos_mm=2.0, noise_ang_deg=1.0, seed=0),
           S.make_scenario(name="perturbation")]
    batch = S.fly_batch(setup, scs, split=False)
    recs = [batch.at(i) for i in range(len(scs))]
    return [(rec, S.summarize(setup, sc, rec, 0.0)) for sc, rec in zip(scs, recs)]


def test_target_seek_reorients_and_arrives_as_in_section_7_3(section7):
    _, summary = section7[0]
    assert summary["reorient_time_s"] <= 3.0  # paper: 2.4 s
    assert summary["arrival_time_s"] <= 5.0   # paper: 4 s
    assert summary["final_error_m"] < 0.02 and abs(summary["final_roll_deg"]) < 1.0
    assert not summary["crashed"]


def test_mirrored_target_mirrors_the_flight(section7):
    (left, _), (right, _) = section7[0], section7[1]
    flip = np.array([1.0, -1.0, 1.0])
    np.testing.assert_allclose(right.position, left.position * flip, rtol=0, atol=1e-9)
    np.testing.assert_allclose(right.angles, left.angles * np.array([-1.0, 1.0, -1.0]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(right.psi_0, left.psi_0[:, ::-1], rtol=0, atol=1e-9)  # the wings swap roles


def test_target_seek_with_section_7_4_noise_arrives(section7):
    _, summary = section7[2]
    assert summary["arrival_time_s"] is not None and summary["final_error_m"] < 0.05


def test_perturbation_recovers_within_5_cm_by_5_s(section7):
    rec, summary = section7[3]
    t = np.arange(len(rec.position)) * 0.01
    assert np.linalg.norm(rec.position[t >= 5.0], axis=1).max() < 0.05
    stroke_means = rec.velocity[t >= 5.0][:100].reshape(25, 4, 3).mean(axis=1)  # without the 25 Hz shaking
    assert np.abs(stroke_means[:, :2]).max() < 0.1 and np.abs(stroke_means[:, 2]).max() < 0.2  # hovering
    assert summary["max_abs_roll_deg"] > 1.0  # the blow did tip it


def test_step_halving_changes_a_flight_by_a_tenth_of_a_millimetre(setup):
    fine = setup._replace(steps_per_tick=2 * setup.steps_per_tick)  # both the wing and the body step halved
    _, coarse_rec, _ = _fly(setup, name="target-seek", duration_s=2.0)
    _, fine_rec, _ = _fly(fine, name="target-seek", duration_s=2.0)
    assert np.abs(coarse_rec.position - fine_rec.position).max() < 1e-4  # measured 2.5e-5 m
    assert np.degrees(np.abs(coarse_rec.angles - fine_rec.angles)).max() < 5e-3  # measured 4e-4 deg


def test_noise_is_a_pure_function_of_the_seed(setup):
    runs = [_fly(setup, name="target-seek", duration_s=1.5, noise_pos_mm=2, noise_ang_deg=1, seed=s)[1]
            for s in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0].position, runs[1].position)
    assert np.abs(runs[0].position - runs[2].position).max() > 1e-4
    clean = _fly(setup, name="target-seek", duration_s=1.5)[1]
    np.testing.assert_array_equal(clean.measured_position, clean.position)  # noise only in what is measured


def test_batched_flights_equal_single_flights(setup):
    scs = [S.make_scenario(name="perturbation", duration_s=1.2, seed=s, noise_pos_mm=1.0) for s in (1, 2)]
    batch = S.fly_batch(setup, scs)
    for i, sc in enumerate(scs):
        single, _ = S.fly(setup, sc)
        np.testing.assert_allclose(batch.position[i], single.position, rtol=0, atol=1e-12)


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
