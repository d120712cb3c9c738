"""Monte Carlo robustness studies: many seeded flights, batched, chunked, resumable, on Dask if asked.

A study is a list of flights fixed by its configuration (the seed included).  Flights are grouped
into chunks of ``chunk_size``; each chunk runs as one vmap batch and is written atomically to
``DIR/chunks/chunk-NNNNN.nc``, with its SHA-256 beside it (``chunk-NNNNN.nc.sha256``, as
``sha256sum`` writes it).  A chunk on disk that matches its checksum is never recomputed, so an
interrupted study resumes where it stopped; one that does not (or has none) is reported and
computed again.  Since a chunk's numbers depend only on the configuration, the results are the
same (bitwise) whether it ran in-process, on a local cluster or a remote one, in one go or resumed.
Ctrl-C stops a study within seconds (:class:`Interrupted`, a KeyboardInterrupt), on Dask too.

Work runs in the current process by default; ``workers`` starts a Dask ``LocalCluster`` of that
many processes, ``scheduler`` connects to an existing one.  Workers compute and return a chunk;
this process writes it, so workers need wingbeat installed but no access to ``DIR``.

``keep_trajectories`` also keeps every flight's trajectory (the variables of trajectory.nc, with a
leading ``flight`` axis) in the Zarr store ``DIR/trajectories.zarr``, one Zarr chunk per study
chunk, each written as its chunk finishes; ``written`` marks the flights stored, so a resumed study
fills in only what is missing.  Read it with ``xarray.open_zarr``.

The finished study's results.nc, summary.json and success.png: wingbeat.studies.summary.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from functools import lru_cache, partial
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator
from tqdm.auto import tqdm

# The flights' modules are imported inside the functions that fly: the command line checks its
# options with this module (parse_levels, make_config) before anything loads JAX.
from .. import __version__, cache
from ..errors import InputError, validated
from ..params import load_params
from ..results import ctrl_c_held, write_json
from .chunks import _chunk_path, chunks_to_compute, write_chunk
from .runner import Interrupted, _client, run_pieces
from .summary import write_results

TRAJECTORIES = "trajectories.zarr"
KEPT = ("trajectories", "trajectory_coords")  # what run_chunk adds to a chunk's results when trajectories are kept


class StudyConfig(BaseModel):
    """Everything that fixes a study's flights.  Stored as DIR/study.json."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["noise", "perturbation", "wind"]
    scenario: Literal["hover-takeoff", "pitch-tracking", "target-seek", "perturbation"]
    runs: int = Field(ge=1, le=1_000_000)
    seed: int = Field(ge=0)
    duration_s: float = Field(6.0, gt=0, le=600)
    noise_pos_mm: tuple[float, ...] = (0.0,)
    noise_ang_deg: tuple[float, ...] = (0.0,)
    impulse_force_N: tuple[float, float] = (0.0, 0.0)
    impulse_torque_Nm: tuple[float, float] = (0.0, 0.0)
    # wind studies: a grid of gust peaks (or turbulence intensities) and horizontal directions
    disturbance: Literal["gust", "turbulence"] = "gust"
    wind_m_s: tuple[float, ...] = (0.0,)        # gust peak or turbulence intensity levels [m/s]
    direction_deg: tuple[float, ...] = (0.0,)   # the gust's (or the frozen turbulence's travel) heading, from +x
    gust_start_s: float = Field(2.0, ge=0)
    gust_length_s: float = Field(0.5, gt=0)
    preset: str = "mahjoubi2012"
    config_toml: str = ""  # the text of a --config file
    sets: tuple[str, ...] = ()
    controller: str = "mahjoubi2012"  # a built-in name or MODULE:FACTORY
    chunk_size: int = Field(32, ge=1, le=4096)

    @field_validator("noise_pos_mm", "noise_ang_deg")
    @classmethod
    def _levels(cls, v):
        if len(v) == 0:
            raise ValueError("give at least one noise level")
        if not all(math.isfinite(x) and x >= 0 for x in v):
            raise ValueError("noise levels must be finite and >= 0")
        return v

    @field_validator("wind_m_s", "direction_deg")
    @classmethod
    def _wind_levels(cls, v):
        if len(v) == 0 or not all(math.isfinite(x) for x in v):
            raise ValueError("give at least one finite level")
        return v

    @field_validator("impulse_force_N", "impulse_torque_Nm")
    @classmethod
    def _range(cls, v):
        lo, hi = v
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
            raise ValueError("need a range MIN:MAX with 0 <= MIN <= MAX")
        return v

    @property
    def pairs(self) -> list[tuple[float, float]]:
        """The grid's cells: (position, angle) noise levels, or (wind level, direction) for a wind study."""
        if self.kind == "wind":
            return [(w, d) for w in self.wind_m_s for d in self.direction_deg]
        return [(p, a) for p in self.noise_pos_mm for a in self.noise_ang_deg]

    @property
    def flights(self) -> int:
        return self.runs * (1 if self.kind == "perturbation" else len(self.pairs))

    @property
    def chunks(self) -> int:
        return math.ceil(self.flights / self.chunk_size)


