"""The command line: outputs, files and one-line errors with exit status 2."""

import json
import subprocess
import sys

import pytest
import xarray as xr

from wingbeat.cli import main


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_forces_json(capsys):
    code, out, _ = run(capsys, "forces", "--k-rot", "1.4e-3", "--psi0", "-15", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("mean_lift_N", "mean_thrust_N", "mean_lift_per_weight", "mean_thrust_per_weight",
                "psi_min_deg", "psi_max_deg"):
        assert isinstance(data[key], float)
    assert data["mean_thrust_per_weight"] > 0
    assert data["mean_lift_N"] / data["mean_lift_per_weight"] == pytest.approx(4e-3 * 9.81)


def test_set_changes_the_physics(capsys):
    _, a, _ = run(capsys, "forces", "--k-rot", "1.4e-3", "--psi0", "0", "--json")
    _, b, _ = run(capsys, "forces", "--k-rot", "1.4e-3", "--psi0", "0", "--json", "--set", "wing.J_psi=1.5e-8")
    assert json.loads(a)["mean_lift_N"] != json.loads(b)["mean_lift_N"]


def test_params_lists_every_dotted_name(capsys):
    code, out, _ = run(capsys, "params", "--preset", "mahjoubi2012-printed")
    assert code == 0
    assert "wing.J_psi" in out and "0.00015" in out and "kg m^2" in out
    for name in ("environment.rho", "stroke.phi_0_deg", "aero.C_N_max", "joint.A", "body.m_body"):
        assert name in out


def test_config_file_overrides_preset(tmp_path, capsys):
    cfg = tmp_path / "wing.toml"
    cfg.write_text("[wing]\nJ_psi = 2e-9\n")
    code, out, _ = run(capsys, "params", "--config", str(cfg))
    assert code == 0 and "2e-09" in out


def test_forcemap_and_plot(tmp_path, capsys):
    nc = tmp_path / "map.nc"
    code, _, _ = run(capsys, "forcemap", "--k-rot", "1e-3:3e-3:3", "--psi0", "-30:30:5", "--out", str(nc))
    assert code == 0
    ds = xr.load_dataset(nc)
    assert ds.mean_lift_per_weight.shape == (3, 5) and ds.psi0.attrs["units"] == "deg"
    assert list(ds.psi0.values) == [-30, -15, 0, 15, 30]
    code, _, _ = run(capsys, "plot", "forcemap", str(nc))
    assert code == 0
    assert (tmp_path / "fig09_forcemap.png").stat().st_size > 1000
    assert (tmp_path / "fig10_sections.png").stat().st_size > 1000


BAD = [
    (["forces", "--k-rot", "-1e-3", "--psi0", "0"], "--k-rot"),
    (["forces", "--k-rot", "0", "--psi0", "0"], "--k-rot"),
    (["forces", "--k-rot", "1e-3", "--psi0", "90"], "--psi0"),
    (["forces", "--k-rot", "1e-3", "--psi0", "-95"], "--psi0"),
    (["forces", "--k-rot", "abc", "--psi0", "0"], "--k-rot"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "wing.Jpsi=1"], "wing.Jpsi"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "wing.J_psi=abc"], "wing.J_psi"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "wing.J_psi=-1e-9"], "wing.J_psi"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "wing.J_psi=0"], "wing.J_psi"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "wing.R_W=0"], "wing.R_W"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--set", "body.m_body=-4e-3"], "body.m_body"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--preset", "nope"], "--preset"),
    (["forces", "--k-rot", "1e-3", "--psi0", "0", "--config", "/nonexistent.toml"], "--config"),
    (["forcemap", "--k-rot", "1e-3:2e-3", "--psi0", "0:0:1", "--out", "x.nc"], "--k-rot"),
    (["plot", "forcemap", "/nonexistent.nc"], "FILE"),
    (["fly", "target-seek", "--out", "x", "--impulse-torque", "0,0,0.01"], "--impulse-torque"),  # no blow to size
    (["fly", "perturbation", "--out", "x", "--impulse-torque", "0,abc,0"], "--impulse-torque"),
]


@pytest.mark.parametrize("args,field", BAD)
def test_bad_input_is_one_line_and_exit_2(capsys, args, field):
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in err


@pytest.mark.parametrize("text,field", [("[wing]\nJ_psi = 1e-9\nspan = 3\n", "wing.span"),
                                        ("[wingz]\nJ_psi = 1e-9\n", "wingz"),
                                        ("[wing\nJ_psi = ", "TOML"),
                                        ("[wing]\nJ_psi = 'heavy'\n", "wing.J_psi")])
