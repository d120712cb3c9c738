"""Input far outside the model's or the paper's range: a warning naming the flag and the range, or an
error naming the flag (CLI) or the argument (Python) where the model cannot hold it (issue 21)."""

import json
import subprocess
import sys

import pytest

import wingbeat
import wingbeat.api
import wingbeat.analysis.forcemap
import wingbeat.studies.study
from wingbeat.cli import main
from wingbeat.errors import InputError, named_as, renamed
from wingbeat.ranges import PLAUSIBLE, far_outside


class Stopped(Exception):
    """Raised in place of the flight or computation: these tests need only what comes before it."""


def stop(*args, **kwargs):
    raise Stopped


@pytest.fixture
def no_computation(monkeypatch):
    for module, name in ((wingbeat.api, "fly"), (wingbeat.analysis.forcemap, "point_forces"), (wingbeat.analysis.forcemap, "force_map"),
                         (wingbeat.studies.study, "run_study")):
        monkeypatch.setattr(module, name, stop)


def run(capsys, *args):
    try:
        code = main(list(args))
    except Stopped:
        code = None  # got as far as the computation
    return code, capsys.readouterr().err


@pytest.mark.parametrize("args, flag, limit", [
    (["fly", "target-seek", "--gust", "100,0,0"], "--gust", "10 m/s"),
    (["fly", "target-seek", "--wind", "0,30,0"], "--wind", "10 m/s"),
    (["fly", "target-seek", "--turbulence", "5"], "--turbulence", "3 m/s"),
    (["fly", "target-seek", "--turbulence", "0.5", "--turbulence-scale", "0.01"], "--turbulence-scale", "0.2 to 533 m"),
    (["fly", "target-seek", "--latency", "0.5"], "--latency", "0.1 s"),
    (["fly", "target-seek", "--noise-pos", "50"], "--noise-pos", "20 mm"),
    (["fly", "target-seek", "--bias-ang", "0,30,0"], "--bias-ang", "10 deg"),
    (["fly", "target-seek", "--target", "20,0,1"], "--target", "10 m"),
    (["fly", "perturbation", "--impulse-torque", "0,0,1"], "--impulse-torque", "0.3 N m"),
    (["forces", "--k-rot", "1.4", "--psi0", "0"], "--k-rot", "1e-05 to 0.2 N m/rad"),
    (["forces", "--k-rot", "1.4e-3", "--psi0", "75"], "--psi0", "60 deg"),
    (["forcemap", "--k-rot", "1e-3:1:3", "--psi0", "0:0:1"], "--k-rot", "0.2 N m/rad"),
    (["study", "wind", "--gust", "0.5,100", "--runs", "1"], "--gust", "10 m/s"),
    (["study", "noise", "--noise-pos", "2,40", "--noise-ang", "1", "--runs", "1"], "--noise-pos", "20 mm"),
])
def test_far_outside_the_range_is_a_warning_naming_the_flag_and_range(tmp_path, capsys, no_computation, args, flag, limit):
    out = {"forces": [], "forcemap": ["--out", str(tmp_path / "map.nc")]}.get(args[0], ["--out", str(tmp_path / "out")])
    code, err = run(capsys, *args, *out)
    assert code in (None, 0), err  # a warning: the work goes on (0: `forces` answered from the cache)
    warning = [line for line in err.splitlines() if line.startswith("wingbeat: warning: ")]
    assert len(warning) == 1 and warning[0].startswith(f"wingbeat: warning: {flag}: ") and limit in warning[0]


def test_values_within_the_ranges_get_no_warning(tmp_path, capsys, no_computation):
    code, err = run(capsys, "fly", "target-seek", "--out", str(tmp_path), "--gust", "2,0,0", "--latency", "0.02",
                    "--noise-pos", "2", "--noise-ang", "1", "--turbulence", "0.2")
    assert code is None and err == ""
    code, err = run(capsys, "forces", "--k-rot", "1.11e-2", "--psi0", "-45")
    assert code in (None, 0) and err == ""


def test_sensor_rate_error_names_the_flag(tmp_path, capsys, no_computation):
    code, err = run(capsys, "fly", "target-seek", "--out", str(tmp_path), "--sensor-rate", "33")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith("wingbeat: error: --sensor-rate: must divide the control rate 100 Hz") and "sensor_rate_hz" not in err


def test_a_config_file_field_is_named_by_its_key_and_a_flag_wins(tmp_path, capsys, no_computation):
    cfg = tmp_path / "flight.toml"
    cfg.write_text("[sensors]\nrate_hz = 33\nlatency_s = 0.5\n")
    code, err = run(capsys, "fly", "target-seek", "--out", str(tmp_path), "--config", str(cfg))
    assert code == 2 and f"--config {cfg} [sensors] rate_hz: must divide" in err
    code, err = run(capsys, "fly", "target-seek", "--out", str(tmp_path), "--config", str(cfg), "--sensor-rate", "50")
    assert code is None and f"--config {cfg} [sensors] latency_s: 0.5 s is outside" in err


def test_a_rule_across_fields_names_each_flag(tmp_path, capsys, no_computation):
    code, err = run(capsys, "fly", "target-seek", "--out", str(tmp_path), "--gust", "1,0,0", "--gust-start", "5.8")
    assert code == 2 and "--gust-start + --gust-length = 6.3 s" in err and "(--duration = 6 s)" in err