def make_config(names: dict[str, str] | None = None, **fields) -> StudyConfig:
    """A validated :class:`StudyConfig`; a bad field is an InputError naming it (or ``names[field]``)."""
    return validated(StudyConfig, fields, names)


# --------------------------------------------------------------------------- the flights


def _seed(*keys: int) -> int:
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(1)[0])


def _bits(value: float) -> int:
    """A float's 64 bits as an integer seed key (-0.0 taken as 0.0)."""
    return int(np.float64(value + 0.0).view(np.uint64))


def _direction(rng) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def flight_table(config: StudyConfig) -> dict[str, np.ndarray]:
    """One row per flight: its index and what varies (noise levels and seed, or the impulse)."""
    rows = []
    if config.kind == "wind":
        for level, heading in config.pairs:
            for r in range(config.runs):
                rows.append({"wind_m_s": level, "direction_deg": heading, "run": r,
                             "flight_seed": _seed(config.seed, _bits(level), _bits(heading), r),
                             "noise_pos_mm": config.noise_pos_mm[0], "noise_ang_deg": config.noise_ang_deg[0],
                             "impulse_force": np.zeros(3), "impulse_torque": np.zeros(3)})
    elif config.kind == "noise":
        for pos, ang in config.pairs:  # seeds from the pair's values, not its place: other levels change nothing
            for r in range(config.runs):
                rows.append({"noise_pos_mm": pos, "noise_ang_deg": ang, "run": r,
                             "flight_seed": _seed(config.seed, _bits(pos), _bits(ang), r),
                             "impulse_force": np.zeros(3), "impulse_torque": np.zeros(3)})
    else:
        for r in range(config.runs):
            rng = np.random.default_rng(_seed(config.seed, r))
            force = rng.uniform(*config.impulse_force_N) * _direction(rng)
            torque = rng.uniform(*config.impulse_torque_Nm) * _direction(rng)
            rows.append({"noise_pos_mm": 0.0, "noise_ang_deg": 0.0, "run": r, "flight_seed": _seed(config.seed, r),
                         "impulse_force": force, "impulse_torque": torque})
    return {key: np.array([row[key] for row in rows]) for key in rows[0]}


def _scenario(config: StudyConfig, table, i: int):
    from ..sim.scenarios import make_scenario

    wind = {}
    if config.kind == "wind":
        level, heading = float(table["wind_m_s"][i]), math.radians(float(table["direction_deg"][i]))
        direction = (math.cos(heading), math.sin(heading), 0.0)
        if config.disturbance == "gust":
            wind = {"gust_m_s": tuple(level * c for c in direction), "gust_start_s": config.gust_start_s,
                    "gust_length_s": config.gust_length_s}
        else:
            wind = {"turbulence_m_s": level, "turbulence_heading_deg": float(table["direction_deg"][i])}
    return make_scenario(name=config.scenario, duration_s=config.duration_s,
                         noise_pos_mm=float(table["noise_pos_mm"][i]), noise_ang_deg=float(table["noise_ang_deg"][i]),
                         seed=int(table["flight_seed"][i]), impulse_force_N=tuple(table["impulse_force"][i]),
                         impulse_torque_Nm=tuple(table["impulse_torque"][i]), **wind)


