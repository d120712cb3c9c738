"""wingbeat benchmarks (`make bench`): each against a baseline timed in the same run.

Force map: the full 101 x 61 grid (k_rot 1e-4..2e-2 N m/rad, log-spaced; psi_0 -45..45 deg) of
periodic-steady-state cycle averages, after compilation, against scipy's solve_ivp (RK45) of the
same Eq 29 on a few points, run for 20 stroke cycles with max_step = T/200 as in DESIGN.md.

Flight: a 6 s target-seek flight after compilation (real-time factor), in this process and in a
fresh one with one CPU device as `wingbeat fly` has, and 256 such flights with noise batched with
vmap, on one device and split over two CPU devices; the baseline is the same
vehicle integrated open loop by scipy's solve_ivp calling wingbeat's compiled right-hand side
(the coupled one, ``vehicle.derivative``).

Precision: 1024 batched target seeks and 1024 environments in float32 against float64, and 256 flights
of wingbeat-physical under its periodic LQG (``--precision``).

Averaged model: batched noisy target seeks on the stroke-averaged vehicle (wingbeat.analysis.averaged) against
the full model in the same run, per CPU-second.

Whole processes: `wingbeat --help`, `params`, `forces --json`, `fly target-seek` (the default
preset, whose trim ships with the package, and a parameter set whose trim is solved when cold) and
`wingbeat reproduce` (unless ``--no-reproduce``) as a person at the keyboard runs them, with the
cache folder cold and warm, against `python -c "import jax"`.  ``--processes`` runs only these,
``--flight`` only the flights.
"""

from __future__ import annotations

import os

# two CPU devices for the batched flights (must precede the first JAX import)
os.environ.setdefault("XLA_FLAGS", "--xla_force_host_platform_device_count=2")


import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np
from scipy.integrate import solve_ivp  # noqa: E402

from wingbeat.analysis.forcemap import force_map  # noqa: E402
from wingbeat.params import load_params  # noqa: E402
from wingbeat.physics.wing import periodic_state_batch_jit, stable_steps, wing_model  # noqa: E402


