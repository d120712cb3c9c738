"""Cycle-averaged lift and thrust of one wing over joint settings (Section 4.2, Figs 6-10).

Forces are reported per wing in units of the body weight m_body g, as the paper plots them.
"""

from __future__ import annotations

import math
from functools import partial

import jax.numpy as jnp
import numpy as np
from tqdm.auto import tqdm

from .. import __version__, cache
from ..errors import DivergenceError
from ..params import Params, check_amplitude, check_joint_setting, check_set_point, check_split, check_stiffness
from ..physics.wing import (cycle_history_jit, periodic_state, periodic_state_batch_jit, periodic_state_jit, stable_steps,
                            wing_model)
from .power import cycle_power, stroke_arms


def _numerics(params: Params, model, k_max: float) -> dict:
    n = params.numerics
    return {"steps": stable_steps(model, k_max, n.steps_per_cycle), "max_cycles": n.max_cycles,
            "tol": n.periodic_tol}


def _periodic(params: Params, k_rot: float, psi0_deg: float):
    """Checked joint setting -> (model, numerics, PeriodicState); a non-finite state is a divergence."""
    check_joint_setting(k_rot, psi0_deg)
    model = wing_model(params)
    num = _numerics(params, model, k_rot)
    steps, cycles = num["steps"], num["max_cycles"]

    def solve(periodic, model, k_rot, psi_0, tol):
        return periodic(model, k_rot, psi_0, steps=steps, max_cycles=cycles, tol=tol)

    st = cache.exported_call(f"periodic-state-{steps}-{cycles}", partial(solve, periodic_state),
                             partial(solve, periodic_state_jit), (model, k_rot, math.radians(psi0_deg), num["tol"]))
    if not np.all(np.isfinite(np.asarray(st.state))):
        period, n = 1.0 / params.stroke.frequency_hz, int(st.cycles)
        psi, rate = np.asarray(st.cycle_start).tolist()
        raise DivergenceError(
            f"wing pitch at k_rot={k_rot}, psi0={psi0_deg} deg became non-finite in cycle {n}, "
            f"t = {(n - 1) * period:.3g}..{n * period:.3g} s; state at t = {(n - 1) * period:.3g} s: "
            f"psi = {psi:.6g} rad, psi' = {rate:.6g} rad/s; check wing.J_psi, wing.b_psi and numerics.steps_per_cycle")
    return model, num, st


def point_forces(params: Params, k_rot: float, psi0_deg: float) -> dict:
    """Periodic-steady-state cycle averages for one joint setting, as plain numbers."""
    _, num, st = _periodic(params, k_rot, psi0_deg)
    w = params.weight
    return {
        "k_rot_N_m_per_rad": k_rot,
        "psi0_deg": psi0_deg,
        "mean_lift_N": float(st.mean_lift),
        "mean_thrust_N": float(st.mean_thrust),
        "mean_lift_per_weight": float(st.mean_lift) / w,
        "mean_thrust_per_weight": float(st.mean_thrust) / w,
        "psi_min_deg": math.degrees(float(st.psi_min)),
        "psi_max_deg": math.degrees(float(st.psi_max)),
        "cycles": int(st.cycles),
        "steps_per_cycle": num["steps"],
        "periodicity_residual_rad": float(st.residual),
        "periodic": float(st.residual) <= params.numerics.periodic_tol,
    }