@lru_cache(maxsize=4)
def _setup(preset: str, config_toml: str, sets: tuple[str, ...], scheme: str = "tunable-impedance"):
    """Parameters and the trimmed flight setup, once per process (the trim is cached on disk: flight.hover_trim)."""
    from ..sim.trim import setup

    params = load_params(preset, None, list(sets), config_text=config_toml)
    return params, setup(params, scheme=scheme)


FAULT_ONCE = "WINGBEAT_TEST_KILL_WORKER_ONCE"  # a marker path: the first chunk to see it kills its process


def run_chunk(config_json: str, chunk: int, keep_trajectories: bool = False) -> dict[str, np.ndarray]:
    """Fly one chunk (a fixed-size vmap batch; the last one padded) and return its per-flight results,
    and with ``keep_trajectories`` its flights' trajectories under ``"trajectories"``."""
    import os

    from ..sim.scenarios import fly_batch, summarize, trajectory

    marker = os.environ.get(FAULT_ONCE)
    if marker and not os.path.exists(marker):  # fault injection for the tests: a worker dies mid-chunk
        Path(marker).write_text(str(chunk))
        os._exit(1)
    from ..control.registry import make_controller

    from ..control.protocol import scheme_of

    config = StudyConfig.model_validate_json(config_json)
    params = load_params(config.preset, None, list(config.sets), config_text=config.config_toml)
    controller = make_controller(config.controller, params)
    _, s = _setup(config.preset, config.config_toml, config.sets, scheme_of(controller))  # the vehicle it flies
    table = flight_table(config)
    first = chunk * config.chunk_size
    index = np.arange(first, min(first + config.chunk_size, config.flights))
    padded = np.resize(index, config.chunk_size)  # one compiled shape for every chunk
    scenarios = [_scenario(config, table, int(i)) for i in padded]
    rec = fly_batch(s, scenarios, split=False, controller=controller)  # one device: a split batch can differ in the last bit
    out = {k: [] for k in ("final_error_m", "arrival_time_s", "max_abs_roll_deg", "max_abs_pitch_deg", "crashed")}
    if config.kind == "wind":
        out["max_error_m"] = []  # the largest distance from the target after it was set: "held within 5 cm"
    for j in range(len(index)):
        summary = summarize(s, scenarios[j], rec.at(j), 0.0)
        if config.kind == "wind":
            summary["max_error_m"] = _max_error(s, scenarios[j], rec.at(j))
        for k in out:
            value = summary[k]
            out[k].append(np.nan if value is None else value)
    result = {k: np.asarray(v, dtype=bool if k == "crashed" else float) for k, v in out.items()}
    result["flight"] = index
    if keep_trajectories:
        flights = [trajectory(s, params, scenarios[j], rec.at(j), controller) for j in range(len(index))]
        result["trajectories"] = {name: (("flight", *dims), np.stack([f.variables[name][1] for f in flights]), meta)
                                  for name, (dims, _, meta) in flights[0].variables.items()}
        result["trajectory_coords"] = flights[0].coords
    return result


def _max_error(setup, scenario, rec) -> float:
    from ..sim.scenarios import references, times

    target, _ = references(setup, scenario)
    after = times(setup, scenario) >= (scenario.event_time_s if scenario.name in ("hover-takeoff", "target-seek") else 0.0)
    return float(np.linalg.norm(rec.position[after] - target[after], axis=-1).max())


def _write_chunk(folder: Path, chunk: int, result: dict) -> None:
    import xarray as xr

    ds = xr.Dataset({k: ("flight", v) for k, v in result.items() if k not in ("flight", *KEPT)},
                    coords={"flight": result["flight"]})
    ds["crashed"] = ds.crashed.astype("i1")
    write_chunk(ds, _chunk_path(folder, chunk))


