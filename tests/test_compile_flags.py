"""The reproduction's and the suite's compiler settings (wingbeat/compile_flags.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import wingbeat
from wingbeat import cache
from wingbeat.compile_flags import QUICK, SUITE, XLA_DEFAULTS, optimising, quick_compile


def test_quick_compile_adds_its_flags_and_keeps_the_users(monkeypatch):
    jnp.zeros(1).block_until_ready()  # JAX started, under the suite's flags, before the variable changes
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true --xla_force_host_platform_device_count=3")
    assert not quick_compile()  # this process has computed already: only the processes it starts get them
    flags = os.environ["XLA_FLAGS"].split()
    assert flags[:2] == ["--xla_cpu_use_fusion_emitters=true", "--xla_force_host_platform_device_count=3"]
    assert flags[2:] == [f for f in QUICK if not f.startswith("--xla_cpu_use_fusion_emitters")]
    assert quick_compile()  # nothing left to add
    assert os.environ["XLA_FLAGS"].split() == flags


# every module of the package imported, then quick_compile(): it still applies (the import computed nothing)
IMPORT_ALL = """
import importlib, pkgutil
import wingbeat
from wingbeat.compile_flags import quick_compile
optional = ("wingbeat.__main__", "wingbeat.sim.sb3")  # the command line itself; Stable-Baselines3 (an extra)
names = [m.name for m in pkgutil.walk_packages(wingbeat.__path__, "wingbeat.") if m.name not in optional]
for name in names:
    importlib.import_module(name)