def force_map(params: Params, k_rot, psi0_deg, chunk_rows: int = 8, progress: bool = True) -> xr.Dataset:
    """Cycle-averaged lift and thrust on the grid k_rot x psi0_deg (1-D arrays), batched with vmap.

    The grid is computed ``chunk_rows`` stiffness values at a time (one compiled shape, the last
    chunk padded) so that a progress bar can follow it.
    """
    import xarray as xr

    k_rot = np.asarray(k_rot, dtype=float)
    psi0_deg = np.asarray(psi0_deg, dtype=float)
    for k in k_rot:
        check_stiffness(float(k))
    for p in psi0_deg:
        check_set_point(float(p))
    model = wing_model(params)
    psi0 = jnp.radians(jnp.asarray(psi0_deg))
    num = _numerics(params, model, float(k_rot.max()))
    n_chunks = math.ceil(len(k_rot) / chunk_rows)
    padded = np.resize(k_rot, n_chunks * chunk_rows)  # repeats values; the surplus is dropped below
    fields = {name: [] for name in ("mean_lift", "mean_thrust", "psi_min", "psi_max", "residual", "cycles")}
    for i in tqdm(range(n_chunks), desc="force map", unit="chunk", disable=not progress):
        ks = jnp.asarray(padded[i * chunk_rows:(i + 1) * chunk_rows])[:, None]
        st = periodic_state_batch_jit(model, ks, psi0[None, :], **num)
        for name in fields:
            fields[name].append(np.asarray(getattr(st, name)))
    data = {name: np.concatenate(v)[: len(k_rot)] for name, v in fields.items()}
    w = params.weight
    dims = ("k_rot", "psi0")
    return xr.Dataset(
        _periodic_variables(data, dims, w),
        coords={
            "k_rot": ("k_rot", k_rot, {"long_name": "joint stiffness", "units": "N m/rad"}),
            "psi0": ("psi0", psi0_deg, {"long_name": "joint set point", "units": "deg"}),
        },
        attrs=_attrs(params, num, "wingbeat force map (Mahjoubi & Byl 2012, Figs 9-10)"),
    )


def _periodic_variables(data: dict, dims: tuple, w: float) -> dict:
    """The variables both maps share: cycle means per weight, pitch extremes, periodicity."""
    return {
        "mean_lift_per_weight": (dims, data["mean_lift"] / w,
                                 {"long_name": "cycle-mean lift per wing", "units": "body weights (m_body g)"}),
        "mean_thrust_per_weight": (dims, data["mean_thrust"] / w,
                                   {"long_name": "cycle-mean thrust per wing (+ along increasing stroke angle)",
                                    "units": "body weights (m_body g)"}),
        "psi_min": (dims, np.degrees(data["psi_min"]), {"units": "deg"}),
        "psi_max": (dims, np.degrees(data["psi_max"]), {"units": "deg"}),
        "periodicity_residual": (dims, data["residual"], {"units": "rad"}),
        "cycles": (dims, data["cycles"].astype(np.int32), {"long_name": "stroke cycles run"}),
    }


def _attrs(params: Params, num: dict, title: str, **extra) -> dict:
    return {"title": title, "wingbeat_version": __version__, "parameters": params.model_dump_json(), **extra,
            "body_weight_N": params.weight, "periodic_tol_rad": params.numerics.periodic_tol,
            "steps_per_cycle": num["steps"]}


def lift_optimum(params: Params, lo=3e-4, hi=1.5e-2, n=80) -> float:
    """k_rot maximising the mean lift at psi_0 = 0 (the paper's k*): a log grid, then Brent refinement around its best."""
    from scipy.optimize import minimize_scalar

    ks = np.geomspace(lo, hi, n)
    lifts = force_map(params, ks, [0.0], progress=False).mean_lift_per_weight.values[:, 0]
    i = int(np.nanargmax(lifts))
    a, b = math.log(ks[max(i - 1, 0)]), math.log(ks[min(i + 1, n - 1)])
    res = minimize_scalar(lambda x: -point_forces(params, math.exp(x), 0.0)["mean_lift_per_weight"],
                          bounds=(a, b), method="bounded", options={"xatol": 1e-4})
    return math.exp(res.x)


