"""At the keyboard: light imports for help and errors, units in --help, and the rough edges of issue 10."""

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from wingbeat.cli import main

HEAVY = ("jax", "xarray", "matplotlib")

LIGHT = """
import json, sys
from wingbeat.cli import main
report = []
for argv in json.loads(sys.argv[1]):
    code = main(argv)
    report.append([argv, code, sorted(m for m in %r if m in sys.modules)])
print(json.dumps(report))
""" % (HEAVY,)


def test_help_params_and_bad_input_answer_without_jax_xarray_matplotlib(tmp_path):
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    d = str(tmp_path / "out")
    flights = ["--out", d]
    study = ["study", "noise", "--noise-pos", "0", "--noise-ang", "0", "--out", d]
    cases = [
        (["--help"], 0), (["params"], 0), (["params", "--list"], 0), (["study", "noise", "--help"], 0),
        (["forces", "--k-rot", "-1", "--psi0", "0"], 2), (["forces", "--k-rot", "1e-3", "--psi0", "95"], 2),
        (["forces", "--k-rot", "soft", "--psi0", "0"], 2), (["params", "--set", "wing.nope=1"], 2),
        (["forces", "--k-rot", "1e-3", "--psi0", "0", "--preset", "nope"], 2),
        (["forcemap", "--k-rot", "1:2", "--psi0", "0:1:2", "--out", "m.nc"], 2),
        (["forcemap", "--k-rot", "1e-3:2e-3:2", "--psi0", "0:1:2", "--out", str(blocked / "m.nc")], 2),
        (["fly", "nowhere", *flights], 2), (["fly", "target-seek", "--target", "1,2", *flights], 2),
        (["fly", "target-seek", "--noise-pos", "-1", *flights], 2),
        (["fly", "target-seek", "--out", str(blocked / "f")], 2),
        ([*study[:3], "a,b", *study[4:], "--runs", "1"], 2), ([*study, "--runs", "0"], 2),
        ([*study, "--runs", "1", "--config", str(tmp_path / "missing.toml")], 2),
        ([*study, "--runs", "1", "--workers", "0"], 2),
        (["study", "perturbation", "--impulse-force", "1", "--impulse-torque", "0:1", "--runs", "1", *flights], 2),
        (["plot", "forcemap", str(tmp_path / "missing.nc")], 2), (["reproduce", "--out", str(blocked / "r")], 2),
        (["calibrate", "--set", "wing.J_psi=-1"], 2),
    ]
    done = subprocess.run([sys.executable, "-c", LIGHT, json.dumps([argv for argv, _ in cases])],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for (argv, code, heavy), (_, expected) in zip(json.loads(done.stdout.strip().splitlines()[-1]), cases):
        assert (code, heavy) == (expected, []), argv


def test_help_shows_every_unit(capsys):
    assert main(["forces", "--help"]) == 0
    out = capsys.readouterr().out
    assert "[N m/rad]" in out and "[deg]" in out  # Rich markup used to eat "[deg]"
    assert main(["fly", "--help"]) == 0
    out = capsys.readouterr().out
    assert "[mm]" in out and "[deg]" in out and "[s]" in out


def test_psi0_below_one_degree_warns(capsys, monkeypatch):
    import wingbeat.analysis.forcemap as fm

    monkeypatch.setattr(fm, "point_forces", lambda *a: {"mean_lift_N": 0.0})
    monkeypatch.setenv("WINGBEAT_CACHE_DIR", "off")  # the fake answer must not be kept for later tests
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "-0.26", "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning: --psi0 is in degrees" in err and "14.9 deg" in err
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "-15", "--json"]) == 0
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "0", "--json"]) == 0
    assert capsys.readouterr().err == ""


def test_forcemap_checks_out_before_computing(tmp_path, capsys, monkeypatch):
    import wingbeat.analysis.forcemap as fm

    monkeypatch.setattr(fm, "force_map", lambda *a, **k: pytest.fail("computed the map before checking --out"))
    (tmp_path / "a-file").write_text("")
    out = tmp_path / "a-file" / "map.nc"
    assert main(["forcemap", "--k-rot", "1e-3:2e-3:2", "--psi0", "0:10:2", "--out", str(out)]) == 2
    assert "--out: cannot create folder" in capsys.readouterr().err


