"""The public API: parameters, plug-in controllers, the plant's limits, and errors from Python."""

import json
import subprocess
import sys
import textwrap

import jax.numpy as jnp
import numpy as np
import pytest

import wingbeat
from wingbeat.cli import main


def test_bare_params_equal_the_default_preset():
    assert wingbeat.Params() == wingbeat.load_params() == wingbeat.load_params("mahjoubi2012")
    printed = wingbeat.load_params("mahjoubi2012-printed")
    assert printed.wing.J_psi == 1.5e-4 and printed.wing.b_psi == 1e-8  # Table 1 as printed (read from text: exact)


def test_overrides_by_dotted_name_are_validated():
    p = wingbeat.load_params(overrides={"wing.J_psi": 2e-9, "controller.rate_hz": 200})
    assert p.wing.J_psi == 2e-9 and p.controller.rate_hz == 200.0  # read from text: exact
    for bad, field in (({"wing.J_psi": -1.0}, "wing.J_psi"), ({"wing.nope": 1.0}, "wing.nope"),
                       ({"J_psi": 1.0}, "J_psi"), ({"body.m_body": "heavy"}, "body.m_body")):
        with pytest.raises(wingbeat.InputError, match=field.replace(".", r"\.")) as err:
            wingbeat.load_params(overrides=bad)
        assert "\n" not in str(err.value)


def test_import_wingbeat_loads_neither_jax_nor_gymnasium():
    code = "import sys, wingbeat; print(sorted(m for m in ('jax', 'gymnasium', 'xarray') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


class Constant:
    """Commands the same thing every tick (a controller with no gains)."""

    def __init__(self, command):
        self.command = command

    def init(self, trim, start):
        return jnp.zeros(())

    def step(self, state, measurement, reference):
        return state, self.command


def _constant_flights(k_rot):
    p = wingbeat.load_params()
    plant, trim, vehicle = wingbeat.hover(p)
    k_rot = jnp.full(2, k_rot) if jnp.ndim(k_rot) == 0 else k_rot
    cmd = wingbeat.Command(k_rot, trim.psi_0 + jnp.array([0.5, -0.5]), trim.beta + 1.0)
    ctrl = Constant(cmd)
    inputs, impulse = wingbeat.inputs(p, "hover-takeoff", duration_s=0.3)
    return wingbeat.rollout(plant, ctrl, wingbeat.flight_state(ctrl, vehicle, trim, jnp.zeros(3)), inputs, impulse), plant


def test_the_plant_enforces_the_actuator_limits():
    far, plant = _constant_flights(1.0)  # 1 N m/rad: far above k_max
    at_limit, _ = _constant_flights(plant.limits.k_max)
    lim = plant.limits
    # psi_0 +-0.5 rad and beta + 1 rad are beyond their limits too: clipped alike in both flights.  Equal to
    # the bit on any CPU: clipping is exact, and the rest is one program on the same numbers (tests/tolerances.py)
    np.testing.assert_array_equal(np.asarray(far.position), np.asarray(at_limit.position))
    assert float(far.command_k_rot.max()) == lim.k_max  # clipped: exact
    assert float(jnp.abs(far.command_psi_0).max()) == pytest.approx(lim.psi0_max)
    assert float(far.command_beta.max()) == pytest.approx(lim.beta_max)
    assert float(far.k_rot[-1].max()) <= lim.k_max  # after the lag too


def test_a_wrong_command_shape_is_one_clear_error():
    with pytest.raises(wingbeat.InputError, match=r"k_rot \(2,\)"):
        _constant_flights(jnp.full(3, 3e-3))


def test_cycle_average_with_plain_overrides_matches_load_params_and_forces():
    from wingbeat.analysis.forcemap import point_forces

    base = wingbeat.load_params()
    lighter = wingbeat.load_params(overrides={"wing.J_psi": 3e-10})
    a = wingbeat.cycle_average(base, 1.4e-3, -15.0, {"wing.J_psi": 3e-10})  # needs more steps than base's
    assert float(a.lift) == pytest.approx(point_forces(lighter, 1.4e-3, -15.0)["mean_lift_N"], rel=1e-8)
    with pytest.raises(wingbeat.InputError, match="wing.J_psi"):
        wingbeat.cycle_average(base, 1.4e-3, 0.0, {"wing.J_psi": -1e-9})
    with pytest.raises(wingbeat.InputError, match="overrides"):
        wingbeat.load_params(overrides="wing.J_psi=2e-9")


