"""How much the Section 7 reproduction hangs on the values the paper does not print or that were chosen.

Each variant scales one value by 1 - change or 1 + change (a ``--set`` override of the preset) with the
rest fixed, trims the vehicle again and flies, as one vmap batch of 6 s flights: the clean target seek
(reorient, arrival and altitude-settling times, final error), the Section 7.5 perturbation (recovery
time) and ``seeds`` noisy target seeks at 2 mm / 1 deg (the 7.4 success rate).  Variant 0 is the preset
itself.  As in a study (wingbeat.studies.study), a variant is a chunk, written atomically to
``DIR/chunks/chunk-NNNNN.nc`` with its checksum and never recomputed while it matches it (resumable),
computed in-process or on Dask workers; Ctrl-C stops it within seconds.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr
from pydantic import BaseModel, ConfigDict, Field

# The flights' modules are imported inside the functions that fly, as in study.py: the command line
# builds the configuration with this module before anything loads JAX.
from .. import __version__
from ..errors import InputError, validated
from ..params import load_params
from ..results import write_json, write_netcdf, write_text

VALUES = (  # (label, parameter): unprinted or chosen (docs/reproduction.md)
    ("b_psi (fitted)", "wing.b_psi"),
    ("J_psi", "wing.J_psi"),
    ("U_0 magnitude", "body.U_0"),
    ("k_unit", "controller.k_unit"),
    ("beta crossover", "controller.beta_crossover"),
    ("k_rot crossover", "controller.k_crossover"),
    ("psi_0 crossover", "controller.psi0_crossover"),
    ("roll low-pass (Eq 38)", "controller.roll_filter_s"),
    ("no-steer radius", "controller.steer_radius"),
    ("steering gain", "controller.steer_Kp"),
)
OUTCOMES = (  # (variable, label, unit)
    ("reorient_time_s", "7.3 reoriented", "s"),
    ("arrival_time_s", "7.3 target reached", "s"),
    ("altitude_settled_s", "7.3 altitude within 1 cm", "s"),
    ("final_error_m", "7.3 error at the end", "m"),
    ("success_rate", "7.4 success rate", "1"),
    ("recovery_time_s", "7.5 back within 5 cm", "s"),
)
NOISE = (2.0, 1.0)  # Section 7.4: mm, deg


class SensitivityConfig(BaseModel):
    """Everything that fixes a sensitivity run.  Stored as DIR/sensitivity.json."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    preset: str = "mahjoubi2012"
    seeds: int = Field(100, ge=1, le=100_000)
    seed: int = Field(0, ge=0)
    change: float = Field(0.25, gt=0, lt=1)
    duration_s: float = Field(6.0, gt=0, le=600)

    @property
    def variants(self) -> list[tuple[str, str, float]]:
        """(label, parameter, factor); the first is the preset unchanged."""
        return [("preset", "", 1.0)] + [(label, name, 1 + sign * self.change)
                                         for label, name in VALUES for sign in (-1, 1)]


def make_config(names: dict[str, str] | None = None, **fields) -> SensitivityConfig:
    return validated(SensitivityConfig, fields, names)


def _sets(config: SensitivityConfig, index: int) -> tuple[str, ...]:
    _, name, factor = config.variants[index]
    if not name:
        return ()
    section, field = name.split(".")
    value = getattr(getattr(load_params(config.preset), section), field)
    return (f"{name}={value * factor!r}",)


def run_variant(config_json: str, index: int) -> dict[str, float]:
    """Trim and fly one variant; its outcomes (NaN where a time is never reached or it cannot hover)."""
    from ..sim.scenarios import fly_batch, make_scenario, summarize
    from .study import _seed, _setup

    config = SensitivityConfig.model_validate_json(config_json)
    out = {name: math.nan for name, _, _ in OUTCOMES} | {"successes": math.nan, "crashed": 0.0}
    try:
        _, s = _setup(config.preset, "", _sets(config, index))
    except InputError:  # no hover trim within the actuator limits
        return out
    scenarios = [make_scenario(name="target-seek", duration_s=config.duration_s),
                 make_scenario(name="perturbation", duration_s=config.duration_s)]
    scenarios += [make_scenario(name="target-seek", duration_s=config.duration_s, noise_pos_mm=NOISE[0],
                                noise_ang_deg=NOISE[1], seed=_seed(config.seed, r)) for r in range(config.seeds)]
    rec = fly_batch(s, scenarios, split=False)
    summaries = [summarize(s, sc, rec.at(j), 0.0) for j, sc in enumerate(scenarios)]
    clean, blow, noisy = summaries[0], summaries[1], summaries[2:]
    for name in ("reorient_time_s", "arrival_time_s", "altitude_settled_s", "final_error_m"):
        out[name] = math.nan if clean[name] is None else clean[name]
    out["recovery_time_s"] = math.nan if blow["arrival_time_s"] is None else blow["arrival_time_s"]
    arrived = [f["arrival_time_s"] is not None and not f["crashed"] for f in noisy]
    out["successes"] = float(sum(arrived))
    out["success_rate"] = float(np.mean(arrived))
    out["crashed"] = float(sum(f["crashed"] for f in summaries))
    return out


def _chunk_path(folder: Path, index: int) -> Path:
    return folder / "chunks" / f"chunk-{index:05d}.nc"