def _write_trajectories(folder: Path, config: StudyConfig, result: dict) -> None:
    """One chunk's trajectories into DIR/trajectories.zarr (laid out for every flight on first use),
    then its ``written`` marks: a chunk cut off before its marks is flown again on resume."""
    import xarray as xr

    store = folder / TRAJECTORIES
    with ctrl_c_held():  # as for a netCDF file: a Ctrl-C waits for the write
        if not store.exists():
            _create_store(store, config, result)
        region = {"flight": slice(int(result["flight"][0]), int(result["flight"][-1]) + 1)}
        xr.Dataset({name: (dims, data) for name, (dims, data, _) in result["trajectories"].items()}).to_zarr(
            store, region=region, mode="r+")
        xr.Dataset({"written": ("flight", np.ones(len(result["flight"]), "i1"))}).to_zarr(store, region=region,
                                                                                           mode="r+")


def _create_store(store: Path, config: StudyConfig, result: dict) -> None:
    """The store's arrays for all the study's flights, unwritten (NaN, or 0 for integers): metadata only,
    written beside the store and renamed into place, so that an interruption leaves none or all of it."""
    import dask.array as da
    import xarray as xr

    def blank(data):
        return da.full((config.flights, *data.shape[1:]), np.nan if data.dtype.kind == "f" else 0, dtype=data.dtype,
                       chunks=(config.chunk_size, *data.shape[1:]))

    table = flight_table(config)
    seed = table.pop("flight_seed").astype("u4")
    variables = {name: (dims, blank(data), meta) for name, (dims, data, meta) in result["trajectories"].items()}
    variables["written"] = ("flight", da.zeros(config.flights, dtype="i1", chunks=config.chunk_size),
                            {"long_name": "1 once this flight's trajectory is stored"})
    coords = {name: (name, data, meta) for name, (data, meta) in result["trajectory_coords"].items()}
    coords.update({name: ("flight", values) for name, values in table.items() if values.ndim == 1},  # what varies
                  flight=np.arange(config.flights), seed=("flight", seed))
    partial_store = store.with_name(f".{store.name}.partial")
    xr.Dataset(variables, coords=coords, attrs={"study": config.model_dump_json(), "wingbeat_version": __version__}
               ).to_zarr(partial_store, mode="w", compute=False, zarr_format=2)  # format 2: stable for strings, read everywhere
    partial_store.rename(store)


def _stored_trajectories(folder: Path, config: StudyConfig) -> np.ndarray:
    """Per chunk: are all its flights' trajectories in the store?"""
    import xarray as xr

    store = folder / TRAJECTORIES
    if not store.exists():
        return np.zeros(config.chunks, bool)
    written = np.resize(xr.open_zarr(store, chunks=None)["written"].values,  # numpy: no dask thread pool
                        config.chunks * config.chunk_size)  # padded: repeats
    written[config.flights:] = 1
    return written.reshape(config.chunks, config.chunk_size).all(axis=1)


# --------------------------------------------------------------------------- running


