"""The on-disk cache: a second process reuses the hover trim; compilations per CLI command are counted."""

import json
import os
import subprocess
import sys

import jax
import xarray as xr

# One process compiles a cycle average through the Python API, then runs the CLI's `forces`, then `fly`,
# counting every XLA compilation (those that JAX's persistent cache answers too: the count does not depend
# on the cache), the persistent cache's hits and every trim solve.
SCRIPT = """
import json, sys
import jax
import wingbeat
wingbeat.cache.COMPILE_TIME_MIN_S = 0.0  # every program kept, however fast this machine compiles it
hits = []
jax.monitoring.register_event_listener(
    lambda event, **kw: hits.append(event) if event == "/jax/compilation_cache/cache_hits" else None)
lift = jax.jit(lambda k: wingbeat.cycle_average(wingbeat.load_params(), k, 0.0).lift)(1.4e-3)  # before any trim
average_hits = len(hits)
from wingbeat.sim import trim as F
from wingbeat.cli import main
from wingbeat.params import load_params

CHANGE = "numerics.periodic_tol=2e-8"  # not the default preset, whose trim ships with the package
compiles, solves = [], []
jax.monitoring.register_event_duration_secs_listener(
    lambda event, secs, **kw: compiles.append(event) if event == "/jax/core/compile/backend_compile_duration" else None)
solve = F.solve_trim
F.solve_trim = lambda *a: solves.append(1) or solve(*a)
counts = {}
for name, argv in (("forces", ["forces", "--k-rot", "1.4e-3", "--psi0", "-15", "--json"]),
                   ("fly", ["fly", "hover-takeoff", "--duration", "0.2", "--out", sys.argv[1], "--set", CHANGE])):
    compiles.clear()
    assert main(argv) == 0
    counts[name] = len(compiles)
heavy = sorted(m for m in ("xarray", "dask", "scipy.integrate") if m in sys.modules)  # not needed on the path
trim = F._trim_json(F.setup(load_params(sets=[CHANGE])).trim)
print(json.dumps({"compiles": counts, "solves": len(solves), "trim": trim, "heavy": heavy, "average_hits": average_hits}))
"""


def _run(cache, out):
    env = {**os.environ, "WINGBEAT_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], env=env, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_second_process_reuses_the_trim_and_compiles_as_few(tmp_path):
    first = _run(tmp_path / "cache", tmp_path / "a")
    assert first["solves"] == 1 and list((tmp_path / "cache" / "trim").glob("*.json"))
    second = _run(tmp_path / "cache", tmp_path / "b")
    assert second["solves"] == 0  # read from the cache
    # a program compiled before anything asked for a trim is kept too (once, the cache was switched on by
    # the trim and force-map entry points only, and a script of cycle averages compiled them every run)
    assert first["average_hits"] == 0 and second["average_hits"] >= 1
    assert first["heavy"] == ["scipy.integrate"] and second["heavy"] == []  # the planform's integrals are cached too
    assert second["trim"] == first["trim"]  # every float, exactly: the second process reads the first's
    a, b = (xr.load_dataset(tmp_path / d / "trajectory.nc") for d in "ab")
    xr.testing.assert_identical(a.drop_attrs(), b.drop_attrs())  # one flight program, one machine: to the bit
    # forces: its periodic solve; fly: the trim solve, the flight's start (the controller's initial
    # state) and the one segment it is flown in
    assert first["compiles"] == {"forces": 1, "fly": 3}


def test_an_exported_flight_flies_bitwise_like_the_traced_one(params, monkeypatch, tmp_path):
    """The flight's segment kept in the cache (jax.export) flies the flight that one traced rollout
    does, and a change of the package's source makes a new entry rather than reusing the old one."""
    import numpy as np

    from wingbeat import cache
    from wingbeat.sim import scenarios
    from wingbeat.api import flight_setup

    monkeypatch.setenv("WINGBEAT_CACHE_DIR", str(tmp_path))
    s = flight_setup(params)
    sc = scenarios.make_scenario(name="hover-takeoff", duration_s=0.7)  # 71 ticks: three segments
    rec, _ = scenarios.fly(s, sc)
    ctrl = scenarios.paper_controller(s)
    traced = scenarios._compiled[(False, False)](scenarios.flight_plant(s, sc, paired_wings=True), ctrl, *scenarios._start(s),
                                                scenarios.flight_inputs(s, sc), scenarios.impulse(sc)).numpy()
    for a, b in zip(rec, traced):
        if isinstance(a, np.ndarray):
            # the exported segments, flown three times, against one traced rollout: two programs of the
            # same ticks.  Measured to the bit here; another CPU may fuse the two differently, and a
            # rounding difference grows less than 1e3-fold in 0.7 s of hover, hence 1e-12 of each scale
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(b).max())))
    assert len(list((tmp_path / "exported").glob("*.pickle"))) == 1
    monkeypatch.setattr(cache, "source_fingerprint", lambda: "edited")
    scenarios.fly(s, sc)
    assert len(list((tmp_path / "exported").glob("*.pickle"))) == 2


