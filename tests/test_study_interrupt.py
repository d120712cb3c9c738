"""Studies stopped by Ctrl-C, resumed, or with a damaged chunk end with the results of one uninterrupted run."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from wingbeat.cli import main

# 120 chunks of 2 short flights (compiled as test_study's are): cheap, yet a Ctrl-C sent when the
# first chunk appears finds most of them still to do.  With 48, a run on a machine loaded by the other
# xdist worker once finished them all before the test's own process got to send the signal
ARGS = ["study", "noise", "--scenario", "hover-takeoff", "--noise-pos", "0,1,2", "--noise-ang", "0.5",
        "--runs", "80", "--seed", "4", "--duration", "1.0", "--chunk-size", "2"]
CHUNKS = 120


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The study run once, uninterrupted, in this process."""
    folder = tmp_path_factory.mktemp("whole")
    assert main(ARGS + ["--out", str(folder)]) == 0
    return folder


# Ctrl-C as a terminal's foreground job gets it: a suite started in the background (`make test &`, some CI
# runners) passes SIGINT on ignored, and a process that inherits it ignored rightly keeps ignoring it
FOREGROUND = [sys.executable, "-c", "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
                                    "os.execvp(sys.argv[1], sys.argv[1:])"]


def _cli(*args):
    return [sys.executable, "-m", "wingbeat", *args]


def _lines(err):
    """stderr without the progress bar's lines (and the empty one before its first carriage return)."""
    return [line for line in err.splitlines() if line and not line.startswith("flights:")]


def _chunks(folder):
    return sorted(p.name for p in (folder / "chunks").glob("chunk-*.nc"))