def best_of(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def scipy_point(model, k, psi0, cycles=20):
    """The plain baseline: solve_ivp over `cycles` stroke cycles, mean lift over the last one.

    Its right-hand side restates wingbeat.physics.aero.wing_forces in plain floats (a JAX call per
    right-hand side would time JAX's dispatch, not the integrator).
    """
    m = model
    period = 2 * math.pi / m.omega
    sin_cut = math.sin(m.C_T_cutoff)

    def rhs(t, y):
        psi, dpsi = y[0], y[1]
        rate = -m.phi_0 * m.omega * math.sin(m.omega * t)
        s, c = math.sin(psi), math.cos(psi)
        sin_a, cos_a = abs(c), abs(s)
        dyn = rate * abs(rate)
        f_n = -m.K_trs * m.C_N_max * sin_a * dyn * math.copysign(1.0, c) - m.K_rot * abs(rate) * dpsi
        c_t = m.C_T_max * (cos_a**2 - sin_a**2) ** 2 if sin_a <= sin_cut else 0.0
        f_t = -m.K_trs * c_t * dyn * (math.copysign(1.0, s) if s != 0 else 0.0)
        acc = (m.z_cop * f_n - m.b * dpsi - k * (psi - psi0)) / m.J
        return [dpsi, acc, f_n * s - f_t * c]

    sol = solve_ivp(rhs, (0, cycles * period), [psi0, 0.0, 0.0], max_step=period / 200, rtol=1e-8, atol=1e-10,
                    t_eval=[(cycles - 1) * period, cycles * period])
    return (sol.y[2, 1] - sol.y[2, 0]) / period


def bench_force_map():
    params = load_params()
    model = wing_model(params)
    ks, ps = np.geomspace(1e-4, 2e-2, 101), np.linspace(-45, 45, 61)
    n = len(ks) * len(ps)

    t = time.perf_counter()
    ds = force_map(params, ks, ps, progress=False)
    first = time.perf_counter() - t
    steady = best_of(lambda: force_map(params, ks, ps, progress=False))

    # The same grid as one vmapped call, no chunking (what the chunks cost in progress reporting).
    steps = stable_steps(model, ks.max(), params.numerics.steps_per_cycle)
    kk, pp = np.meshgrid(ks, np.radians(ps), indexing="ij")
    kw = dict(steps=steps, max_cycles=params.numerics.max_cycles, tol=params.numerics.periodic_tol)
    t = time.perf_counter()
    periodic_state_batch_jit(model, kk, pp, **kw).mean_lift.block_until_ready()
    one_first = time.perf_counter() - t
    one_call = best_of(lambda: periodic_state_batch_jit(model, kk, pp, **kw).mean_lift.block_until_ready())

    sample = [(1.4e-3, 0.0), (1.4e-3, -15.0), (5e-3, 30.0)]
    t = time.perf_counter()
    lifts = [scipy_point(model, k, math.radians(p)) / params.weight for k, p in sample]
    baseline = (time.perf_counter() - t) / len(sample)
    ours = [float(force_map(params, [k], [p], progress=False).mean_lift_per_weight[0, 0]) for k, p in sample]
    agreement = max(abs(a - b) for a, b in zip(lifts, ours))

    cycles = ds.cycles.values
    print("force map 101 x 61 (default preset mahjoubi2012)")
    print(f"  RK4 steps per cycle           {steps}")
    print(f"  cycles to periodic            median {np.median(cycles):.0f}, max {cycles.max()}")
    print(f"  first call (compile + run)    {first:8.3f} s   -> compile ~ {first - steady:.2f} s")
    print(f"  whole map, compiled           {steady:8.3f} s   ({steady / n * 1e6:.1f} us per point)")
    print(f"  one vmapped call, compiled    {one_call:8.3f} s   (first call {one_first:.2f} s)")
    print(f"  scipy solve_ivp baseline      {baseline:8.3f} s per point (20 cycles, max_step T/200)")
    print(f"  baseline vs wingbeat lift     max difference {agreement:.1e} body weights")
    print(f"  speed-up per point            {baseline / (steady / n):,.0f} x")
    print(f"  baseline for the whole map    {baseline * n / 3600:.1f} h (extrapolated)")


def scipy_flight_seconds(setup, simulated=0.2):
    """Baseline: solve_ivp (RK45) of the open-loop trimmed vehicle, calling wingbeat's jitted derivative."""
    import jax
    import jax.numpy as jnp

    from wingbeat.sim import trim as F
    from wingbeat.physics.vehicle import derivative, flatten

    vehicle = F.initial_vehicle(setup, (0.0, 0.0, 0.0))
    cmd = F.hover_command(setup)
    y0, tree = jax.tree_util.tree_flatten(flatten(vehicle))
    zero = (0.0, 0.0, 0.0)
    rhs_jit = jax.jit(lambda t, y: jnp.stack(jax.tree_util.tree_leaves(
        derivative(setup.vehicle, t, jax.tree_util.tree_unflatten(tree, list(y)), cmd, zero, zero))))
    rhs = lambda t, y: np.asarray(rhs_jit(t, jnp.asarray(y)))  # noqa: E731
    rhs(0.0, np.asarray(y0, float))
    t = time.perf_counter()
    sol = solve_ivp(rhs, (0, simulated), np.asarray(y0, float), rtol=1e-8, atol=1e-10, max_step=0.04 / 200)
    return (time.perf_counter() - t) / simulated, sol.nfev


def integrator_seconds(setup, strokes=150):
    """6 s of open-loop hover, compiled: the flights' multirate step against classical RK4 of the
    whole coupled vehicle at the wing model's stable step (what the flights used before)."""
    import jax
    import jax.numpy as jnp
    from jax import lax

    from wingbeat.sim import trim as F
    from wingbeat.physics.vehicle import flatten, multirate_step, rk4_step
    from wingbeat.physics.wing import stable_steps

    vehicle = F.initial_vehicle(setup, (0.0, 0.0, 0.0))
    cmd, vm, period = F.hover_command(setup), setup.vehicle, setup.samples * setup.controller.dt
    h_body = setup.controller.dt / setup.steps_per_tick
    coupled_steps = stable_steps(vm.wing, setup.controller.k_max, 16)
    h_rk4 = period / coupled_steps

    multirate = jax.jit(lambda st: lax.scan(
        lambda x, i: (multirate_step(vm, i * h_body, x, h_body, setup.substeps, cmd), None), st,
        jnp.arange(strokes * setup.samples * setup.steps_per_tick))[0])
    coupled = jax.jit(lambda st: lax.scan(lambda x, i: (rk4_step(vm, i * h_rk4, x, h_rk4, cmd), None), st,
                                          jnp.arange(strokes * coupled_steps))[0])
    out = {}
    for name, fn in (("multirate", multirate), ("coupled", coupled)):
        run = lambda: jax.block_until_ready(fn(flatten(vehicle)))  # noqa: E731
        run()
        out[name] = best_of(run)
    return out["multirate"], out["coupled"], coupled_steps


# one flight in a fresh process (one CPU device, as a user's shell has): the best of 15 after the compile
HOT_FLIGHT = """
from wingbeat.sim import trim as F, scenarios as S
from wingbeat.params import load_params
setup, sc = F.setup(load_params()), S.make_scenario(name="target-seek")
S.fly(setup, sc)
print(min(S.fly(setup, sc)[1] for _ in range(15)))
"""


ONE_CORE = """
import json, os, sys, time
os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core: XLA:CPU then runs no task of its own beside
from wingbeat.params import load_params, with_dotted
from wingbeat.sim import trim as F, scenarios as S
n, dotted, fields, single = int(sys.argv[1]), json.loads(sys.argv[2]), json.loads(sys.argv[3]), sys.argv[4] == "1"
setup = F.setup(with_dotted(load_params(), dotted))


def cpu_seconds(run, repeats=2):
    run()  # compile
    cpu = []
    for _ in range(repeats):
        c = time.process_time()
        run()
        cpu.append(time.process_time() - c)
    return min(cpu)


one = S.make_scenario(name="target-seek", **fields)
batch = [S.make_scenario(name="target-seek", seed=i, **fields) for i in range(n)]
print(cpu_seconds(lambda: S.fly(setup, one), 5) if single else 0.0, cpu_seconds(lambda: S.fly_batch(setup, batch)))
"""


def one_core_seconds(n: int, dotted: dict | None = None, single: bool = False, env: dict | None = None,
                     **fields) -> tuple[float, float]:
    """CPU seconds of one 6 s seek (if ``single``; else 0) and of ``n`` batched ones, the default preset with
    ``dotted`` overrides and the scenario ``fields``, in a process held to one core and one JAX device: a
    measure that neither the other core's load nor XLA:CPU's spreading of kernels over both moves.
    Its environment is this one's without $XLA_FLAGS (XLA's defaults, and wingbeat's wide vectors where they
    apply), updated with ``env``."""
    env = {**{k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}, **(env or {})}
    args = [str(n), json.dumps(dotted or {}), json.dumps(fields), "1" if single else "0"]
    done = subprocess.run([sys.executable, "-c", ONE_CORE, *args], env=env, capture_output=True, text=True, check=True)
    one, many = map(float, done.stdout.split()[-2:])
    return one, many


def hot_flight_seconds() -> float:
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    done = subprocess.run([sys.executable, "-c", HOT_FLIGHT], env=env, capture_output=True, text=True, check=True)
    return float(done.stdout.split()[-1])


def bench_flight():
    import jax

    from wingbeat.sim import trim as F
    from wingbeat.sim import scenarios as S

    params = load_params()
    setup = F.setup(params)
    scenario = S.make_scenario(name="target-seek")
    t = time.perf_counter()
    S.fly(setup, scenario)
    first = time.perf_counter() - t
    single = best_of(lambda: S.fly(setup, scenario))
    baseline, nfev = scipy_flight_seconds(setup)
    multirate, coupled, coupled_steps = integrator_seconds(setup)

    n = 256
    batch = [S.make_scenario(name="target-seek", noise_pos_mm=2, noise_ang_deg=1, seed=i) for i in range(n)]
    S.fly_batch(setup, batch)  # compile, sharded over the devices
    sharded = best_of(lambda: S.fly_batch(setup, batch), repeats=2)
    # the same on one device
    S.fly_batch(setup, batch, split=False)
    one_device = best_of(lambda: S.fly_batch(setup, batch, split=False), repeats=2)

    # the same batch with the wing substeps unrolled (Plant.unrolled_substeps, the other compiled form)
    scanned_plant = S.flight_plant
    S.flight_plant = lambda *a, **k: dataclasses.replace(scanned_plant(*a, **k), unrolled_substeps=True)
    try:
        t = time.perf_counter()
        S.fly_batch(setup, batch, split=False)
        unrolled_first = time.perf_counter() - t
        unrolled = best_of(lambda: S.fly_batch(setup, batch, split=False), repeats=2)
    finally:
        S.flight_plant = scanned_plant
    t = time.perf_counter()
    S.fly_batch(setup, batch[:-2])  # a new shape: compiled again, scanned
    scanned_first = time.perf_counter() - t

    steps = F.step_sizes(setup)
    print("flight: 6 s target-seek (default preset)")
    print(f"  RK4 steps (multirate)         wing pitch {steps['step_s'] * 1e6:.0f} us ({steps['steps_per_cycle']} per stroke), "
          f"body {steps['body_step_s'] * 1e6:.0f} us ({steps['body_steps_per_cycle']} per stroke)")
    print(f"  first call (compile + run)    {first:8.3f} s")
    print(f"  one flight, compiled          {single * 1e3:8.1f} ms   -> {6 / single:,.0f} x real time (this process: "
          f"{len(jax.devices())} CPU devices)")
    hot = hot_flight_seconds()
    print(f"  one flight, fresh process     {hot * 1e3:8.1f} ms   -> {6 / hot:,.0f} x real time (goal >= 200 x: "
          f"{_met(6 / hot >= 200)}; one CPU device, as `wingbeat fly` runs it)")
    print(f"  scipy solve_ivp baseline      {baseline:8.2f} s per simulated s, open loop ({nfev} rhs calls in 0.2 s)"
          f"   -> wingbeat {baseline * 6 / single:,.0f} x faster")
    print(f"  integrator alone, 6 s hover   {multirate * 1e3:8.1f} ms   against classical RK4 of the coupled vehicle at "
          f"{coupled_steps} steps per stroke {coupled * 1e3:.1f} ms -> {coupled / multirate:.1f} x")
    print(f"  {n} flights, vmap, 1 device   {one_device:8.2f} s   -> {n * 6 / one_device:,.0f} vehicle-s per s")
    print(f"  {n} flights, vmap, {len(jax.devices())} devices  {sharded:8.2f} s   -> {n * 6 / sharded:,.0f} vehicle-s per s")
    print(f"  {n} flights, unrolled substeps {unrolled:7.2f} s   -> {n * 6 / unrolled:,.0f} vehicle-s per s, 1 device "
          f"({one_device / unrolled:.2f} x the scanned; first call {unrolled_first:.1f} s against the scanned's "
          f"{scanned_first:.1f} s)")


def bench_moving_air(n=256):
    """What body-relative blade elements and Dryden turbulence cost, against today's flight, same run.

    Each row in its own process held to one core (:func:`one_core_seconds`): unpinned, XLA:CPU spreads a
    single device's kernels over both cores and the ratios moved by 20 points between runs."""
    body_relative = {"aero.body_relative": True}
    variants = [("paper's wings, still air (baseline)", {}, {}),
                ("paper's wings, turbulence 0.3 m/s", {}, {"turbulence_m_s": 0.3}),
                ("body-relative wings, still air", body_relative, {}),
                ("body-relative wings, turbulence", body_relative, {"turbulence_m_s": 0.3}),
                ("body-relative, 2 span nodes, still air", {**body_relative, "numerics.span_nodes": 2}, {})]
    print(f"moving air: 6 s target-seek, one flight and {n} flights (vmap), default preset, CPU s on one core "
          f"(goals: body-relative +30 %, with turbulence +60 %)")
    base = None
    for label, dotted, fields in variants:
        single, many = one_core_seconds(n, dotted, single=True, **fields)
        base = base or (single, many)
        print(f"  {label:40s} {single * 1e3:7.1f} ms ({single / base[0] - 1:+.0%})   {n}: {many:6.2f} s "
              f"({many / base[1] - 1:+.0%})")


def bench_vector_width(n=256, rounds=3):
    """XLA:CPU's 256-bit vectors against the 512-bit ones that wingbeat asks for on AMD's AVX-512 CPUs
    (compile_flags.wide_vectors), alternating, same run, one core, caches off."""
    from wingbeat.compile_flags import full_speed_avx512

    print(f"vector width: {n} batched 6 s seeks, CPU s on one core, caches off "
          f"(this CPU {'is' if full_speed_avx512() else 'is not'} one that wingbeat gives 512-bit vectors)")
    rows = (("paper's wings", {}, {}), ("body-relative wings", {"aero.body_relative": True}, {}),
            ("body-relative, turbulence", {"aero.body_relative": True}, {"turbulence_m_s": 0.3}))
    for label, dotted, fields in rows:
        times = {256: [], 512: []}
        for _ in range(rounds):
            for width in times:  # caches off, JAX's too: no executable of the other width reused
                env = {"XLA_FLAGS": f"--xla_cpu_prefer_vector_width={width}", "WINGBEAT_CACHE_DIR": "off"}
                times[width].append(one_core_seconds(n, dotted, env=env, **fields)[1])
        narrow, wide = min(times[256]), min(times[512])
        print(f"  {label:28s} 256-bit {narrow:6.2f} s   512-bit {wide:6.2f} s   ({wide / narrow - 1:+.0%})")


def bench_physical(n=256):
    """The periodic design on a new vehicle (trim placement + LQG, compiled programs shared) and its
    flights' cost against the paper's controller on the same vehicle, same run (issue 23)."""
    from wingbeat.control.periodic import design, place_trim
    from wingbeat.params import load_params as lp
    from wingbeat.sim import scenarios as S
    from wingbeat.sim.trim import flight_setup

    print("physical vehicle: the periodic design (wingbeat-physical, then a new variant) and a 6 s target seek")
    for label, sets in (("wingbeat-physical", []), ("new variant: m_body x 0.9", ["body.m_body=3.59e-3"])):
        begin = time.perf_counter()
        placed = place_trim(lp("wingbeat-physical", sets=sets)).params
        d = design(placed)
        print(f"  design, {label:30s} {time.perf_counter() - begin:6.1f} s (placement + orbit + tick maps + Riccati)")
    s = flight_setup(placed)
    one = S.make_scenario(name="target-seek")
    batch = [S.make_scenario(name="target-seek", seed=i) for i in range(n)]
    times = {}
    for name, ctrl in (("paper's controller (baseline)", S.paper_controller(s)), ("periodic LQG", d.controller)):
        S.fly(s, one, ctrl)
        S.fly_batch(s, batch, split=False, controller=ctrl)
        times[name] = (best_of(lambda: S.fly(s, one, ctrl)),
                       best_of(lambda: S.fly_batch(s, batch, split=False, controller=ctrl), 2))
    (base, *_), (single, many) = times.values(), times["periodic LQG"]
    for name, (t1, tn) in times.items():
        print(f"  {name:32s} one {t1 * 1e3:7.1f} ms ({t1 / base[0]:.2f}x)   {n}: {tn:6.2f} s ({tn / base[1]:.2f}x)")
    print(f"  periodic flight within 1.5x of the paper controller's: {_met(single <= 1.5 * base[0] and many <= 1.5 * base[1])}")


def bench_compile(n=64):
    """Compiling against running, under XLA's defaults, compile_flags.QUICK (what `wingbeat reproduce`
    uses) and compile_flags.SUITE (the tests'), the same programs in one run: a 1 s flight of the paper's
    vehicle, and a batch of wingbeat-physical under its periodic LQG.  Each compiled once (the compile
    caches off)."""
    import jax
    import jax.numpy as jnp

    import wingbeat
    from wingbeat.compile_flags import QUICK_OPTIONS, SUITE_OPTIONS, XLA_DEFAULTS

    print(f"compile: XLA's defaults against QUICK ({', '.join(QUICK_OPTIONS)}) and SUITE (QUICK, "
          "xla_backend_optimization_level=0), 1 s target seeks, one compile each")
    jax.config.update("jax_enable_compilation_cache", False)
    for label, preset, name, batch in (("paper's wings, one flight", "mahjoubi2012", "mahjoubi2012", 0),
                                       (f"wingbeat-physical, {n} flights", "wingbeat-physical", "periodic", n)):
        params = wingbeat.load_params(preset)
        plant, trim, vehicle = wingbeat.hover(params)
        controller = wingbeat.get_controller(name, params)
        start = wingbeat.flight_state(controller, vehicle, trim, jnp.zeros(3))
        inputs, impulse = wingbeat.inputs(params, "target-seek", duration_s=1.0)
        fly = wingbeat.rollout
        if batch:
            fly = jax.vmap(wingbeat.rollout, in_axes=(None, None, None, 0, None))
            inputs = jax.tree_util.tree_map(lambda a: jnp.stack([a] * batch), inputs)
        args = (plant, controller, start, inputs, impulse)
        lowered = jax.jit(fly).lower(*args)
        for setting, options in (("XLA defaults", XLA_DEFAULTS), ("QUICK", {**XLA_DEFAULTS, **QUICK_OPTIONS}),
                                 ("SUITE", SUITE_OPTIONS)):
            begin = time.perf_counter()
            compiled = lowered.compile(options)
            compiling = time.perf_counter() - begin
            jax.block_until_ready(compiled(*args))
            running = best_of(lambda: jax.block_until_ready(compiled(*args)))
            print(f"  {label:30s} {setting:12s} compile {compiling:5.2f} s   run {running * 1e3:7.1f} ms")
    jax.config.update("jax_enable_compilation_cache", True)


def bench_waveforms(n=256):
    """What a general (per-wing, split-cycle) stroke costs against the shared sinusoid, same run.

    The same 6 s target seek under the paper's controller, on the general code path with split 0.5:
    the same flight to rounding.  Configured: the parameters' per-wing strokes (``VehicleModel.strokes``,
    shared by a batch); commanded: the split-cycle vehicle's per-flight stroke state, held."""
    import numpy as np

    from wingbeat.sim import trim as F
    from wingbeat.sim import scenarios as S

    params = load_params()
    setup = F.setup(params)
    a = setup.vehicle.wing.phi_0
    configured = setup._replace(vehicle=setup.vehicle._replace(strokes=((a, 0.5), (a, 0.5))))
    state = setup.trim.state
    commanded = setup._replace(trim=setup.trim._replace(state=state._replace(amplitude=np.full(2, a), split=np.full(2, 0.5))))
    sc = S.make_scenario(name="target-seek")
    batch = [S.make_scenario(name="target-seek", seed=i) for i in range(n)]
    print(f"stroke waveforms: 6 s target-seek, one flight and {n} flights (vmap, 1 device), default preset")
    base = None
    for label, s in (("shared sinusoid (baseline)", setup), ("configured per-wing waveform, split 0.5", configured),
                     ("per-flight stroke state (split-cycle), held", commanded)):
        rec, _ = S.fly(s, sc)
        single = best_of(lambda: S.fly(s, sc))
        S.fly_batch(s, batch, split=False)
        many = best_of(lambda: S.fly_batch(s, batch, split=False), repeats=2)
        if base is None:
            base, reference = (single, many), rec
        gap = float(np.abs(rec.position - reference.position).max())
        print(f"  {label:40s} {single * 1e3:7.1f} ms ({single / base[0] - 1:+.0%})   {n}: {many:6.2f} s "
              f"({many / base[1] - 1:+.0%}; goal within +20 %)   position differs by {gap:.1e} m")


def bench_precision(n=1024, n_physical=256):
    """float32 against float64 (numerics.precision), same run: 1024 batched 6 s target seeks (paper's wings),
    256 on wingbeat-physical under its designed controller (body-relative wings), and 1024 envs stepped
    (issue 25's goals: 2,000 simulated s per CPU-s in float64, 4,000 in float32; 100,000 env steps/s)."""
    import jax
    import jax.numpy as jnp

    import wingbeat
    from wingbeat.params import with_overrides
    from wingbeat.sim import scenarios as S
    from wingbeat.sim.envs import FlightEnv

    def cpu_and_wall(fn):
        c, t = time.process_time(), time.perf_counter()
        fn()
        return time.process_time() - c, time.perf_counter() - t

    def batches(params, count, controller=None):
        setup = wingbeat.flight_setup(params)
        batch = [S.make_scenario(name="target-seek", noise_pos_mm=2, noise_ang_deg=1, seed=i) for i in range(count)]
        rec = S.fly_batch(setup, batch, controller=controller)  # compile
        cpu, wall = min(cpu_and_wall(lambda: S.fly_batch(setup, batch, controller=controller)) for _ in range(2))
        return cpu, wall, rec

    def in_precision(params, precision):
        return with_overrides(params, numerics={"precision": precision})

    print(f"precision: float64 against float32, 6 s target seeks (2 mm / 1 deg noise), {len(jax.devices())} CPU devices")
    physical, design = wingbeat.design_periodic(load_params("wingbeat-physical"))
    paper = {}  # the paper's wings' simulated s per CPU-s (and per wall s), for the ratio to crazyflow's
    rows = (("paper's wings", load_params(), n, None), ("wingbeat-physical, periodic LQG", physical, n_physical,
                                                        design.controller))
    for label, params, count, ctrl in rows:
        out = {p: batches(in_precision(params, p), count, ctrl) for p in ("float64", "float32")}
        wide, narrow = out["float64"][2], out["float32"][2]
        apart = np.linalg.norm(wide.position - narrow.position, axis=-1).max(axis=1)
        arrived = [float((np.linalg.norm(r.position[:, -1] - 1.0, axis=-1) < 0.05).mean()) for r in (wide, narrow)]
        for p, (cpu, wall, _) in out.items():
            rate = count * 6.0 / cpu
            goal = "" if label != "paper's wings" else (
                f"   goal {2000 if p == 'float64' else 4000:,}: {_met(rate >= (2000 if p == 'float64' else 4000))}")
            print(f"  {label:32s} {count} flights, {p}  {wall:6.2f} s wall, {cpu:6.2f} s CPU -> "
                  f"{rate:7,.0f} simulated s per CPU-s{goal}")
            if label == "paper's wings":  # the same batch on one core (with two devices XLA:CPU's runtime costs more CPU)
                paper[p] = (rate, count * 6.0 / wall)
                rate = count * 6.0 / one_core_seconds(count, {"numerics.precision": p}, noise_pos_mm=2, noise_ang_deg=1)[1]
                paper[p, "one core"] = rate
                print(f"  {label:32s} {count} flights, {p}  on one core, one device      -> {rate:7,.0f} simulated s per CPU-s"
                      f"   goal {2000 if p == 'float64' else 4000:,}: {_met(rate >= (2000 if p == 'float64' else 4000))}")
        print(f"  {label:32s} float32: {out['float64'][1] / out['float32'][1]:.2f} x float64's speed; "
              f"{(apart < 1e-3).sum()} of {count} flights within 1 mm of float64's (median {np.median(apart) * 1e3:.3f} mm); "
              f"within 5 cm of the target at 6 s: {arrived[0]:.1%} float64, {arrived[1]:.1%} float32")
    for p in ("float64", "float32"):
        env = FlightEnv(in_precision(load_params(), p), "hover", duration_s=600.0)
        # batch=n: divided among the devices, as the vector envs do (FlightEnv.jit); None: on the first one
        for batch, where in ((None, "1 device"), (n, f"{len(jax.devices())} devices")):
            state, _ = env.jit(jax.vmap(env.reset), batch)(jax.random.split(jax.random.PRNGKey(0), n))
            step, actions = env.jit(env.vector_step, batch), jnp.zeros((n, 5))
            state = jax.block_until_ready(step(state, actions)[0])

            def run(s=state, step=step):
                for _ in range(20):
                    s = step(s, actions)[0]
                jax.block_until_ready(s)

            rate = 20 * n / best_of(run, repeats=2)
            print(f"  {n} envs, functional vector_step, {p}, {where:9s} {rate:10,.0f} steps/s   "
                  f"goal 100,000: {_met(rate >= 100_000)}")
    crazyflow = os.environ.get("WINGBEAT_BENCH_CRAZYFLOW_PYTHON")
    if not crazyflow:
        print("  crazyflow: not run (set WINGBEAT_BENCH_CRAZYFLOW_PYTHON to a Python with crazyflow installed; "
              "crazyflow 0.4.0 requires jax != 0.10.2, so not beside wingbeat)")
        return
    import json
    import tempfile

    own = {k: v for k, v in os.environ.items() if k not in ("JAX_ENABLE_X64", "XLA_FLAGS")}  # its defaults: float32
    done = subprocess.run([crazyflow, str(Path(__file__).with_name("crazyflow_rate.py")), str(n), "200"],
                          capture_output=True, text=True, env=own, cwd=tempfile.gettempdir())  # MuJoCo's log file there
    if done.returncode:
        print(f"  crazyflow: failed ({done.stderr.strip().splitlines()[-1] if done.stderr.strip() else done.returncode})")
        return
    cf = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"  crazyflow {cf['crazyflow']} (jax {cf['jax']}, {cf['dtype']}, Euler at 500 Hz), {n} quadrotors: "
          f"{cf['steps_per_s']:,.0f} vehicle-steps/s (10 ms), {cf['sim_s_per_cpu_s']:,.0f} simulated s per CPU-s")
    per_cpu, per_wall = cf["sim_s_per_cpu_s"], cf["steps_per_s"] * 0.01
    print("  wingbeat (paper's wings, 1024) / crazyflow (1024): "
          + ", ".join(f"{p} {paper[p][0] / per_cpu:.2f} x per CPU-s ({paper[p, 'one core'] / per_cpu:.2f} x on one core), "
                      f"{paper[p][1] / per_wall:.2f} x per wall s" for p in ("float64", "float32")))