def test_results_get_the_users_umask(tmp_path):
    from wingbeat.results import write_json

    old = os.umask(0o022)
    try:
        write_json({"a": 1}, tmp_path / "x.json")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "x.json").stat().st_mode) == 0o644  # mkstemp made it 0600


def _fake_chunks(monkeypatch, interrupt_at=None):
    """Replace the flights of a study by numbers made from the flight index (no flying)."""
    import wingbeat.studies.study as st

    def run_chunk(config_json, chunk):
        if chunk == interrupt_at:
            raise KeyboardInterrupt
        config = st.StudyConfig.model_validate_json(config_json)
        index = np.arange(chunk * config.chunk_size, min((chunk + 1) * config.chunk_size, config.flights))
        return {"final_error_m": 0.01 * index, "arrival_time_s": 1.0 + index, "max_abs_roll_deg": 0.0 * index,
                "max_abs_pitch_deg": 0.0 * index, "crashed": np.zeros(len(index), bool), "flight": index}

    monkeypatch.setattr(st, "run_chunk", run_chunk)


NOISE_STUDY = ["study", "noise", "--noise-pos", "0,2", "--noise-ang", "0,1,3", "--runs", "2", "--chunk-size", "4"]


def test_ctrl_c_in_a_study_says_what_is_safe_and_how_to_resume(tmp_path, capsys, monkeypatch):
    _fake_chunks(monkeypatch, interrupt_at=2)
    argv = [*NOISE_STUDY, "--out", str(tmp_path / "s")]
    assert main(argv) == 130
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("wingbeat")]
    assert len(err) == 1 and "2 of 3 chunks are safe" in err[0]  # one line (besides the progress bar)
    assert err[0].endswith("resume with: wingbeat " + " ".join(argv))
    _fake_chunks(monkeypatch)
    assert main(argv) == 0  # the command printed resumes
    assert "resuming: 2 of 3 chunks" in capsys.readouterr().err


def test_study_results_select_and_group_by_noise_level(tmp_path, monkeypatch):
    import xarray as xr

    _fake_chunks(monkeypatch)
    assert main([*NOISE_STUDY, "--out", str(tmp_path)]) == 0
    ds = xr.load_dataset(tmp_path / "results.nc")
    assert ds.sel(noise_pos_mm=2.0).sizes["flight"] == 6
    assert ds.sel(noise_pos_mm=2.0).sel(noise_ang_deg=3.0).run.values.tolist() == [0, 1]
    assert list(ds.groupby("noise_ang_deg").groups) == [0.0, 1.0, 3.0]


def test_a_study_takes_a_config_file(tmp_path, monkeypatch):
    _fake_chunks(monkeypatch)
    cfg = tmp_path / "heavy.toml"
    cfg.write_text("[wing]\nJ_psi = 2e-9\n")
    assert main([*NOISE_STUDY, "--config", str(cfg), "--out", str(tmp_path / "s")]) == 0
    stored = json.loads((tmp_path / "s" / "study.json").read_text())
    assert stored["parameters"]["wing"]["J_psi"] == 2e-9 and "J_psi = 2e-9" in stored["config"]["config_toml"]


def test_a_pairs_flights_do_not_depend_on_the_other_levels():
    from wingbeat.studies.study import flight_table, make_config

    def seeds(levels):
        table = flight_table(make_config(kind="noise", scenario="target-seek", runs=3, seed=7,
                                         noise_pos_mm=levels, noise_ang_deg=(1.0,)))
        return table["flight_seed"][table["noise_pos_mm"] == 2.0].tolist()

    assert seeds((2.0,)) == seeds((0.0, 1.0, 2.0)) == seeds((2.0, 5.0))
    assert len(set(seeds((2.0,)))) == 3


