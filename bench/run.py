"""wingbeat benchmarks (`make bench`): each against a baseline timed in the same run.

Force map: the full 101 x 61 grid (k_rot 1e-4..2e-2 N m/rad, log-spaced; psi_0 -45..45 deg) of
periodic-steady-state cycle averages, after compilation, against scipy's solve_ivp (RK45) of the
same Eq 29 on a few points, run for 20 stroke cycles with max_step = T/200 as in DESIGN.md.
"""

from __future__ import annotations

import math
import os
import platform
import time

import numpy as np
from scipy.integrate import solve_ivp

from wingbeat.forcemap import force_map
from wingbeat.params import load_params
from wingbeat.wing import periodic_state_batch_jit, stable_steps, wing_model


def best_of(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def scipy_point(model, k, psi0, cycles=20):
    """The plain baseline: solve_ivp over `cycles` stroke cycles, mean lift over the last one.

    Its right-hand side restates wingbeat.aero.wing_forces in plain floats (a JAX call per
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


if __name__ == "__main__":
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
          f"{platform.python_version()}")
    bench_force_map()