def bench_study(tmp):
    """Flights per second of noise studies (target-seek, 6 s, 2 mm / 1 deg) in-process and on 2 Dask workers."""
    from wingbeat.studies.study import make_config, run_study

    def study(n, chunk, name, **kw):
        config = make_config(kind="noise", scenario="target-seek", runs=n, seed=1, noise_pos_mm=(2.0,),
                             noise_ang_deg=(1.0,), chunk_size=chunk)
        t = time.perf_counter()
        run_study(os.path.join(tmp, name), config, progress=False, log=lambda m: None, **kw)
        return time.perf_counter() - t

    print("studies: target-seek 6 s flights with 2 mm / 1 deg noise, in chunks of up to 128 flights")
    rows = []
    for n in (1, 64, 1024):
        chunk = min(n, 128)
        study(chunk, chunk, f"warm-{n}")  # compile this batch shape first
        seconds = study(n, chunk, f"in-process-{n}")
        rows.append((n, seconds))
        print(f"  {n:5d} flights, in-process      {seconds:8.2f} s   {n / seconds:7.1f} flights/s   "
              f"{seconds / n * 1e3:7.1f} ms per flight")
    (n1, t1), (n2, t2), (n3, t3) = rows
    seconds = study(1024, 128, "cluster-1024", workers=2)
    print(f"   1024 flights, 2-worker cluster {seconds:7.2f} s   {1024 / seconds:7.1f} flights/s   "
          f"= {t3 / seconds:.0%} of in-process (starting the cluster, each worker importing and reading the "
          "trim and the compiled batch from the cache)")
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        study(256, 128, "cluster-warm-up", scheduler=cluster.scheduler_address)  # one chunk or more on each worker
        seconds = study(1024, 128, "cluster-warm", scheduler=cluster.scheduler_address)
    print(f"   1024 flights, 2 warm workers   {seconds:7.2f} s   {1024 / seconds:7.1f} flights/s   "
          f"= {t3 / seconds:.0%} of in-process (target >= 80 %)")
    print(f"  cost growth: 64 -> 1024 flights is {t3 / t2:.1f} x the time for 16 x the flights (linear: 16)")