def test_bad_config_file(tmp_path, capsys, text, field):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    code, _, err = run(capsys, "forces", "--k-rot", "1e-3", "--psi0", "0", "--config", str(cfg))
    assert code == 2 and len(err.strip().splitlines()) == 1 and field in err


def test_console_script_exit_status():
    """The real entry point, in a fresh process: no traceback, status 2."""
    proc = subprocess.run([sys.executable, "-m", "wingbeat", "forces", "--k-rot", "-1", "--psi0", "0"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr


EXIT = """
import atexit, sys, threading, time
from wingbeat.__main__ import run
atexit.register(lambda: print("atexit ran", flush=True))
threading.Thread(target=lambda: (time.sleep(0.3), print("thread done"))).start()
sys.argv = ["wingbeat", *sys.argv[1:]]
run()
"""


@pytest.mark.parametrize("argv, status", [(["forces", "--k-rot", "1.4e-3", "--psi0", "-15", "--json"], 0),
                                          (["forces", "--k-rot", "-1", "--psi0", "0"], 2)])
def test_the_quick_exit_keeps_what_a_normal_exit_does(argv, status):
    """The entry point skips the interpreter's teardown, but not the command's status, its output, a
    running thread or the atexit handlers."""
    proc = subprocess.run([sys.executable, "-c", EXIT, *argv], capture_output=True, text=True, timeout=300)
    assert proc.returncode == status, proc.stderr
    lines = proc.stdout.splitlines()
    assert "thread done" in lines and lines[-1] == "atexit ran"  # the thread was joined, then atexit ran
    if status == 0:
        assert json.loads(next(x for x in lines if x.startswith("{")))["mean_lift_N"] > 0


def test_divergence_exits_3_with_time_and_state(capsys, monkeypatch):
    """Forcing an unstable step (bypassing the automatic choice) must stop with when and where."""
    import wingbeat.analysis.forcemap as fm

    monkeypatch.setattr(fm, "stable_steps", lambda model, k_max, requested: requested)
    code, _, err = run(capsys, "forces", "--k-rot", "1e-3", "--psi0", "0",
                       "--set", "wing.J_psi=1e-11", "--set", "numerics.steps_per_cycle=16")
    assert code == 3
    assert "t = " in err and "state" in err and len(err.strip().splitlines()) == 1


def test_the_blow_is_sized_by_impulse_torque_and_warned_of_once(tmp_path, capsys):
    """--impulse-torque reaches the flight (Section 7.5's torque rolls the body 2 deg; the blow's force
    alone, in the horizontal plane, does not roll it), and a far-out value is warned of in one line."""
    rolls = []
    for torque in ([], ["--impulse-torque", "0,0,0"]):
        code, out, _ = run(capsys, "fly", "perturbation", "--duration", "1.2", "--json", "--out", str(tmp_path), *torque)
        assert code == 0
        rolls.append(json.loads(out)["max_abs_roll_deg"])
    assert rolls[0] > 1.0 and rolls[1] < 0.05
    code, _, err = run(capsys, "fly", "perturbation", "--duration", "0.1", "--out", str(tmp_path), "--impulse-torque", "0,0,1")
    assert code == 0 and len(err.strip().splitlines()) == 1 and err.startswith("wingbeat: warning: --impulse-torque: 1 N m")


def test_the_designs_fly_line_is_a_fly_command_with_the_designs_vehicle(tmp_path):
    """What `wingbeat design` prints to fly its vehicle parses as `wingbeat fly`, and names the same file and
    overrides (only parsed here: the flight itself is test_periodic's)."""
    import shlex

    import typer

    from wingbeat.cli import app, fly_command

    cfg = tmp_path / "my wing.toml"
    line = fly_command("wingbeat-physical", cfg, ["wing.R_W=0.088"], 48.14758752171607)
    argv = shlex.split(line)
    assert argv[:3] == ["wingbeat", "fly", "target-seek"]
    ctx = typer.main.get_command(app).commands["fly"].make_context("fly", argv[2:])  # raises on a missing --out
    assert ctx.params["config"] == cfg and ctx.params["set_"] == ["wing.R_W=0.088", "stroke.phi_0_deg=48.14758752171607"]
    assert ctx.params["preset"] == "wingbeat-physical" and ctx.params["controller"] == "periodic"
