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
    import wingbeat.forcemap as fm

    monkeypatch.setattr(fm, "point_forces", lambda *a: {"mean_lift_N": 0.0})
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "-0.26", "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning: --psi0 is in degrees" in err and "14.9 deg" in err
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "-15", "--json"]) == 0
    assert main(["forces", "--k-rot", "1e-3", "--psi0", "0", "--json"]) == 0
    assert capsys.readouterr().err == ""


def test_forcemap_checks_out_before_computing(tmp_path, capsys, monkeypatch):
    import wingbeat.forcemap as fm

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