def test_flight_title_says_what_was_flown():
    from wingbeat.figures.plots import flight_title
    from wingbeat.sim.scenario_config import make_scenario

    def title(**fields):
        return flight_title(make_scenario(**fields).model_dump(mode="json"))

    assert title(name="target-seek") == "target-seek to (1, 1, 1) m, no noise (as Figs 15-16)"
    custom = title(name="target-seek", target_m=(2.0, -1.0, 0.5), noise_pos_mm=2.0, noise_ang_deg=1.0, seed=7)
    assert custom == "target-seek to (2, -1, 0.5) m, noise 2 mm / 1 deg, seed 7"  # not the paper's figure
    assert "Fig 17" in title(name="perturbation") and "0.2 N" in title(name="perturbation")


def test_animation_draws_the_wings_where_the_stroke_and_pitch_put_them(tmp_path, params):
    import math

    import xarray as xr
    from PIL import Image

    from wingbeat.figures.animate import _vehicle, animate, wing_pitch
    from wingbeat.analysis.forcemap import point_forces

    # phi > 0 sweeps both wings forwards; the left wing is on +y; the chord hangs below the leading edge
    _, wings = _vehicle(params, np.zeros(3), np.zeros(3), math.radians(30), (0.0, 0.0), 1.0)
    left_tip, right_tip = wings[0, 1], wings[1, 1]
    assert left_tip[0] > 0 and right_tip[0] > 0 and left_tip[1] > 0 > right_tip[1]
    assert wings[0, 2, 2] < wings[0, 1, 2]
    # the pitch comes from the periodic cycle of Eq 29 at that joint: within its extremes
    psi = wing_pitch(params, np.array([1.4e-3]), np.radians([-15.0]), np.array([0.0]))[0]
    forces = point_forces(params, 1.4e-3, -15.0)
    assert math.radians(forces["psi_min_deg"]) - 1e-9 <= psi <= math.radians(forces["psi_max_deg"]) + 1e-9

    n = 31  # 0.3 s at 100 Hz: 4 frames at 10 frames per second
    t = np.arange(n) * 0.01
    ds = xr.Dataset({"position": (("time", "axis"), np.c_[t, 0 * t, 0.5 * t]),
                     "angles_deg": (("time", "angle"), np.zeros((n, 3))), "target": (("time", "axis"), np.ones((n, 3))),
                     "beta_deg": ("time", np.full(n, 6.0)), "k_rot": (("time", "wing"), np.full((n, 2), 4e-3)),
                     "psi0_deg": (("time", "wing"), np.zeros((n, 2)))}, coords={"time": t},
                    attrs={"parameters": params.model_dump_json(), "scenario": '{"name": "target-seek"}'})
    animate(ds, tmp_path / "flight.gif")
    with Image.open(tmp_path / "flight.gif") as gif:
        assert gif.n_frames == 4 and gif.info["duration"] == 100  # real time: 0.1 s per frame


def test_a_trajectory_written_without_xarray_reads_back_as_xarray_writes_it(tmp_path):
    """`fly` writes trajectory.nc with netCDF4 itself (no xarray, no dask): same Dataset, same encoding."""
    import netCDF4
    import xarray as xr

    from wingbeat.results import write_netcdf
    from wingbeat.sim.scenarios import Trajectory

    n = 5
    traj = Trajectory({"position": (("time", "axis"), np.arange(3.0 * n).reshape(n, 3), {"units": "m", "long_name": "p"}),
                       "crash": (("time",), np.zeros(n, "i1"), {"units": "1", "long_name": "c"})},
                      {"time": (np.arange(n) * 0.01, {"units": "s"}), "axis": (np.array(["x", "y", "z"]), {})},
                      {"scenario": "{}", "samples_per_stroke": 4, "step_s": 2e-4})
    ours, theirs = write_netcdf(traj, tmp_path / "a.nc"), write_netcdf(traj.dataset(), tmp_path / "b.nc")
    xr.testing.assert_identical(xr.load_dataset(ours), xr.load_dataset(theirs))
    with netCDF4.Dataset(ours) as a, netCDF4.Dataset(theirs) as b:
        assert a.__dict__.keys() == b.__dict__.keys()
        for name in b.variables:
            va, vb = a[name], b[name]
            assert (va.dtype, va.dimensions, va.ncattrs()) == (vb.dtype, vb.dimensions, vb.ncattrs()), name