def test_exported_batches_fly_bitwise_like_traced_ones(params, monkeypatch, tmp_path):
    """A batch of flights kept in the cache (jax.export) flies one traced rollout's flights, and
    fly_batches' fixed-size batches (the last one padded) give each flight of its own batch, in order."""
    import numpy as np

    from wingbeat.sim import scenarios
    from wingbeat.api import flight_setup

    monkeypatch.setenv("WINGBEAT_CACHE_DIR", str(tmp_path))
    s = flight_setup(params)
    flights = [scenarios.make_scenario(name="hover-takeoff", duration_s=0.2, noise_pos_mm=1.0, seed=i) for i in range(3)]
    rec = scenarios.fly_batch(s, flights[:2], split=False)
    assert len(list((tmp_path / "exported").glob("*.pickle"))) == 1
    stack = lambda items: jax.tree_util.tree_map(lambda *a: np.stack(a), *items)  # noqa: E731
    traced = scenarios._compiled[(True, False)](
        scenarios.plant(s), scenarios.paper_controller(s), *scenarios._start(s),
        stack([scenarios.flight_inputs(s, sc) for sc in flights[:2]]), stack([scenarios.impulse(sc) for sc in flights[:2]]),
        None).numpy()
    last = scenarios.fly_batch(s, [flights[2], flights[0]], split=False)
    whole = scenarios.fly_batches(s, flights, 2)
    for a, b, c, d in zip(rec, traced, last, whole):
        if isinstance(a, np.ndarray):
            # segments against one traced rollout: two programs (see above); fly_batches against
            # fly_batch: one batch program, each flight in the same lane, to the bit
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(b).max())))
            assert np.array_equal(d, np.concatenate([a, c[:1]]))
    assert not np.array_equal(whole.position[0], whole.position[1])  # the seeds differ: the flights do


FORCES = """
import json, sys
from wingbeat.cli import main
main(["forces", "--k-rot", "1.4e-3", "--psi0", "-15", "--json", *sys.argv[1:]])
print(json.dumps("jax" in sys.modules))
"""


def test_the_same_forces_again_is_answered_from_the_cache_without_jax(tmp_path):
    env = {**os.environ, "WINGBEAT_CACHE_DIR": str(tmp_path)}

    def forces(*extra):
        done = subprocess.run([sys.executable, "-c", FORCES, *extra], env=env, capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        answer, jax_imported = done.stdout.strip().splitlines()
        return json.loads(answer), json.loads(jax_imported)

    first, second = forces(), forces()
    assert first[1] and not second[1] and first[0] == second[0]  # every float, exactly: read back from the cache
    other, solved = forces("--set", "wing.b_psi=6e-6")  # other parameters: solved, not the stored answer
    assert solved and other["mean_lift_N"] != first[0]["mean_lift_N"]