@pytest.mark.parametrize("args, flag", [
    (["study", "noise", "--noise-pos", "2,5000", "--noise-ang", "1", "--runs", "1"], "--noise-pos"),
    (["study", "wind", "--turbulence", "0.5,30", "--runs", "1"], "--turbulence"),
    (["study", "wind", "--gust", "1", "--gust-start", "5.8", "--runs", "1"], "--gust-start"),
])
def test_a_study_level_no_flight_can_have_stops_it_before_it_runs(tmp_path, capsys, no_computation, args, flag):
    code, err = run(capsys, *args, "--out", str(tmp_path / "study"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and flag in err


def test_forcemap_errors_name_the_flags(tmp_path, capsys, no_computation):
    for args, flag in ((["--k-rot", "1e-3:2e-3:2", "--psi0", "0:95:2"], "--psi0"),
                       (["--split-cycle", "0.1:0.5:2", "--amplitude-deg", "30:60:2"], "--split-cycle"),
                       (["--split-cycle", "0.3:0.5:2", "--amplitude-deg", "30:60:2", "--k-rot", "-1"], "--k-rot")):
        code, err = run(capsys, "forcemap", *args, "--out", str(tmp_path / "map.nc"))
        assert code == 2 and err.startswith(f"wingbeat: error: {flag}: ")


def test_python_callers_see_the_argument_names():
    p = wingbeat.load_params()
    with pytest.raises(InputError, match=r"^k_rot: stiffness"):
        wingbeat.cycle_average(p, -1.0, 0.0)
    with pytest.raises(InputError, match=r"^psi0_deg: set point"):
        wingbeat.cycle_average(p, 1.4e-3, 95.0)
    with pytest.raises(InputError, match=r"^latency_s: "):
        wingbeat.api.scenario("target-seek", latency_s=3.0)
    with pytest.raises(InputError, match=r"gust_start_s \+ gust_length_s"):
        wingbeat.api.scenario("target-seek", gust_m_s=(1.0, 0.0, 0.0), gust_start_s=5.8)
    from wingbeat.sim.scenario_config import sensor_ticks

    with pytest.raises(InputError, match=r"^sensor_rate_hz: must divide the control rate 100 Hz"):
        sensor_ticks(0.0, 33.0, 1 / 100.0)
    assert sensor_ticks(0.025, 25.0, 1 / 100.0) == (2, pytest.approx(0.5), 4)
    with pytest.warns(UserWarning, match=r"^gust_m_s: 100 m/s is outside the plausible range 0 to 10 m/s"):
        wingbeat.api.scenario("target-seek", gust_m_s=(100.0, 0.0, 0.0))


def test_a_scenario_copied_with_new_fields_is_validated_again():
    sc = wingbeat.api.scenario("target-seek")
    assert wingbeat.api.scenario(sc, duration_s=3.0).duration_s == 3.0
    with pytest.raises(InputError, match="noise_pos_mm"):
        wingbeat.api.scenario(sc, noise_pos_mm=-1.0)


def test_renamed_puts_the_flags_in_place_of_the_python_names():
    names = {"target_m": "--target", "seed": "--seed", "gust_start_s": "--gust-start", "duration_s": "--duration"}
    assert renamed("target_m.0: must be finite", names) == "--target: must be finite"
    assert renamed("seed: must be >= 0 (got -1)", names) == "--seed: must be >= 0 (got -1)"
    assert renamed("Scenario: gust_start_s + 1 s exceeds duration_s", names) == "Scenario: --gust-start + 1 s exceeds --duration"
    assert renamed("noise: a new seed, controller.duration_s", names) == "noise: a new seed, controller.duration_s"  # words, dotted names
    with pytest.raises(InputError, match="^--seed: bad$"), named_as(names):
        raise InputError("seed: bad")


def test_far_outside_checks_each_level_and_reports_the_farthest():
    assert far_outside({"k_rot": [1.4e-3, 0.0, 1e-2], "gust_m_s": 0.0, "duration_s": 6.0}) == []
    (line,) = far_outside({"k_rot": [1e-3, 0.5, 3.0, 1e-6]}, {"k_rot": "--k-rot"})
    assert line.startswith("--k-rot: 3 N m/rad is outside")  # 15 times above, against 10 times below
    assert far_outside({"not_a_range": 1e9, "k_rot": None}) == []
    for rule in PLAUSIBLE.values():  # a range says where it comes from
        assert rule.low < rule.high and len(rule.why) > 20


def test_params_show_the_values_the_preset_uses_marked_derived(capsys):
    p = wingbeat.load_params("wingbeat-physical")
    jxx, jyy, jzz = p.body.inertia_diagonal
    assert jxx == pytest.approx(1.16e-7, rel=0.01)  # docs/reproduction.md, section 11
    assert main(["params", "--preset", "wingbeat-physical", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["body.J_xx"] == {"value": jxx, "unit": "kg m^2", "description": data["body.J_xx"]["description"],
                                 "derived": True, "given": 3e-4}
    assert data["body.J_zz"]["value"] == jzz and data["body.m_body"]["derived"] is False and "given" not in data["body.m_body"]
    assert main(["params", "--preset", "wingbeat-physical"]) == 0
    (row,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("body.J_xx ")]
    assert "1.158e-07 (derived)" in row and "0.0003 is not used" in row
    assert main(["params", "--json"]) == 0  # the paper's preset uses Eq 36's table as given
    data = json.loads(capsys.readouterr().out)
    assert data["body.J_xx"]["value"] == 3e-4 and not any(row["derived"] for row in data.values())


def test_console_sensor_rate_is_exit_2_and_one_line(tmp_path):
    """The real entry point, in a fresh process: the flag, no traceback, status 2, before any flight."""
    proc = subprocess.run([sys.executable, "-m", "wingbeat", "fly", "target-seek", "--out", str(tmp_path),
                           "--sensor-rate", "33"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("wingbeat: error: --sensor-rate: ")