def controller_fingerprint(config: StudyConfig, params) -> str:
    """A hash of the controller a study flies: its fields (gains) and, for ``module:factory``, the
    module's source, so that a changed controller is a different study, not a finished one."""
    import inspect
    import sys

    from ..control.registry import make_controller

    controller = make_controller(config.controller, params)  # also checks that it can be built
    text = repr(controller)
    if ":" in config.controller:
        module = sys.modules[config.controller.split(":", 1)[0]]
        try:
            text += inspect.getsource(module)
        except (OSError, TypeError):  # no source to read (a compiled module): its fields must do
            pass
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def prepare(folder: Path, config: StudyConfig, force: bool = False, log=print) -> list[int]:
    """Check or write DIR/study.json; return the chunks still to compute (missing, or not matching
    their checksum: each of those is one line to ``log``)."""
    folder = Path(folder)
    stored = folder / "study.json"
    params = load_params(config.preset, None, list(config.sets), config_text=config.config_toml)  # validates them now
    record = {"config": config.model_dump(mode="json"), "controller_fingerprint": controller_fingerprint(config, params),
              "wingbeat_version": __version__}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"--out: cannot write to {str(folder)!r} ({exc.strerror})") from None
    if stored.is_file():
        old = json.loads(stored.read_text())
        same = {k: old.get(k) for k in ("config", "controller_fingerprint")} == \
            {k: record[k] for k in ("config", "controller_fingerprint")}
        if not same:
            if not force:
                raise InputError(f"--out: {str(folder)!r} holds a different study (its study.json: another "
                                 "configuration or controller); use another folder or --force to replace it")
            shutil.rmtree(folder / "chunks", ignore_errors=True)  # with their checksums
            shutil.rmtree(folder / TRAJECTORIES, ignore_errors=True)
            for name in ("results.nc", "summary.json", "success.png"):
                (folder / name).unlink(missing_ok=True)
    record["parameters"] = params.model_dump(mode="json")
    write_json(record, stored)
    return chunks_to_compute(folder, config.chunks, log)


def run_study(folder, config: StudyConfig, workers: int | None = None, scheduler: str | None = None,
              force: bool = False, progress: bool = True, log=print, keep_trajectories: bool = False) -> dict:
    """Compute the missing chunks (and those that do not match their checksum), then write results.nc,
    summary.json and success.png (and with ``keep_trajectories``, every flight's trajectory:
    DIR/trajectories.zarr).  Ctrl-C raises :class:`Interrupted`."""
    folder = Path(folder)
    todo = prepare(folder, config, force, log)
    if keep_trajectories:  # chunks done before without their trajectories are flown again, with them
        stored = _stored_trajectories(folder, config)
        todo = [c for c in range(config.chunks) if c in todo or not stored[c]]
    safe = config.chunks - len(todo)
    if safe:
        log(f"resuming: {safe} of {config.chunks} chunks already in {folder / 'chunks'}")
    config_json = config.model_dump_json()
    size = lambda c: min(config.chunk_size, config.flights - c * config.chunk_size)  # noqa: E731
    if todo and workers and cache.folder() is not None:  # local workers share this machine's cache:
        _setup(config.preset, config.config_toml, config.sets)  # trim here once, and they read it from there
    client, cluster = _client(workers, scheduler) if todo and (workers or scheduler) else (None, None)
    bar = tqdm(total=config.flights, initial=config.flights - sum(size(c) for c in todo), unit="flight",
               disable=not progress, desc="flights")

    def done(c, result):
        nonlocal safe
        if keep_trajectories:
            _write_trajectories(folder, config, result)
        _write_chunk(folder, c, result)
        safe += 1
        bar.update(size(c))

    try:
        work = partial(run_chunk, keep_trajectories=True) if keep_trajectories else run_chunk
        run_pieces(work, config_json, todo, client, cluster, done)
    except KeyboardInterrupt:
        raise Interrupted(safe, config.chunks) from None
    finally:  # also on Ctrl-C: the bar's line ends before anything else is printed
        bar.close()
    return finish(folder, config)


# --------------------------------------------------------------------------- results


def finish(folder: Path, config: StudyConfig) -> dict:
    """results.nc, summary.json and success.png from the chunks on disk (wingbeat.studies.summary)."""
    return write_results(folder, config, [_chunk_path(folder, c) for c in range(config.chunks)], flight_table(config))


def parse_levels(text: str, option: str) -> tuple[float, ...]:
    items = [t for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"{option}: give at least one level, e.g. 0,1,2")
    try:
        return tuple(float(t) for t in items)
    except ValueError:
        raise InputError(f"{option}: expected comma-separated numbers, got {text!r}") from None


def parse_span(text: str, option: str) -> tuple[float, float]:
    parts = text.split(":")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise InputError(f"{option}: expected MIN:MAX, got {text!r}") from None
    return lo, hi


__all__ = ["StudyConfig", "Interrupted", "make_config", "flight_table", "run_chunk", "run_study", "finish", "prepare",
           "parse_levels", "parse_span"]