def test_ctrl_c_stops_a_dask_study_at_once_and_the_resumed_study_exits_with_the_same_results(tmp_path, whole):
    out = tmp_path / "study"
    command = ARGS + ["--out", str(out), "--workers", "2"]
    # its own process group, as a terminal's foreground job; niced, with its Dask workers, so that on a machine
    # loaded by the other xdist worker this process still looks for the first chunk while most are to do
    proc = subprocess.Popen([*FOREGROUND, "nice", "-n", "10", *_cli(*command)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 240
    while not _chunks(out) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole group, the Dask workers too
    try:
        _, err = proc.communicate(timeout=60)  # within seconds (the workers are killed mid-chunk)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail(f"still running a minute after Ctrl-C: {proc.communicate()[1]}")
    assert proc.returncode == 130, err
    lines = _lines(err)
    assert len(lines) == 1 and "Traceback" not in err, err
    safe = len(_chunks(out))
    assert lines[0].startswith(f"wingbeat: interrupted: {safe} of {CHUNKS} chunks are safe")
    assert lines[0].endswith("resume with: wingbeat " + " ".join(command))
    assert 1 <= safe < CHUNKS and not (out / "results.nc").exists()
    assert not list(out.rglob(".*.tmp*"))  # nothing half-written left behind
    # resumed in-process: it exits by itself, having computed only what was missing
    resumed = subprocess.run(_cli(*ARGS, "--out", str(out)), capture_output=True, text=True, timeout=240)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming: {safe} of {CHUNKS} chunks already in" in resumed.stderr
    assert (out / "results.nc").read_bytes() == (whole / "results.nc").read_bytes()  # bitwise


def test_a_resumed_study_that_keeps_trajectories_exits_by_itself(tmp_path):
    import xarray as xr

    args = ["study", "noise", "--scenario", "hover-takeoff", "--noise-pos", "0", "--noise-ang", "0.5", "--runs", "4",
            "--seed", "4", "--duration", "1.0", "--chunk-size", "2", "--keep-trajectories", "--out", str(tmp_path)]
    assert main(args) == 0
    (tmp_path / "chunks" / "chunk-00001.nc").unlink()
    resumed = subprocess.run(_cli(*args), capture_output=True, text=True, timeout=120)  # it used to hang at exit
    assert resumed.returncode == 0 and "resuming: 1 of 2 chunks" in resumed.stderr, resumed.stderr
    assert xr.open_zarr(tmp_path / "trajectories.zarr").written.values.tolist() == [1, 1, 1, 1]


def test_the_command_line_exits_after_dask_has_used_its_thread_pool():
    """Idle pool threads end only in the interpreter's own shutdown: the quick exit must let them."""
    code = ("import sys, dask.array as da; print(int(da.ones(4, chunks=2).sum().compute()));"
            "sys.argv = ['wingbeat', 'params', '--list']; from wingbeat.__main__ import run; run()")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.split()[:2] == ["4", "mahjoubi2012"], proc.stderr


def test_a_damaged_chunk_is_reported_in_one_line_and_computed_again(tmp_path, whole, capsys):
    out = tmp_path / "study"
    shutil.copytree(whole, out)
    (out / "results.nc").unlink()
    damaged, missing, unchecked = (out / "chunks" / f"chunk-{c:05d}.nc" for c in (3, 7, 11))
    data = bytearray(damaged.read_bytes())
    for i in range(len(data) // 2, len(data) // 2 + 64):  # bytes overwritten inside the file
        data[i] ^= 0xFF
    damaged.write_bytes(bytes(data))
    missing.unlink()
    unchecked.with_name(unchecked.name + ".sha256").unlink()
    untouched = (out / "chunks" / "chunk-00000.nc").stat().st_mtime_ns
    capsys.readouterr()
    assert main(ARGS + ["--out", str(out)]) == 0
    err = _lines(capsys.readouterr().err)
    assert err[:2] == [f"wingbeat: {damaged} does not match its checksum ({damaged.name}.sha256): computing it again",
                       f"wingbeat: {unchecked} no checksum ({unchecked.name}.sha256): computing it again"]
    assert err[2] == f"resuming: {CHUNKS - 3} of {CHUNKS} chunks already in {out / 'chunks'}" and len(err) == 3
    assert (out / "chunks" / "chunk-00000.nc").stat().st_mtime_ns == untouched  # the sound ones are kept
    for path in (damaged, missing, unchecked):
        assert path.read_bytes() == (whole / "chunks" / path.name).read_bytes()
    assert (out / "results.nc").read_bytes() == (whole / "results.nc").read_bytes()  # bitwise


def test_sensitivity_chunks_are_checked_the_same_way(tmp_path):
    import xarray as xr

    from wingbeat.studies.sensitivity import make_config, prepare
    from wingbeat.studies.chunks import _chunk_path, write_chunk

    config = make_config(seeds=1)
    for i in range(len(config.variants)):
        write_chunk(xr.Dataset({"final_error_m": ("variant", [0.01 * i])}, coords={"variant": [i]}),
                    _chunk_path(tmp_path, i))
    path = _chunk_path(tmp_path, 2)
    path.write_bytes(path.read_bytes()[:-16])  # cut short
    messages = []
    assert prepare(tmp_path, config, log=messages.append) == [2]
    assert messages == [f"wingbeat: {path} does not match its checksum ({path.name}.sha256): computing it again"]


def test_a_ctrl_c_handler_set_by_someone_else_is_kept_and_the_ctrl_c_remembered():
    """An interactive shell's own Ctrl-C handler still runs inside a study, and the study still sees the Ctrl-C."""
    from wingbeat.studies.runner import _latched_sigint

    calls = []
    shells = lambda signum, frame: calls.append(signum)  # noqa: E731
    before = signal.signal(signal.SIGINT, shells)
    try:
        with _latched_sigint() as hit:
            signal.raise_signal(signal.SIGINT)
        assert hit.is_set() and calls == [signal.SIGINT]
        assert signal.getsignal(signal.SIGINT) is shells  # put back
    finally:
        signal.signal(signal.SIGINT, before)


def test_a_study_started_with_ctrl_c_ignored_keeps_ignoring_it():
    """Under `nohup` or in a background job SIGINT starts ignored: neither the study's latch nor the hold
    around its writes may turn a Ctrl-C into a stop then, and both leave it ignored."""
    from wingbeat.results import ctrl_c_held
    from wingbeat.studies.runner import _latched_sigint

    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with _latched_sigint() as hit:
            with ctrl_c_held():
                signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGINT)
        assert not hit.is_set()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)