def test_cycle_average_refuses_an_unknown_parameter():
    with pytest.raises(wingbeat.InputError, match="body.m_body"):
        wingbeat.cycle_average(wingbeat.load_params(), 1.4e-3, 0.0, {"body.m_body": 1.0})
    with pytest.raises(wingbeat.InputError, match="psi0"):
        wingbeat.cycle_average(wingbeat.load_params(), 1.4e-3, 95.0)


USER_CONTROLLER = textwrap.dedent('''
    """A user's controller, outside the package: the paper's, with a hold on stiffness disabled."""
    import wingbeat


    def factory(params):
        return wingbeat.get_controller("mahjoubi2012", params)


    def not_a_controller(params):
        return 42


    def broken(params):
        raise RuntimeError("no gains given")


    class Branching:
        def init(self, trim, start):
            return trim

        def step(self, state, measurement, reference):
            if measurement.position[2] > 0.5:  # a Python branch on a traced value
                pass
            return state, state


    class Growing:
        def init(self, trim, start):
            return {"trim": trim}

        def step(self, state, measurement, reference):
            return {**state, "extra": 1.0}, state["trim"]


    def branching(params):
        return Branching()


    def growing(params):
        return Growing()
''')


@pytest.fixture()
def user_module(tmp_path, monkeypatch):
    (tmp_path / "my_controllers.py").write_text(USER_CONTROLLER)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_a_user_controller_flies_from_the_command_line_and_python(user_module, capsys):
    out = user_module / "flight"
    code = main(["fly", "target-seek", "--duration", "1.2", "--controller", "my_controllers:factory",
                 "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["controller"] == "mahjoubi2012" and (out / "figure.png").is_file()
    via_python = wingbeat.fly(wingbeat.load_params(), "target-seek", controller="my_controllers:factory",
                              duration_s=1.2)
    # the same flight program on the same machine, and JSON keeps every float: equal to the bit
    assert via_python.summary["final_position_m"] == summary["final_position_m"]


@pytest.mark.parametrize("spec, words", [
    ("nowhere_module:factory", "cannot import module 'nowhere_module'"),
    ("my_controllers:missing", "has no function 'missing'"),
    ("my_controllers:not_a_controller", "no init(trim, start)"),
    ("my_controllers:broken", "no gains given"),
    ("pid", "unknown controller 'pid'"),
    ("my_controllers:branching", "no Python branching"),
    ("my_controllers:growing", "same structure"),
])
def test_a_bad_controller_is_one_line_and_exit_2(user_module, capsys, spec, words):
    assert main(["fly", "hover-takeoff", "--controller", spec, "--out", str(user_module / "f")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "controller" in err and words in err and "Traceback" not in err
    with pytest.raises(wingbeat.InputError, match="controller"):
        wingbeat.fly(wingbeat.load_params(), "hover-takeoff", controller=spec, duration_s=0.2)


def test_a_class_instead_of_a_controller_is_one_clear_error(user_module):
    import my_controllers

    with pytest.raises(wingbeat.InputError, match="pass the controller itself"):
        wingbeat.get_controller(my_controllers.Branching, wingbeat.load_params())


def test_a_changed_controller_is_a_different_study(user_module, capsys):
    args = ["study", "noise", "--noise-pos", "0", "--noise-ang", "0", "--runs", "1", "--duration", "0.3",
            "--chunk-size", "1", "--controller", "my_controllers:factory", "--out", str(user_module / "st")]
    assert main(args) == 0
    assert main(args) == 0  # the same study: resumed, nothing to do
    source = user_module / "my_controllers.py"
    source.write_text(source.read_text() + "\nGAIN = 2.0  # the user edits the controller\n")
    sys.modules.pop("my_controllers", None)
    capsys.readouterr()
    assert main(args) == 2
    assert "different study" in capsys.readouterr().err
