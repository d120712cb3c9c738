"""A finished study's results: its chunks joined into results.nc, and its statistics (summary.json,
success.png): success rates with their 95 % Wilson intervals, arrival-time medians and 95th
percentiles, and for wind studies the rate of flights held within 5 cm.

Given the chunk files and the flight table by wingbeat.studies.study, which runs the flights.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import __version__
from ..results import write_json, write_netcdf

# The annotations name StudyConfig (wingbeat.studies.study) and xarray without importing them: study
# imports this module, and xarray loads only when results are written.

SUCCESS_RADIUS = 0.05  # m: arrived (and stayed) within this of the target by the end


def write_results(folder: Path, config: StudyConfig, chunk_files: list[Path], table: dict[str, np.ndarray]) -> dict:
    """Join the chunks into DIR/results.nc (what varies, from ``table``: study.flight_table, as coordinates),
    and write its statistics (summary.json) and success.png; return the statistics."""
    import xarray as xr

    from ..figures.plots import study_figure

    parts = [xr.load_dataset(path) for path in chunk_files]
    ds = xr.concat(parts, dim="flight").sortby("flight")
    # what varies are coordinates along `flight`: ds.sel(noise_pos_mm=2), ds.groupby("noise_ang_deg") work
    ds = ds.assign_coords(
        noise_pos_mm=("flight", table["noise_pos_mm"], {"units": "mm"}),
        noise_ang_deg=("flight", table["noise_ang_deg"], {"units": "deg"}),
        run=("flight", table["run"]), seed=("flight", table["flight_seed"].astype("u4")),
        impulse_force_N=(("flight", "axis"), table["impulse_force"], {"units": "N", "frame": "body"}),
        impulse_torque_Nm=(("flight", "axis"), table["impulse_torque"], {"units": "N m", "frame": "body"}),
        axis=["x", "y", "z"])
    if config.kind == "wind":
        ds = ds.assign_coords(wind_m_s=("flight", table["wind_m_s"], {"units": "m/s", "disturbance": config.disturbance}),
                              direction_deg=("flight", table["direction_deg"], {"units": "deg"}))
        ds["max_error_m"].attrs["units"] = "m"
        ds["held"] = (("flight",), ((ds.max_error_m.values < SUCCESS_RADIUS) & (ds.crashed.values == 0)).astype("i1"))
    ds["success"] = (("flight",), (np.isfinite(ds.arrival_time_s.values) & (ds.crashed.values == 0)).astype("i1"))
    for name, unit in (("final_error_m", "m"), ("arrival_time_s", "s"), ("max_abs_roll_deg", "deg"),
                       ("max_abs_pitch_deg", "deg")):
        ds[name].attrs["units"] = unit
    ds.attrs.update({"study": config.model_dump_json(), "wingbeat_version": __version__,
                     "success": f"arrived within {SUCCESS_RADIUS} m by the end, and no crash"})
    write_netcdf(ds, folder / "results.nc")
    summary = summarize_study(ds, config)
    write_json(summary, folder / "summary.json")
    study_figure(ds, summary, config.kind, folder / "success.png")
    return summary


def _stats(sub: xr.Dataset) -> dict:
    """Success rate with its 95 % Wilson interval, and the median and 95th-percentile arrival times."""
    from scipy.stats import binomtest

    ok = sub.success.values.astype(bool)
    times = sub.arrival_time_s.values[ok]
    ci = binomtest(int(ok.sum()), len(ok)).proportion_ci(confidence_level=0.95, method="wilson")
    return {"flights": int(sub.sizes["flight"]), "successes": int(ok.sum()), "success_rate": float(ok.mean()),
            "success_ci95": [float(ci.low), float(ci.high)], "crashed": int(sub.crashed.values.sum()),
            "median_arrival_s": float(np.median(times)) if len(times) else None,
            "p95_arrival_s": float(np.percentile(times, 95)) if len(times) else None}


def _held_stats(sub: xr.Dataset) -> dict:
    """The rate of flights held within 5 cm of the target throughout, with its 95 % Wilson interval."""
    from scipy.stats import binomtest

    held = sub.held.values.astype(bool)
    ci = binomtest(int(held.sum()), len(held)).proportion_ci(confidence_level=0.95, method="wilson")
    return {"held_rate": float(held.mean()), "held_ci95": [float(ci.low), float(ci.high)],
            "median_max_error_m": float(np.median(sub.max_error_m.values))}


def summarize_study(ds: xr.Dataset, config: StudyConfig) -> dict:
    out = {"kind": config.kind, "scenario": config.scenario, "flights": config.flights, "runs": config.runs,
           "seed": config.seed, "success": ds.attrs["success"]}
    if config.kind == "noise":
        out["pairs"] = [{"noise_pos_mm": p, "noise_ang_deg": a,
                         **_stats(ds.where((ds.noise_pos_mm == p) & (ds.noise_ang_deg == a), drop=True))}
                        for p, a in config.pairs]
    elif config.kind == "wind":
        out["disturbance"] = config.disturbance
        out["pairs"] = []
        for w, d in config.pairs:
            sub = ds.where((ds.wind_m_s == w) & (ds.direction_deg == d), drop=True)
            out["pairs"].append({"wind_m_s": w, "direction_deg": d, **_stats(sub),
                                 **_held_stats(sub)})
    else:
        force = np.linalg.norm(ds.impulse_force_N.values, axis=1)
        edges = np.linspace(*config.impulse_force_N, 6) if config.impulse_force_N[1] > config.impulse_force_N[0] else None
        out["overall"] = _stats(ds)
        if edges is not None:
            bins = np.clip(np.digitize(force, edges[1:-1]), 0, len(edges) - 2)
            out["by_force"] = [{"force_N": [float(edges[b]), float(edges[b + 1])],
                                **_stats(ds.isel(flight=np.flatnonzero(bins == b)))}
                               for b in range(len(edges) - 1) if (bins == b).any()]
    return out


__all__ = ["SUCCESS_RADIUS", "write_results", "summarize_study"]