print(len(names), quick_compile())
"""


def test_importing_the_package_starts_no_jax_backend():
    """So quick_compile() may come after the imports (XLA reads its flags when JAX first computes):
    no module makes a JAX array when it is imported."""
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    done = subprocess.run([sys.executable, "-c", IMPORT_ALL], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    count, applied = done.stdout.split()
    assert int(count) > 40 and applied == "True"


def test_optimising_is_off_only_where_llvms_optimisation_is(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", " ".join(SUITE))
    assert not optimising()  # the suite's: the vectorised sine and cosine left out (physics.trig)
    for flags in (QUICK, ("--xla_backend_optimization_level=2",), ()):
        monkeypatch.setenv("XLA_FLAGS", " ".join(flags))
        assert optimising(), flags


def test_what_compiled_code_computed_is_cached_under_the_flags(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", "--xla_a=1 --xla_b=2")
    quick, shipped = cache.key("hover-trim"), cache.key("hover-trim", code=False)
    monkeypatch.setenv("XLA_FLAGS", "--xla_b=2 --xla_a=1")
    assert cache.key("hover-trim") == quick  # the same flags in another order
    monkeypatch.setenv("XLA_FLAGS", "--xla_b=2")
    assert cache.key("hover-trim") != quick
    assert cache.key("hover-trim", code=False) == shipped  # data shipped with the package: checked by the tests


def test_a_flight_compiled_with_xlas_defaults_agrees_to_rounding(params):
    """The suite runs under SUITE (conftest.py: QUICK and LLVM's optimisation off); the same program
    compiled with XLA's own settings, as users' flights are, gives the same flight to rounding.  1 nm and
    1e-9 rad: the two differ by about 1e-17 m here (other fusions round differently), far below what
    another CPU's rounding could reach."""
    assert set(SUITE) <= set(os.environ["XLA_FLAGS"].split())
    plant, trim, vehicle = wingbeat.hover(params)
    controller = wingbeat.get_controller("mahjoubi2012", params)
    start = wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3))
    inputs, impulse = wingbeat.inputs(params, "target-seek", duration_s=1.0)
    lowered = jax.jit(wingbeat.rollout).lower(plant, controller, start, inputs, impulse)
    suite = lowered.compile()(plant, controller, start, inputs, impulse)
    xla_defaults = lowered.compile(XLA_DEFAULTS)(plant, controller, start, inputs, impulse)
    assert np.ptp(np.asarray(suite.position[:, 0])) > 1e-3  # it flies somewhere
    np.testing.assert_allclose(suite.position, xla_defaults.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(suite.angles, xla_defaults.angles, rtol=0, atol=1e-9)


# a process that computes with the package, then compiles a program of its own
COMPILES_ONE = """
import jax, jax.numpy as jnp
import wingbeat.physics.wing  # the package computes: its compile log starts

@jax.jit
def doubled_sine(x):
    return 2 * jnp.sin(x)

print(float(doubled_sine(1.0)))
"""


def test_the_compile_log_times_each_programs_tracing_lowering_and_compiling(tmp_path):
    """$WINGBEAT_COMPILE_LOG: a line for each of the three stages of the program, from the process that
    ran it, under the current test; tools/compile_profile.py sums them by program and by test module."""
    log = tmp_path / "log.jsonl"
    env = {**os.environ, "WINGBEAT_COMPILE_LOG": str(log)}
    subprocess.run([sys.executable, "-c", COMPILES_ONE], env=env, check=True, capture_output=True)
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    mine = [r for r in rows if r["program"] in ("doubled_sine", "jit(doubled_sine)")]
    assert sorted(r["kind"] for r in mine) == ["compile", "lower", "trace"]
    assert all(r["seconds"] > 0 and r["pid"] != os.getpid() for r in mine)
    assert {r["test"] for r in rows} == {f"tests/{Path(__file__).name}::{test_the_compile_log_times_each_programs_tracing_lowering_and_compiling.__name__}"}
    profile = subprocess.run([sys.executable, str(Path(__file__).parents[1] / "tools" / "compile_profile.py"), str(log)],
                             check=True, capture_output=True, text=True).stdout
    total = sum(r["seconds"] for r in mine)
    assert f"{total:8.1f}  " in profile and "doubled_sine (1 compiles)" in profile
    assert f"{len(rows)} events from 1 processes" in profile
    # unset, nothing is written
    subprocess.run([sys.executable, "-c", COMPILES_ONE], env={k: v for k, v in env.items() if k != "WINGBEAT_COMPILE_LOG"},
                   check=True, capture_output=True)
    assert log.read_text().splitlines() == [json.dumps(r) for r in rows]


def test_wide_vectors_only_on_amds_avx512_never_beside_quick_nor_over_the_users_width(monkeypatch):
    from wingbeat import compile_flags as cf

    amd = "processor\t: 0\nvendor_id\t: AuthenticAMD\nflags\t\t: fpu avx2 avx512f avx512vl\n\nprocessor\t: 1\n"
    assert cf.full_speed_avx512(amd)
    assert not cf.full_speed_avx512(amd.replace("AuthenticAMD", "GenuineIntel"))  # several lower their clock
    assert not cf.full_speed_avx512(amd.replace(" avx512f", ""))
    assert not cf.full_speed_avx512("")
    monkeypatch.setattr(cf, "_backend_started", lambda: False)  # as in a process that has not computed yet
    monkeypatch.setattr(cf, "full_speed_avx512", lambda cpuinfo=None: True)
    monkeypatch.setattr(cf, "_added", [])
    devices = "--xla_force_host_platform_device_count=2"
    monkeypatch.setenv("XLA_FLAGS", devices)
    assert cf.wide_vectors() and os.environ["XLA_FLAGS"].split() == [devices, *cf.WIDE_VECTORS]
    assert not cf.wide_vectors() and os.environ["XLA_FLAGS"].split() == [devices, *cf.WIDE_VECTORS]  # once
    assert quick_compile() and os.environ["XLA_FLAGS"].split() == [devices, *QUICK]  # the report's: without them
    assert not cf.wide_vectors() and os.environ["XLA_FLAGS"].split() == [devices, *QUICK]
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_prefer_vector_width=256")  # the user's width, kept by both
    assert not cf.wide_vectors() and quick_compile()
    assert os.environ["XLA_FLAGS"].split() == ["--xla_cpu_prefer_vector_width=256", *QUICK]