def _seconds(argv, env, repeats=1) -> float:
    """Best wall time of a whole process (start, imports, work, exit)."""
    return _timed(argv, env, repeats)[0]


def _timed(argv, env, repeats=1) -> tuple[float, float]:
    """Best wall time of a whole process and the CPU time (user + system, its children too) of that run:
    on a shared machine the CPU time shows what the wall time would be with the cores to itself."""
    import resource

    runs = []
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        runs.append((wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime))
    return min(runs)


def bench_processes(tmp, reproduce: bool = False):
    """What a person at the keyboard waits for: whole `wingbeat` processes, cache cold and warm,
    against `python -c "import jax"` timed in the same run.  `reproduce` writes into a new folder each
    time (a warm cache, but no study chunks to resume), once with its default workers and once with
    ``--jobs 1``."""
    wingbeat = [str(Path(sys.executable).with_name("wingbeat"))]
    cache = os.path.join(tmp, "cache")
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}  # a user's shell: one CPU device
    env["WINGBEAT_CACHE_DIR"] = cache
    jax_import = _seconds([sys.executable, "-c", "import jax"], env, repeats=3)
    print(f"whole processes (cold: empty cache folder; warm: the same command again); load average "
          f"{os.getloadavg()[0]:.1f} at the start; CPU = user + system time of that run")
    print(f"  baseline python -c 'import jax'            {jax_import:6.2f} s")
    for label, argv, target in (("wingbeat --help", ["--help"], 0.4), ("wingbeat params", ["params"], 0.4)):
        t = _seconds(wingbeat + argv, env, repeats=3)
        print(f"  {label:<42} {t:6.2f} s   target < {target} s: {_met(t < target)}; goal < import jax: "
              f"{_met(t < jax_import)}")
    forces = ["forces", "--k-rot", "1.4e-3", "--psi0", "-15", "--json"]
    fly = ["fly", "target-seek", "--out", os.path.join(tmp, "fly")]
    commands = [("forces --k-rot 1.4e-3 --psi0 -15 --json", forces, None, 1.5),
                ("fly target-seek --out DIR (6 s flight)", fly, 8.0, 3.0),
                # parameters whose trim is not shipped (flight.shipped_trims): the trim is solved when cold
                ("fly ... --set numerics.periodic_tol=2e-8", fly + ["--set", "numerics.periodic_tol=2e-8"], None, 3.0)]
    if reproduce:
        commands.append(("reproduce --out DIR (3 min allowed)", ["reproduce", "--out", os.path.join(tmp, "results")],
                         None, 180.0))
    for label, argv, cold_target, warm_target in commands:
        shutil.rmtree(cache, ignore_errors=True)
        once = argv[0] == "reproduce"
        cold, cold_cpu = _timed(wingbeat + argv, env)
        if once:
            argv = ["reproduce", "--out", os.path.join(tmp, "results-warm")]
        warm, warm_cpu = _timed(wingbeat + argv, env, repeats=1 if once else 2)
        goal = f"target warm < {warm_target} s: {_met(warm < warm_target)}" + (
            f"; cold < {cold_target} s: {_met(cold < cold_target)}" if cold_target else "")
        print(f"  {label:<42} {cold:6.2f} s cold ({cold_cpu:.1f} s CPU)   {warm:6.2f} s warm ({warm_cpu:.1f} s CPU)"
              f"   ({goal})")
        if argv[0] == "fly":
            print(f"  {'':<42} {6 / warm:6.1f} x real time end to end, warm (target >= 2)")
        if argv[0] == "forces":  # other joint settings, same cache: a new periodic solve, not a stored result
            other, other_cpu = _timed(wingbeat + ["forces", "--k-rot", "2.2e-3", "--psi0", "7", "--json"], env)
            print(f"  {'forces ... --json, other k_rot and psi0':<42} {other:6.2f} s warm ({other_cpu:.1f} s CPU)")
        if once:
            one, one_cpu = _timed(wingbeat + ["reproduce", "--jobs", "1", "--out", os.path.join(tmp, "results-1")], env)
            print(f"  {'reproduce --jobs 1 (one process)':<42} {one:6.2f} s warm ({one_cpu:.1f} s CPU)")


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def bench_gradient(seconds=2.0):
    """jax.grad of a 2 s closed-loop flight's loss (paper controller gains and vehicle parameters),
    against the same flight run forwards, both compiled in this run."""
    import jax
    import jax.numpy as jnp

    import wingbeat

    params = load_params()
    plant, trim, vehicle = wingbeat.hover(params)
    ctrl = wingbeat.get_controller("mahjoubi2012", params)
    inputs, impulse = wingbeat.inputs(params, "hover-takeoff", duration_s=seconds)

    def loss(ctrl, plant):
        rec = wingbeat.rollout(plant, ctrl, wingbeat.flight_state(ctrl, vehicle, trim, jnp.zeros(3)), inputs, impulse,
                               checkpoint=True)
        return jnp.mean((rec.position[:, 2] - inputs.target[:, 2]) ** 2)

    out = {}
    for name, fn in (("forward", jax.jit(loss)), ("gradient", jax.jit(jax.grad(loss, argnums=(0, 1))))):
        t = time.perf_counter()
        jax.block_until_ready(fn(ctrl, plant))
        compile_and_run = time.perf_counter() - t
        out[name] = (compile_and_run, best_of(lambda: jax.block_until_ready(fn(ctrl, plant))))
    print(f"gradient: jax.grad of a {seconds:g} s hover-takeoff loss w.r.t. every controller gain and vehicle parameter")
    for name, (first, run) in out.items():
        print(f"  {name:<9} first call {first:7.2f} s (compile + run), then {run * 1e3:8.1f} ms")
    print(f"  gradient / forward run time: {out['gradient'][1] / out['forward'][1]:.1f} x")