def _write_variant(folder: Path, index: int, result: dict) -> None:
    from .chunks import write_chunk

    ds = xr.Dataset({k: ("variant", [v]) for k, v in result.items()}, coords={"variant": [index]})
    write_chunk(ds, _chunk_path(folder, index))


def prepare(folder: Path, config: SensitivityConfig, force: bool = False, log=print) -> list[int]:
    """Check or write DIR/sensitivity.json; return the variants still to compute (missing, or not
    matching their checksum: each of those is one line to ``log``)."""
    from .chunks import chunks_to_compute

    folder = Path(folder)
    stored = folder / "sensitivity.json"
    record = {"config": config.model_dump(mode="json"), "wingbeat_version": __version__}
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot write to {str(folder)!r} ({exc.strerror})") from None
    if stored.is_file() and json.loads(stored.read_text()).get("config") != record["config"]:
        if not force:
            raise InputError(f"--out: {str(folder)!r} holds a different sensitivity run (see its sensitivity.json); "
                             "use another folder or --force to replace it")
        for path in (folder / "chunks").glob("chunk-*.nc*"):  # with their checksums
            path.unlink()
    load_params(config.preset)  # a bad preset is an input error now, not in a worker
    write_json(record, stored)
    return chunks_to_compute(folder, len(config.variants), log)


def run_sensitivity(folder, config: SensitivityConfig, workers: int | None = None, scheduler: str | None = None,
                    force: bool = False, log=print) -> str:
    """Compute the missing variants (and those that do not match their checksum), then write results.nc,
    table.md and tornado.png; return the table.  Ctrl-C raises :class:`wingbeat.studies.runner.Interrupted`."""
    from .runner import Interrupted, _client, run_pieces

    folder = Path(folder)
    todo = prepare(folder, config, force, log)
    safe = len(config.variants) - len(todo)
    if safe:
        log(f"resuming: {safe} of {len(config.variants)} variants already in {folder}")
    config_json = config.model_dump_json()
    client, cluster = _client(workers, scheduler) if todo and (workers or scheduler) else (None, None)

    def done(i, result):
        nonlocal safe
        _write_variant(folder, i, result)
        safe += 1
        log(f"sensitivity: variant {i + 1} of {len(config.variants)} done")

    try:
        run_pieces(run_variant, config_json, todo, client, cluster, done)
    except KeyboardInterrupt:
        raise Interrupted(safe, len(config.variants)) from None
    return finish(folder, config)


def finish(folder: Path, config: SensitivityConfig) -> str:
    from ..figures.plots import tornado_figure

    ds = xr.concat([xr.load_dataset(_chunk_path(folder, i)) for i in range(len(config.variants))], dim="variant")
    ds = ds.sortby("variant")
    ds["label"] = ("variant", [label for label, _, _ in config.variants])
    ds["parameter"] = ("variant", [name for _, name, _ in config.variants])
    ds["factor"] = ("variant", [factor for _, _, factor in config.variants])
    ds.attrs.update({"sensitivity": config.model_dump_json(), "wingbeat_version": __version__,
                     "nan": "a time never reached by the end of the flight (or a vehicle that cannot hover)"})
    write_netcdf(ds, folder / "results.nc")
    table = sensitivity_table(ds, config)
    write_text(table + "\n", folder / "table.md")
    tornado_figure(ds, OUTCOMES, config, folder / "tornado.png")
    return table


def _value(row: xr.Dataset, name: str, config: SensitivityConfig) -> str:
    value = float(row[name])
    if name == "success_rate":
        if math.isnan(value):
            return "-"
        from scipy.stats import binomtest

        ci = binomtest(int(row["successes"]), config.seeds).proportion_ci(confidence_level=0.95, method="wilson")
        return f"{value:.0%} [{ci.low:.0%}, {ci.high:.0%}]"
    if name == "final_error_m":
        return f"{value * 100:.1f} cm"
    return f"> {config.duration_s:g}" if math.isnan(value) else f"{value:.2f}"


def sensitivity_table(ds: xr.Dataset, config: SensitivityConfig) -> str:
    """Markdown: one row per value, each outcome at -change / +change, the preset's first."""
    pct = f"{config.change:.0%}"
    head = "| value (-/+ " + pct + ") | " + " | ".join(f"{label} [{unit}]" for _, label, unit in OUTCOMES) + " |"
    lines = [head, "|---|" + "---|" * len(OUTCOMES)]
    base = ds.isel(variant=0)
    lines.append("| preset | " + " | ".join(_value(base, n, config) for n, _, _ in OUTCOMES) + " |")
    for k in range(len(VALUES)):
        lo, hi = ds.isel(variant=1 + 2 * k), ds.isel(variant=2 + 2 * k)
        cells = [f"{_value(lo, n, config)} / {_value(hi, n, config)}" for n, _, _ in OUTCOMES]
        lines.append(f"| {VALUES[k][0]} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"Each value scaled by {1 - config.change:g} and {1 + config.change:g} with the rest fixed; the vehicle is "
                 f"trimmed again for each.  7.4: share of {config.seeds} seeded 2 mm / 1 deg flights that arrive by "
                 f"{config.duration_s:g} s [95 % Wilson interval].  '> {config.duration_s:g}': not reached by the end.  Not "
                 "varied: the measurement window (a whole number of stroke cycles, 1) and the hover trim (solved, "
                 "not chosen; it follows every variant).")
    return "\n".join(lines)


__all__ = ["SensitivityConfig", "VALUES", "OUTCOMES", "make_config", "run_variant", "run_sensitivity", "finish"]