def stroke_map(params: Params, split, amplitude_deg, k_rot: float, psi0_deg: float = 0.0, chunk_rows: int = 4,
               progress: bool = True) -> xr.Dataset:
    """Cycle-averaged lift, thrust and stroke power of one wing over split cycle x amplitude (1-D arrays),
    at the fixed joint (k_rot, psi0_deg): the split-cycle counterpart of :func:`force_map`."""
    import jax
    import xarray as xr

    split, amplitude_deg = np.asarray(split, dtype=float), np.asarray(amplitude_deg, dtype=float)
    for value in split:
        check_split(float(value))
    for value in amplitude_deg:
        check_amplitude(float(value))
    check_joint_setting(k_rot, psi0_deg)
    base = wing_model(params)
    fastest = base._replace(phi_0=math.radians(amplitude_deg.max()), split=float(min(split.min(), 1 - split.max())))
    num = _numerics(params, fastest, k_rot)
    arms = stroke_arms(params)

    def point(tau, amplitude):
        model = base._replace(phi_0=amplitude, split=tau)
        st = periodic_state(model, k_rot, math.radians(psi0_deg), **num)
        power = cycle_power(model, arms, k_rot, math.radians(psi0_deg), st.state, num["steps"]).power
        return st, jnp.stack([jnp.mean(power), jnp.mean(jnp.maximum(power, 0.0)), jnp.max(power)])

    batch = jax.jit(jax.vmap(jax.vmap(point, (None, 0)), (0, None)))
    amplitude = jnp.radians(jnp.asarray(amplitude_deg))
    n_chunks = math.ceil(len(split) / chunk_rows)
    padded = np.resize(split, n_chunks * chunk_rows)
    fields = {name: [] for name in ("mean_lift", "mean_thrust", "psi_min", "psi_max", "residual", "cycles", "power")}
    for i in tqdm(range(n_chunks), desc="stroke map", unit="chunk", disable=not progress):
        st, power = batch(jnp.asarray(padded[i * chunk_rows:(i + 1) * chunk_rows]), amplitude)
        for name in fields:
            fields[name].append(np.asarray(power if name == "power" else getattr(st, name)))
    data = {name: np.concatenate(v)[: len(split)] for name, v in fields.items()}
    w = params.weight
    dims = ("split", "amplitude")
    watts = {"units": "W/N (per newton of body weight)"}
    return xr.Dataset(
        {
            **_periodic_variables(data, dims, w),
            "mean_stroke_power_per_weight": (dims, data["power"][..., 0] / w, {"long_name": "mean stroke power", **watts}),
            "positive_stroke_power_per_weight": (dims, data["power"][..., 1] / w,
                                                 {"long_name": "mean positive stroke power (no regeneration)", **watts}),
            "peak_stroke_power_per_weight": (dims, data["power"][..., 2] / w, {"long_name": "peak stroke power", **watts}),
        },
        coords={
            "split": ("split", split, {"long_name": "split cycle: the downstroke's fraction of the period", "units": "1"}),
            "amplitude": ("amplitude", amplitude_deg, {"long_name": "stroke amplitude", "units": "deg"}),
        },
        attrs=_attrs(params, num, "wingbeat split-cycle stroke map (forces and stroke power of one wing)",
                     k_rot=k_rot, psi0_deg=psi0_deg),
    )


def stroke_history(params: Params, k_rot: float, psi0_deg: float) -> xr.Dataset:
    """One periodic stroke cycle: stroke and pitch angles, normal/tangential and lift/thrust (Figs 6-8)."""
    import xarray as xr

    model, num, st = _periodic(params, k_rot, psi0_deg)
    t, phi, psi, psi_dot, f = cycle_history_jit(model, k_rot, math.radians(psi0_deg), st.state, steps=num["steps"])
    w = params.weight
    per_w = {"units": "body weights (m_body g)"}
    return xr.Dataset(
        {
            "phi": ("t", np.degrees(np.asarray(phi)), {"units": "deg", "long_name": "stroke angle"}),
            "psi": ("t", np.degrees(np.asarray(psi)), {"units": "deg", "long_name": "pitch angle"}),
            "psi_dot": ("t", np.asarray(psi_dot), {"units": "rad/s"}),
            "F_N": ("t", np.asarray(f.normal) / w, per_w),
            "F_Tn": ("t", np.asarray(f.tangential) / w, per_w),
            "F_L": ("t", np.asarray(f.lift) / w, per_w),
            "F_T": ("t", np.asarray(f.thrust) / w, per_w),
        },
        coords={"t": ("t", np.asarray(t), {"units": "s", "long_name": "time in the periodic cycle"})},
        attrs={"k_rot": k_rot, "psi0_deg": psi0_deg},
    )