def bench_envs(n_vector=1024, steps=200):
    """Environment steps per second: one Gymnasium env, and n_vector through the functional API,
    against the compiled flight's own ticks per second (the same plant step, no env around it)."""
    import gymnasium as gym
    import jax
    import jax.numpy as jnp

    import wingbeat
    from wingbeat.sim.envs import FlightEnv

    env = gym.make("wingbeat/Hover-v0", duration_s=600.0)
    env.reset(seed=0)
    action = np.zeros(5)
    env.step(action)
    t = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    single = steps / (time.perf_counter() - t)

    functional = FlightEnv(load_params(), "hover", duration_s=600.0)  # divided among the devices, as a vector env's
    state, _ = functional.jit(jax.vmap(functional.reset), n_vector)(jax.random.split(jax.random.PRNGKey(0), n_vector))
    step = functional.jit(functional.vector_step, n_vector)
    actions = jnp.zeros((n_vector, 5))
    state = jax.block_until_ready(step(state, actions)[0])

    def run():
        s = state
        for _ in range(20):
            s = step(s, actions)[0]
        jax.block_until_ready(s)

    vector = 20 * n_vector / best_of(run, repeats=2)
    from wingbeat.sim import scenarios as S
    from wingbeat.sim.trim import setup as flight_setup

    s = flight_setup(load_params())
    sc = S.make_scenario(name="target-seek")
    S.fly(s, sc)
    ticks = S.ticks(s, sc) / best_of(lambda: S.fly(s, sc))
    print("environments: one step = one 100 Hz control tick")
    print(f"  one Gymnasium env (gymnasium.make)   {single:10,.0f} steps/s  ({single / 100:.0f} x real time)")
    print(f"  {n_vector} envs, functional vector_step {vector:10,.0f} steps/s ({len(jax.devices())} devices)")
    print(f"  baseline: one compiled flight, no env {ticks:10,.0f} ticks/s")
    # issue 24's goal: each step resolves the stroke (RK4 wing steps of both wings), so its cost is that of
    # the wing evaluations, a cost measured in isolation at 29 ns each
    evaluations = s.steps_per_tick * s.substeps * 4 * 2  # body steps x wing steps x RK4 stages x wings
    cores = os.cpu_count()
    per_core_ns = cores * 1e9 / (vector * evaluations)
    print(f"  goal 100,000 steps/s with {n_vector} envs: {_met(vector >= 100_000)} ({vector / 100_000:.0%} of it).  A step is "
          f"{evaluations} wing-pitch evaluations (both wings' RK4 at {s.controller.dt / s.steps_per_tick / s.substeps * 1e6:.0f} us), "
          f"{per_core_ns:.0f} ns of a core each here ({cores} cores); 100,000 steps/s needs "
          f"{cores * 1e9 / (100_000 * evaluations):.0f} ns")
    print("  reference (not run here): RotorPy's batched quadrotor env, about 27,000 steps/s on one thread (DESIGN.md)")
    bench_sb3()


