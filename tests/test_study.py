"""Studies at scale: determinism across execution modes, resume after a kill, bad input."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from statistics import NormalDist

import numpy as np
import pytest
import xarray as xr

from wingbeat.cli import main
from wingbeat.studies.study import make_config, run_study

TINY = dict(kind="noise", scenario="hover-takeoff", runs=2, seed=5, duration_s=1.2,
            noise_pos_mm=(0.0, 2.0), noise_ang_deg=(1.0,), chunk_size=2)


def _arrays(folder):
    ds = xr.load_dataset(folder / "results.nc")
    return {name: ds[name].values for name in [*ds.data_vars, *ds.coords]}


def test_local_dask_cluster_gives_the_in_process_results(tmp_path):
    config = make_config(**TINY)
    run_study(tmp_path / "here", config, progress=False, log=lambda m: None)
    run_study(tmp_path / "dask", config, workers=2, progress=False, log=lambda m: None)
    here, there = _arrays(tmp_path / "here"), _arrays(tmp_path / "dask")
    assert here.keys() == there.keys()
    for name in here:
        np.testing.assert_array_equal(here[name], there[name], err_msg=name)
    assert len(here["final_error_m"]) == 4 and len(set(here["seed"])) == 4


def test_a_worker_that_dies_mid_chunk_has_its_chunk_retried(tmp_path, monkeypatch):
    from wingbeat.studies.study import FAULT_ONCE

    marker = tmp_path / "killed-a-worker"
    monkeypatch.setenv(FAULT_ONCE, str(marker))  # inherited by the cluster's worker processes
    config = make_config(**TINY)
    run_study(tmp_path / "dask", config, workers=2, progress=False, log=lambda m: None)
    monkeypatch.delenv(FAULT_ONCE)
    assert marker.is_file()  # one worker did die, inside a chunk
    run_study(tmp_path / "here", config, progress=False, log=lambda m: None)
    here, there = _arrays(tmp_path / "here"), _arrays(tmp_path / "dask")
    for name in here:
        np.testing.assert_array_equal(here[name], there[name], err_msg=name)


def test_a_killed_study_resumes_without_recomputing(tmp_path):
    args = ["study", "noise", "--scenario", "hover-takeoff", "--noise-pos", "0,1,2", "--noise-ang", "0.5",
            "--runs", "4", "--seed", "3", "--duration", "1.0", "--chunk-size", "2"]
    cmd = [sys.executable, "-m", "wingbeat", *args]
    killed = tmp_path / "killed"
    proc = subprocess.Popen(["nice", "-n", "10", *cmd, "--out", str(killed)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)  # niced: this process keeps watching
    chunks = killed / "chunks"
    deadline = time.time() + 240
    while time.time() < deadline and len(list(chunks.glob("chunk-*.nc"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: p.stat().st_mtime_ns for p in chunks.glob("chunk-*.nc")}
    assert 2 <= len(before) < 6, "kill the study mid-way: some chunks done, not all"
    assert not (killed / "results.nc").exists()
    assert main(args + ["--out", str(killed)]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in chunks.glob("chunk-*.nc")}
    assert len(after) == 6 and all(after[name] == t for name, t in before.items())  # not recomputed
    assert main(args + ["--out", str(tmp_path / "whole")]) == 0
    a, b = _arrays(killed), _arrays(tmp_path / "whole")
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_a_different_study_in_the_folder_is_refused_unless_forced(tmp_path, capsys):
    base = ["study", "noise", "--scenario", "hover-takeoff", "--noise-pos", "0", "--noise-ang", "0",
            "--runs", "1", "--duration", "0.5", "--out", str(tmp_path)]
    assert main(base + ["--seed", "1"]) == 0
    capsys.readouterr()
    assert main(base + ["--seed", "2"]) == 2
    assert "different study" in capsys.readouterr().err
    assert main(base + ["--seed", "2", "--force"]) == 0
    assert json.loads((tmp_path / "study.json").read_text())["config"]["seed"] == 2


def test_perturbation_study_draws_impulses_within_the_ranges(tmp_path):
    config = make_config(kind="perturbation", scenario="perturbation", runs=4, seed=9, duration_s=1.1,
                         impulse_force_N=(0.05, 0.2), impulse_torque_Nm=(0.0, 0.01), chunk_size=4)
    summary = run_study(tmp_path, config, progress=False, log=lambda m: None)
    ds = xr.load_dataset(tmp_path / "results.nc")
    force = np.linalg.norm(ds.impulse_force_N.values, axis=1)
    torque = np.linalg.norm(ds.impulse_torque_Nm.values, axis=1)
    assert np.all((force >= 0.05) & (force <= 0.2)) and np.all(torque <= 0.01)
    assert len(set(np.round(force, 9))) == 4
    assert summary["overall"]["flights"] == 4 and (tmp_path / "success.png").is_file()
    lo, hi = summary["overall"]["success_ci95"]  # 95 % Wilson interval: wide for 4 flights, around the rate
    assert lo <= summary["overall"]["success_rate"] <= hi and hi - lo > 0.4


@pytest.mark.parametrize("args, field", [
    (["noise", "--noise-pos", "", "--noise-ang", "1", "--runs", "2"], "--noise-pos"),
    (["noise", "--noise-pos", "1,-2", "--noise-ang", "1", "--runs", "2"], "--noise-pos"),
    (["noise", "--noise-pos", "1", "--noise-ang", "1", "--runs", "0"], "--runs"),
    (["noise", "--noise-pos", "1", "--noise-ang", "x", "--runs", "2"], "--noise-ang"),
    (["perturbation", "--impulse-force", "0.3:0.1", "--impulse-torque", "0:0", "--runs", "2"], "--impulse-force"),
])
def test_bad_study_input_is_one_line_and_exit_2(tmp_path, capsys, args, field):
    assert main(["study", *args, "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


def test_unreachable_scheduler_fails_fast(tmp_path, capsys):
    t = time.time()
    code = main(["study", "noise", "--noise-pos", "0", "--noise-ang", "0", "--runs", "1", "--duration", "0.5",
                 "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path)])
    assert code == 2 and time.time() - t < 10  # a 5 s connect timeout: a clear error, no hang
    assert "--scheduler" in capsys.readouterr().err


def test_unwritable_folder_is_refused(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")  # even root cannot make a folder inside a file
    code = main(["study", "noise", "--noise-pos", "0", "--noise-ang", "0", "--runs", "1",
                 "--out", str(blocker / "study")])
    assert code == 2 and "--out" in capsys.readouterr().err


def test_kept_trajectories_are_stored_per_chunk_and_a_cut_off_chunk_is_flown_again(tmp_path):
    config = make_config(**{**TINY, "runs": 3, "noise_pos_mm": (2.0,)})  # chunks of 2 and 1
    run_study(tmp_path, config, progress=False, log=lambda m: None, keep_trajectories=True)
    store = tmp_path / "trajectories.zarr"
    kept = xr.open_zarr(store).load()
    results = xr.load_dataset(tmp_path / "results.nc")
    assert kept.position.dims == ("flight", "time", "axis") and kept.sizes["flight"] == 3
    assert kept.written.values.tolist() == [1, 1, 1]
    # each stored path ends where its summary says; the per-flight coordinates match results.nc
    end_error = np.linalg.norm(kept.position.isel(time=-1).values - np.array([0.0, 0.0, 1.0]), axis=-1)
    np.testing.assert_array_equal(end_error, results.final_error_m.values)
    np.testing.assert_array_equal(kept.seed.values, results.seed.values)
    # a study cut off after chunk 1's data but before its marks: only chunk 1 is flown again
    xr.Dataset({"written": ("flight", np.zeros(1, "i1")),
                "position": (("flight", "time", "axis"), np.full((1, kept.sizes["time"], 3), np.nan))}
               ).to_zarr(store, region={"flight": slice(2, 3)}, mode="r+")
    untouched = (tmp_path / "chunks" / "chunk-00000.nc").stat().st_mtime_ns
    messages = []
    run_study(tmp_path, config, progress=False, log=messages.append, keep_trajectories=True)
    assert messages == ["resuming: 1 of 2 chunks already in " + str(tmp_path / "chunks")]
    assert (tmp_path / "chunks" / "chunk-00000.nc").stat().st_mtime_ns == untouched
    xr.testing.assert_identical(xr.open_zarr(store).load(), kept)


def test_wind_study_resumes_on_dask_with_the_same_numbers(tmp_path):
    """A wind study, one chunk lost and recomputed on a Dask cluster, equals the whole study in-process;
    stronger gusts push the hovering vehicle further."""
    config = make_config(kind="wind", scenario="perturbation", runs=1, seed=2, duration_s=1.6, wind_m_s=(0.0, 0.5, 1.0),
                         direction_deg=(90.0,), gust_start_s=0.5, gust_length_s=0.5, chunk_size=2)
    run_study(tmp_path / "w", config, progress=False, log=lambda m: None)
    whole = _arrays(tmp_path / "w")
    (tmp_path / "w" / "chunks" / "chunk-00001.nc").unlink()
    (tmp_path / "w" / "results.nc").unlink()
    run_study(tmp_path / "w", config, workers=1, progress=False, log=lambda m: None)
    again = _arrays(tmp_path / "w")
    for name in whole:
        np.testing.assert_array_equal(whole[name], again[name], err_msg=name)
    ds = xr.load_dataset(tmp_path / "w" / "results.nc")
    drift = [float(ds.max_error_m.sel(flight=(ds.wind_m_s == w)).max()) for w in (0.0, 0.5, 1.0)]
    assert drift[0] < drift[1] < drift[2], drift


def _wilson(successes, n, z=NormalDist().inv_cdf(0.975)):
    """The 95 % Wilson score interval, written out (Wilson 1927)."""
    p = successes / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


def test_the_summary_statistics_are_the_wilson_interval_median_and_95th_percentile():
    """20 flights, the first 15 arriving at 1, 2, ..., 15 s: rate 0.75 with its Wilson interval, the median
    arrival 8 s and the 95th percentile 14.3 s (linear interpolation: position 0.95 x 14 = 13.3 between 14 and 15)."""
    from wingbeat.studies.summary import _held_stats, _stats

    ok = np.arange(20) < 15
    ds = xr.Dataset({"success": ("flight", ok), "held": ("flight", ok), "crashed": ("flight", np.arange(20) == 19),
                     "arrival_time_s": ("flight", np.where(ok, np.arange(1.0, 21.0), np.nan)),
                     "max_error_m": ("flight", np.linspace(0.01, 0.2, 20))})
    stats, held = _stats(ds), _held_stats(ds)
    assert (stats["flights"], stats["successes"], stats["success_rate"], stats["crashed"]) == (20, 15, 0.75, 1)
    assert stats["success_ci95"] == pytest.approx(_wilson(15, 20), rel=1e-9)
    assert stats["median_arrival_s"] == pytest.approx(8.0) and stats["p95_arrival_s"] == pytest.approx(14.3)
    assert held["held_rate"] == 0.75 and held["held_ci95"] == pytest.approx(_wilson(15, 20), rel=1e-9)
    assert held["median_max_error_m"] == pytest.approx(0.105)  # between the 10th and 11th of 0.01, 0.02, ..., 0.2
    assert _stats(ds.isel(flight=slice(15, 19)))["success_ci95"][1] == pytest.approx(_wilson(0, 4)[1], rel=1e-9)