def bench_sb3(n=64, steps=100):
    """The Stable-Baselines3 adapter (wingbeat.sb3_vec_env): steps/s of its step_async/step_wait with n
    envs, against the functional vector_step with the same n (what the adapter adds: the numpy
    round trip and SB3's infos), and PPO's rate with the adapter: collecting its rollouts (issue 24's
    goal: 10,000 steps/s), and collecting and updating together."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("  SB3 adapter: skipped (Stable-Baselines3 not installed: pip install 'wingbeat[rl]')")
        return
    import jax
    import jax.numpy as jnp
    import torch
    from stable_baselines3 import PPO

    import wingbeat
    from wingbeat.sim.envs import FlightEnv

    functional = FlightEnv(load_params(), "hover")
    state, _ = jax.jit(jax.vmap(functional.reset))(jax.random.split(jax.random.PRNGKey(0), n))
    step = jax.jit(functional.vector_step)
    actions = np.zeros((n, 5))
    state = jax.block_until_ready(step(state, actions)[0])

    def run_functional():
        s = state
        for _ in range(steps):
            s = step(s, actions)[0]
        jax.block_until_ready(s)

    base = steps * n / best_of(run_functional, repeats=2)
    venv = wingbeat.sb3_vec_env(n, "hover", seed=0)
    venv.reset()
    venv.step(actions)

    def run_adapter():
        for _ in range(steps):
            venv.step(actions)

    adapter = steps * n / best_of(run_adapter, repeats=2)
    from stable_baselines3.common.callbacks import BaseCallback

    class RolloutClock(BaseCallback):
        """The seconds PPO spends collecting its rollouts (policy, env steps, advantages), not updating."""
        seconds = 0.0

        def _on_rollout_start(self):
            self.started = time.perf_counter()

        def _on_rollout_end(self):
            self.seconds += time.perf_counter() - self.started

        def _on_step(self):
            return True

    torch.set_num_threads(1)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=512, n_epochs=10, seed=0)
    model.learn(total_timesteps=n * 64)  # compiled, warmed
    clock = RolloutClock()
    t = time.perf_counter()
    model.learn(total_timesteps=4 * n * 64, reset_num_timesteps=False, callback=clock)
    ppo = 4 * n * 64 / (time.perf_counter() - t)
    collect = 4 * n * 64 / clock.seconds
    print(f"  {n} envs, functional vector_step     {base:10,.0f} steps/s")
    print(f"  {n} envs, SB3 adapter step           {adapter:10,.0f} steps/s  ({adapter / base:.0%} of the functional; "
          f"goal >= 10,000: {_met(adapter >= 10_000)})")
    print(f"  {n} envs, SB3 PPO rollouts           {collect:10,.0f} steps/s  (goal >= 10,000: {_met(collect >= 10_000)})")
    print(f"  {n} envs, SB3 PPO learn (collect + update, 10 epochs) {ppo:,.0f} steps/s")


def bench_averaged(n_full=64, n_averaged=1024):
    """The stroke-averaged model (wingbeat.analysis.averaged) against the full flapping model, same run.

    Batched noisy 6 s target seeks under a plug-in controller; speed as simulated vehicle-seconds per
    CPU-second of this process (the XLA:CPU threads of both devices counted), so "on one core"."""
    import dataclasses

    import jax
    import jax.numpy as jnp

    from wingbeat.analysis import averaged as av
    from wingbeat.sim import scenarios as S
    from wingbeat.api import flight_setup
    from wingbeat.control.full_authority import full_authority

    @jax.tree_util.register_dataclass
    @dataclasses.dataclass(frozen=True)
    class Hold:  # the plant alone: a controller that holds the trim
        command: object

        def init(self, trim, start):
            return jnp.zeros(())

        def step(self, state, measurement, reference):
            return state, self.command

    params = load_params()
    setup = flight_setup(params)
    paper = S.paper_controller(setup)

    def timed(fn):
        jax.block_until_ready(fn())  # compile
        wall, cpu = time.perf_counter(), time.process_time()
        jax.block_until_ready(fn())
        return time.perf_counter() - wall, time.process_time() - cpu

    def inputs(n):  # built once, outside the timing
        scenarios = [S.make_scenario(name="target-seek", noise_pos_mm=2, noise_ang_deg=1, seed=i) for i in range(n - 1)]
        stack = lambda items: jax.tree_util.tree_map(lambda *a: np.stack(a), *items)  # noqa: E731
        return stack([S.flight_inputs(setup, x) for x in scenarios]), stack([S.impulse(x) for x in scenarios])

    start, trim = S._start(setup)
    full_inputs, averaged_inputs = inputs(n_full), inputs(n_averaged)
    full = jax.jit(jax.vmap(S._fly, in_axes=(None, None, None, None, 0, 0)))
    averaged = av._fly_batch_jit
    plant, fast = S.plant(setup), av.averaged_plant(params, setup)
    print("averaged model: noisy 6 s target seeks, batched (vehicle-s per CPU-s = x real time on one core)")
    hold = Hold(jax.tree_util.tree_map(jnp.asarray, trim))
    rows = [("full model, mahjoubi2012", n_full - 1, lambda: full(plant, paper, start, trim, *full_inputs)),
            ("averaged, trim held (plant)", n_averaged - 1,
             lambda: averaged(fast, hold, av.hover_state(setup), trim, *averaged_inputs)),
            ("averaged, mahjoubi2012", n_averaged - 1,
             lambda: averaged(fast, paper, av.hover_state(setup), trim, *averaged_inputs)),
            ("averaged, full-authority", n_averaged - 1,
             lambda: averaged(fast, full_authority(params), av.hover_state(setup), trim, *averaged_inputs))]
    speeds = {}
    for label, n, fn in rows:
        wall, cpu = timed(fn)
        speeds[label] = n * 6 / cpu
        print(f"  {label:28s} {n:5d} flights {wall:7.2f} s wall {cpu:7.2f} s CPU  -> {speeds[label]:10,.0f} x real time")
    print(f"  averaged / full, same controller: {speeds['averaged, mahjoubi2012'] / speeds['full model, mahjoubi2012']:.0f} x")


if __name__ == "__main__":
    import argparse
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", action="store_true", help="only the whole-process timings")
    parser.add_argument("--no-reproduce", action="store_true", help="skip timing `wingbeat reproduce` cold and warm "
                                                                    "(minutes)")
    parser.add_argument("--moving-air", action="store_true", help="only the cost of body-relative wings and turbulence")
    parser.add_argument("--waveforms", action="store_true", help="only the cost of a general stroke waveform")
    parser.add_argument("--averaged", action="store_true", help="only the averaged model against the full one")
    parser.add_argument("--flight", action="store_true", help="only the flights (one, batched) against scipy")
    parser.add_argument("--rl", action="store_true", help="only the environments and the SB3 adapter")
    parser.add_argument("--physical", action="store_true", help="only the periodic design and its flights' cost")
    parser.add_argument("--precision", action="store_true", help="only float32 against float64")
    parser.add_argument("--compile", action="store_true", help="only compiling under XLA's defaults against QUICK and SUITE")
    parser.add_argument("--vector-width", action="store_true", help="only XLA:CPU's 256-bit vectors against 512-bit")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
          f"{platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        if args.averaged:
            bench_averaged()
        elif args.flight:
            os.environ["WINGBEAT_CACHE_DIR"] = os.path.join(tmp, "cache")  # not the user's: its subprocess too
            bench_flight()
        elif args.moving_air:
            bench_moving_air()
        elif args.waveforms:
            bench_waveforms()
        elif args.rl:
            bench_envs()
        elif args.physical:
            bench_physical()
        elif args.precision:
            bench_precision()
        elif args.compile:
            bench_compile()
        elif args.vector_width:
            bench_vector_width()
        else:
            bench_processes(tmp, reproduce=not args.no_reproduce)
        if not (args.processes or args.moving_air or args.waveforms or args.averaged or args.flight or args.rl
                or args.physical or args.precision or args.compile or args.vector_width):
            os.environ["WINGBEAT_CACHE_DIR"] = os.path.join(tmp, "cache")  # warm from the processes above
            bench_force_map()
            bench_flight()
            bench_gradient()
            bench_envs()
            bench_moving_air()
            bench_waveforms()
            bench_physical()
            bench_precision()
            bench_compile()
            bench_vector_width()
            bench_study(tmp)
            bench_averaged()
