"""The ``wingbeat`` command line (typer).  Bad input: one line on stderr, exit status 2."""

from __future__ import annotations

import contextlib
import json
import math
import os
import shlex
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer
from typer.exceptions import TyperException

from .errors import DivergenceError, InputError, named_as

# Each command imports what it runs inside itself: `wingbeat --help` and `wingbeat params` load no JAX.

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="Flapping-wing MAV simulator with tunable-impedance wing joints (Mahjoubi & Byl 2012).")
plot_app = typer.Typer(no_args_is_help=True, help="Draw figures from result files.")
app.add_typer(plot_app, name="plot")
study_app = typer.Typer(no_args_is_help=True, help="Monte Carlo studies of many seeded flights (resumable).")
app.add_typer(study_app, name="study")

PresetOpt = Annotated[str, typer.Option("--preset", help="parameter preset (see `wingbeat params --list`)")]
ConfigOpt = Annotated[Optional[Path], typer.Option("--config", help="TOML file of parameter overrides")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="NAME=VALUE override, e.g. wing.J_psi=1e-9")]
ControllerOpt = Annotated[str, typer.Option("--controller", help="controller: mahjoubi2012 (the paper's), full-authority, split-cycle or "
                                                                  "MODULE:FACTORY, a function of the parameters")]


def _params(preset: str, config: Optional[Path], sets: Optional[list[str]]):
    from .params import load_params

    return load_params(preset, config, sets or [])


@app.command()
def params(preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
           list_presets: Annotated[bool, typer.Option("--list", help="list the presets")] = False,
           as_json: Annotated[bool, typer.Option("--json", help="print one JSON object, by dotted name")] = False) -> None:
    """Every parameter with its dotted name, the value the model uses, and unit; "(derived)" marks a
    value computed from others (the one given for it is then not used)."""
    from .params import parameter_table, preset_names

    if list_presets:
        typer.echo("\n".join(preset_names()))
        return
    rows = parameter_table(_params(preset, config, set_))
    if as_json:
        typer.echo(json.dumps({r.name: {"value": r.value, "unit": r.unit, "description": r.description, "derived": r.derived,
                                        **({"given": r.given} if r.derived else {})} for r in rows}))
        return
    width = max(len(r.name) for r in rows)
    for r in rows:
        value = f"{r.value:.4g} (derived)" if r.derived else r.value
        note = f" [derived; the given {r.given:g} is not used]" if r.derived else ""
        typer.echo(f"{r.name:<{width}}  {value!s:<22} {r.unit:<8} {r.description}{note}")


@app.command()
def forces(
    k_rot: Annotated[float, typer.Option("--k-rot", help="joint stiffness [N m/rad]")],
    psi0: Annotated[float, typer.Option("--psi0", help="joint set point [deg]")],
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Periodic-steady-state cycle averages of one wing's lift and thrust."""
    from .params import check_joint_setting

    p = _params(preset, config, set_)
    with named_as(JOINT_OPTIONS):
        check_joint_setting(k_rot, psi0)
    _warn_far_outside({"k_rot": k_rot, "psi0_deg": psi0}, JOINT_OPTIONS)
    _warn_small_psi0([psi0])
    from . import cache

    name = cache.key("forces", p.model_dump(mode="json"), k_rot, psi0)  # the source too: never a stale one
    out = cache.load("forces", name)
    if out is None:  # the same question again is answered from the cache, without importing JAX
        from .analysis.forcemap import point_forces

        with named_as(JOINT_OPTIONS):
            out = point_forces(p, k_rot, psi0)
        cache.store("forces", name, out)
    if as_json:
        typer.echo(json.dumps(out))
        return
    settled = "periodic after" if out["periodic"] else "warning: NOT periodic after"
    typer.echo(f"k_rot = {k_rot:g} N m/rad, psi_0 = {psi0:g} deg ({settled} {out['cycles']} cycles, "
               f"residual {out['periodicity_residual_rad']:.1e} rad)")
    typer.echo(f"mean lift   {out['mean_lift_N']:+.6e} N = {out['mean_lift_per_weight']:+.4f} body weights per wing")
    typer.echo(f"mean thrust {out['mean_thrust_N']:+.6e} N = {out['mean_thrust_per_weight']:+.4f} body weights per wing")
    typer.echo(f"pitch psi in [{out['psi_min_deg']:.2f}, {out['psi_max_deg']:.2f}] deg")


@app.command()
def forcemap(
    out: Annotated[Path, typer.Option("--out", help="netCDF file to write")],
    k_rot: Annotated[Optional[str], typer.Option("--k-rot", help="START:STOP:N stiffness values [N m/rad]; with "
                                                 "--split-cycle one value, the fixed joint (default split_cycle.k_rot)")] = None,
    psi0: Annotated[Optional[str], typer.Option("--psi0", help="START:STOP:N set points [deg]; with --split-cycle "
                                                "one value (default 0)")] = None,
    split_cycle: Annotated[Optional[str], typer.Option(
        "--split-cycle", help="START:STOP:N split cycles [1], the downstroke's fraction of the period, in (0.2, 0.8)")] = None,
    amplitude_deg: Annotated[Optional[str], typer.Option(
        "--amplitude-deg", help="START:STOP:N stroke amplitudes [deg] in (0, 90), with --split-cycle")] = None,
    log_k: Annotated[bool, typer.Option("--log-k", help="space k_rot geometrically")] = False,
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Cycle-averaged lift and thrust over a (k_rot, psi_0) grid (Figs 9-10), or over (split cycle,
    amplitude) at a fixed joint with --split-cycle and --amplitude-deg, written as netCDF."""
    if split_cycle is not None or amplitude_deg is not None:
        if log_k:
            raise InputError("--log-k: spaces a --k-rot range; with --split-cycle the joint is one stiffness")
        return _stroke_map(out, k_rot, psi0, split_cycle, amplitude_deg, preset, config, set_)
    import numpy as np

    from .params import check_set_point, check_stiffness

    if k_rot is None or psi0 is None:
        raise InputError("--k-rot and --psi0: both needed (START:STOP:N), or --split-cycle and --amplitude-deg")
    ks, psis = parse_range(k_rot, "--k-rot"), parse_range(psi0, "--psi0")
    if log_k:
        if ks[0] <= 0:
            raise InputError("--k-rot: START must be > 0 with --log-k")
        ks = np.geomspace(ks[0], ks[-1], len(ks))
    with named_as(JOINT_OPTIONS):
        for k in ks:
            check_stiffness(float(k))
        for value in psis:
            check_set_point(float(value))
    p = _params(preset, config, set_)
    _writable(out)  # before the map is computed, not after
    _warn_far_outside({"k_rot": ks, "psi0_deg": psis}, JOINT_OPTIONS)
    _warn_small_psi0(psis)
    from .analysis.forcemap import force_map
    from .results import write_netcdf

    with named_as(JOINT_OPTIONS):
        ds = force_map(p, ks, psis)
    write_netcdf(ds, out)
    typer.echo(f"wrote {out} ({ds.sizes['k_rot']} x {ds.sizes['psi0']} points, "
               f"{ds.attrs['steps_per_cycle']} RK4 steps per cycle)")
    _warn_unsettled(ds)


def _stroke_map(out: Path, k_rot, psi0, split_cycle, amplitude_deg, preset, config, set_) -> None:
    """``forcemap --split-cycle ... --amplitude-deg ...``: one wing over its stroke shape, the joint fixed."""
    from .params import check_amplitude, check_set_point, check_split, check_stiffness

    if split_cycle is None or amplitude_deg is None:
        raise InputError("--split-cycle and --amplitude-deg: both needed (START:STOP:N)")
    splits, amplitudes = parse_range(split_cycle, "--split-cycle"), parse_range(amplitude_deg, "--amplitude-deg")
    k = _single_number(k_rot, "--k-rot")
    psi0_deg = _single_number(psi0, "--psi0")
    with named_as(JOINT_OPTIONS):
        for value in splits:
            check_split(float(value))
        for value in amplitudes:
            check_amplitude(float(value))
        if k is not None:
            check_stiffness(k)
        if psi0_deg is not None:
            check_set_point(psi0_deg)
    p = _params(preset, config, set_)
    _writable(out)
    _warn_far_outside({"k_rot": k, "psi0_deg": psi0_deg}, JOINT_OPTIONS)
    from .analysis.forcemap import stroke_map
    from .results import write_netcdf

    with named_as(JOINT_OPTIONS):
        ds = stroke_map(p, splits, amplitudes, p.split_cycle.k_rot if k is None else k, 0.0 if psi0_deg is None else psi0_deg)
    write_netcdf(ds, out)
    typer.echo(f"wrote {out} ({ds.sizes['split']} x {ds.sizes['amplitude']} points at k_rot = {ds.attrs['k_rot']} N m/rad, "
               f"psi_0 = {ds.attrs['psi0_deg']} deg, {ds.attrs['steps_per_cycle']} RK4 steps per cycle)")
    _warn_unsettled(ds)


def _single_number(text: str | None, name: str) -> float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{name}: expected one number with --split-cycle, got {text!r}") from None


def _warn_unsettled(ds) -> None:
    import numpy as np

    diverged = int((~np.isfinite(ds.mean_lift_per_weight)).sum())
    aperiodic = int((ds.periodicity_residual > ds.attrs["periodic_tol_rad"]).sum())
    if diverged or aperiodic:
        typer.echo(f"warning: {diverged} points diverged and {aperiodic} did not settle to a periodic "
                   f"cycle within numerics.max_cycles (see variables periodicity_residual, cycles)", err=True)


@plot_app.command("forcemap")
def plot_forcemap(
    file: Annotated[Path, typer.Argument(help="netCDF file written by `wingbeat forcemap`")],
    out: Annotated[Optional[Path], typer.Option("--out", help="folder for the PNGs (default: beside FILE)")] = None,
) -> None:
    """Draw Figs 9 (maps) and 10 (cross-sections) from a force-map file (or a split-cycle stroke map)."""
    if not file.is_file():
        raise InputError(f"FILE: no such file {str(file)!r}")
    import xarray as xr

    from .figures.plots import forcemap_figures

    try:
        ds = xr.load_dataset(file)
    except Exception as exc:  # any unreadable file is the user's input problem
        raise InputError(f"FILE: cannot read {str(file)!r} as netCDF ({type(exc).__name__})") from None
    missing = {"mean_lift_per_weight", "mean_thrust_per_weight"} - set(ds.data_vars)
    if not missing and set(ds.dims) == {"split", "amplitude"}:  # forcemap --split-cycle
        from .figures.plots import stroke_map_figure

        typer.echo(f"wrote {stroke_map_figure(ds, (out or file.parent) / (file.stem + '.png'))}")
        return
    if missing or set(ds.dims) != {"k_rot", "psi0"}:
        raise InputError(f"FILE: {str(file)!r} is not a wingbeat force map (needs dims k_rot, psi0, or split, amplitude)")
    for path in forcemap_figures(ds, out or file.parent):
        typer.echo(f"wrote {path}")


@app.command()
def calibrate(preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
              fit_j: Annotated[bool, typer.Option("--fit-J", help="fit J_psi too (it drifts to the quasi-static limit)")] = False) -> None:
    """Fit b_psi (and J_psi) to the paper's Section 4 numbers, other parameters as given."""
    p = _params(preset, config, set_)
    from .analysis.calibrate import calibrate_section4

    try:
        cal = calibrate_section4(p, fit_J=fit_j)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    typer.echo(f"wing.J_psi = {cal.J_psi:.4g}  # kg m^2")
    typer.echo(f"wing.b_psi = {cal.b_psi:.4g}  # N m s")
    typer.echo("relative misfits (lift 0, lift -15, thrust -15, dL/dk): "
               + ", ".join(f"{r:+.3%}" for r in cal.residuals))


SCENARIO_OPTIONS = {"target_m": "--target", "noise_pos_mm": "--noise-pos", "noise_ang_deg": "--noise-ang",
                    "seed": "--seed", "duration_s": "--duration", "name": "SCENARIO", "wind_m_s": "--wind",
                    "gust_m_s": "--gust", "gust_start_s": "--gust-start", "gust_length_s": "--gust-length",
                    "turbulence_m_s": "--turbulence", "turbulence_scale_m": "--turbulence-scale",
                    "latency_s": "--latency", "sensor_rate_hz": "--sensor-rate", "bias_pos_mm": "--bias-pos",
                    "bias_ang_deg": "--bias-ang"}
JOINT_OPTIONS = {"k_rot": "--k-rot", "psi0_deg": "--psi0", "split": "--split-cycle", "amplitude_deg": "--amplitude-deg"}
STUDY_OPTIONS = {"config_toml": "--config", "noise_pos_mm": "--noise-pos", "noise_ang_deg": "--noise-ang", "runs": "--runs", "seed": "--seed",
                 "impulse_force_N": "--impulse-force", "impulse_torque_Nm": "--impulse-torque",
                 "duration_s": "--duration", "chunk_size": "--chunk-size", "scenario": "--scenario",
                 "controller": "--controller", "wind_m_s": "--gust/--turbulence", "direction_deg": "--direction",
                 "gust_start_s": "--gust-start", "gust_length_s": "--gust-length"}


def _vector(text: Optional[str], option: str = "--target", unit: str = "m"):
    """Three comma-separated numbers X,Y,Z, or None."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise InputError(f"{option}: expected three numbers X,Y,Z in {unit}, got {text!r}") from None
    if len(values) != 3:
        raise InputError(f"{option}: expected three numbers X,Y,Z in {unit}, got {len(values)}")
    return values


def _flight_config(config: Optional[Path]) -> dict:
    """The scenario fields of a config file's [wind] and [sensors] sections."""
    if config is None or not config.is_file():
        return {}  # a missing file is reported by the parameters
    import tomllib

    from .sim.scenario_config import flight_fields

    try:
        return flight_fields(tomllib.loads(config.read_text()))
    except tomllib.TOMLDecodeError:
        return {}  # reported by the parameters, with the file's name


@app.command()
def fly(
    scenario: Annotated[str, typer.Argument(help="hover-takeoff, pitch-tracking, target-seek or perturbation")],
    out: Annotated[Path, typer.Option("--out", help="folder for trajectory.nc, figure.png and summary.json")],
    target: Annotated[Optional[str], typer.Option("--target", help="X,Y,Z target in m (hover-takeoff, target-seek)")] = None,
    noise_pos: Annotated[float, typer.Option("--noise-pos", help="position noise, standard deviation [mm]")] = 0.0,
    noise_ang: Annotated[float, typer.Option("--noise-ang", help="angle noise, standard deviation [deg]")] = 0.0,
    seed: Annotated[int, typer.Option("--seed", help="noise seed")] = 0,
    duration: Annotated[float, typer.Option("--duration", help="simulated time [s]")] = 6.0,
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    controller: ControllerOpt = "mahjoubi2012",
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    animate: Annotated[bool, typer.Option("--animate", help="also write flight.gif, a 3-D view of the flight")] = False,
    slow: Annotated[float, typer.Option("--slow", help="play the animation this many times slower than real time")] = 1.0,
    wind: Annotated[Optional[str], typer.Option("--wind", help="steady wind VX,VY,VZ, world frame (m/s)")] = None,
    gust: Annotated[Optional[str], typer.Option("--gust", help="1-cosine gust peak VX,VY,VZ, world frame (m/s)")] = None,
    gust_start: Annotated[Optional[float], typer.Option("--gust-start", help="gust start (s)")] = None,
    gust_length: Annotated[Optional[float], typer.Option("--gust-length", help="gust length (s)")] = None,
    turbulence: Annotated[Optional[float], typer.Option("--turbulence", help="Dryden turbulence intensity, seeded by --seed (m/s)")] = None,
    turbulence_scale: Annotated[Optional[float], typer.Option("--turbulence-scale", help="Dryden scale length (m)")] = None,
    latency: Annotated[Optional[float], typer.Option("--latency", help="measurement latency, 0 to 1 (s)")] = None,
    sensor_rate: Annotated[Optional[float], typer.Option("--sensor-rate", help="sensor sample rate, dividing the control rate (Hz)")] = None,
    bias_pos: Annotated[Optional[str], typer.Option("--bias-pos", help="position sensor bias X,Y,Z (mm)")] = None,
    bias_ang: Annotated[Optional[str], typer.Option("--bias-ang", help="angle sensor bias ROLL,PITCH,YAW (deg)")] = None,
) -> None:
    """Fly one of the paper's Section 7 experiments; exit status 3 if the vehicle crashed.

    Wind and sensors come from the options or from the [wind] and [sensors] sections of --config."""
    from .api import fly as fly_flight, get_controller
    from .ranges import scenario_values
    from .sim.scenario_config import FLIGHT_SECTIONS, SCENARIOS, make_scenario, sensor_ticks

    if scenario not in SCENARIOS:
        raise InputError(f"SCENARIO: unknown scenario {scenario!r} (known: {', '.join(SCENARIOS)})")
    from_file = _flight_config(config)
    fields = {**from_file, "name": scenario, "noise_pos_mm": noise_pos, "noise_ang_deg": noise_ang,
              "seed": seed, "duration_s": duration}
    options = {"wind_m_s": _vector(wind, "--wind", "m/s"), "gust_m_s": _vector(gust, "--gust", "m/s"),
               "gust_start_s": gust_start, "gust_length_s": gust_length, "turbulence_m_s": turbulence,
               "turbulence_scale_m": turbulence_scale, "latency_s": latency, "sensor_rate_hz": sensor_rate,
               "bias_pos_mm": _vector(bias_pos, "--bias-pos", "mm"), "bias_ang_deg": _vector(bias_ang, "--bias-ang", "deg")}
    fields.update({name: value for name, value in options.items() if value is not None})
    if (tgt := _vector(target)) is not None:
        fields["target_m"] = tgt
    # a field is named as the user gave it: by its flag, or by its key in the config file
    names = {**SCENARIO_OPTIONS, **{field: f"--config {config} [{section}] {key}" for section, keys in FLIGHT_SECTIONS.items()
                                    for key, field in keys.items() if field in from_file and options.get(field) is None}}
    sc = make_scenario(names, **fields)
    if not (math.isfinite(slow) and slow > 0):
        raise InputError(f"--slow: must be > 0 (got {slow})")
    p = _params(preset, config, set_)
    with named_as(names):
        sensor_ticks(sc.latency_s, sc.sensor_rate_hz, 1.0 / p.controller.rate_hz)  # now, not after the trim
    _warn_far_outside(scenario_values(sc), names)
    _writable(out / "summary.json")
    with named_as(names):
        flight = fly_flight(p, sc, get_controller(controller, p))
    flight.save(out)
    summary = flight.summary
    if animate:
        flight.animate(out / "flight.gif", slow=slow)
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        arrival = summary["arrival_time_s"]
        typer.echo(f"{scenario}: final error {summary['final_error_m']:.4f} m, arrival "
                   f"{'never' if arrival is None else f'{arrival:.2f} s'}, max |roll| {summary['max_abs_roll_deg']:.2f} deg, "
                   f"max |pitch| {summary['max_abs_pitch_deg']:.2f} deg; wrote {out}/trajectory.nc, figure.png, summary.json")
    if summary["crashed"]:
        typer.echo(f"wingbeat: crashed: {summary['crash_reason']}", err=True)
        raise typer.Exit(3)


StudyOut = Annotated[Path, typer.Option("--out", help="study folder (resumed if it holds this study)")]
RunsOpt = Annotated[int, typer.Option("--runs", help="seeded flights per noise pair (noise) or in all (perturbation)")]
SeedOpt = Annotated[int, typer.Option("--seed", help="study seed: fixes every flight")]
WorkersOpt = Annotated[Optional[int], typer.Option("--workers", help="start a local Dask cluster of N worker processes")]
SchedulerOpt = Annotated[Optional[str], typer.Option("--scheduler", help="address of an existing Dask scheduler")]
ForceOpt = Annotated[bool, typer.Option("--force", help="replace a different study in --out")]
ChunkOpt = Annotated[int, typer.Option("--chunk-size", help="flights per batch and per file")]
DurationOpt = Annotated[float, typer.Option("--duration", help="simulated time per flight [s]")]
KeepOpt = Annotated[bool, typer.Option("--keep-trajectories", help="also keep every flight's trajectory in "
                                                                   "OUT/trajectories.zarr (xarray.open_zarr)")]


@contextlib.contextmanager
def _interrupted(ctx: typer.Context, what: str, folder: Path):
    """Ctrl-C in a resumable command: one line (what is safe, the command that resumes), exit status 130."""
    from .studies.study import Interrupted

    try:
        yield
    except Interrupted as exc:
        again = shlex.join(["wingbeat", *(ctx.find_root().obj or {}).get("argv", sys.argv[1:])])
        typer.echo(f"wingbeat: interrupted: {exc.safe} of {exc.total} {what} are safe in {folder}; "
                   f"resume with: {again}", err=True)
        raise typer.Exit(130) from None


def _run_study(ctx: typer.Context, out: Path, workers, scheduler, force, config_file: Optional[Path],
               keep_trajectories: bool = False, **fields) -> None:
    from .studies.study import make_config, run_study

    if workers is not None and workers < 1:
        raise InputError(f"--workers: need at least 1 worker (got {workers})")
    if workers and scheduler:
        raise InputError("--workers, --scheduler: give one or the other")
    if config_file is not None:  # the file's text becomes part of the study: it resumes only with the same
        if not config_file.is_file():
            raise InputError(f"--config: no such file {str(config_file)!r}")
        fields["config_toml"] = config_file.read_text()
    config = make_config(STUDY_OPTIONS, **fields)
    _check_study_flights(config)
    with _interrupted(ctx, "chunks", out / "chunks"):
        summary = run_study(out, config, workers=workers, scheduler=scheduler, force=force,
                            log=lambda m: typer.echo(m, err=True), keep_trajectories=keep_trajectories)
    typer.echo(f"wrote {out}/results.nc, summary.json, success.png ({config.flights} flights)")
    for row in summary.get("pairs", [summary.get("overall")]):
        label = (f"noise {row['noise_pos_mm']:g} mm / {row['noise_ang_deg']:g} deg" if "noise_pos_mm" in row
                 else f"wind {row['wind_m_s']:g} m/s towards {row['direction_deg']:g} deg" if "wind_m_s" in row
                 else "all impulses")
        med = row["median_arrival_s"]
        lo, hi = row["success_ci95"]
        held = f", held within 5 cm {row['held_rate']:.0%}" if "held_rate" in row else ""
        typer.echo(f"  {label}: success {row['success_rate']:.0%} [95 % {lo:.0%}-{hi:.0%}] of {row['flights']}, median arrival "
                   f"{'-' if med is None else f'{med:.2f} s'}{held}")


def _check_study_flights(config) -> None:
    """A study's levels as the flight fields they become: one no flight can have is an error now, naming
    its flag (not when its chunk runs); one far outside the paper's scale gets a warning."""
    from .sim.scenario_config import make_scenario

    names = {**STUDY_OPTIONS, "gust_m_s": "--gust", "turbulence_m_s": "--turbulence"}
    base = {"name": config.scenario, "duration_s": config.duration_s}
    flights = [{"noise_pos_mm": v} for v in config.noise_pos_mm] + [{"noise_ang_deg": v} for v in config.noise_ang_deg]
    values = {"duration_s": config.duration_s, "noise_pos_mm": config.noise_pos_mm, "noise_ang_deg": config.noise_ang_deg}
    if config.kind == "wind" and config.disturbance == "gust":
        flights += [{"gust_m_s": (v, 0.0, 0.0), "gust_start_s": config.gust_start_s, "gust_length_s": config.gust_length_s}
                    for v in config.wind_m_s]
        values.update(gust_m_s=config.wind_m_s, gust_length_s=config.gust_length_s)
    elif config.kind == "wind":
        flights += [{"turbulence_m_s": v} for v in config.wind_m_s]
        values["turbulence_m_s"] = config.wind_m_s
    elif config.kind == "perturbation":
        values.update(impulse_force_N=config.impulse_force_N, impulse_torque_Nm=config.impulse_torque_Nm)
    for flight in flights:
        make_scenario(names, **base, **flight)
    _warn_far_outside(values, names)


@study_app.command("noise")
def study_noise(
    ctx: typer.Context,
    noise_pos: Annotated[str, typer.Option("--noise-pos", help="position noise levels MM,MM,...")],
    noise_ang: Annotated[str, typer.Option("--noise-ang", help="angle noise levels DEG,DEG,...")],
    runs: RunsOpt, out: StudyOut, seed: SeedOpt = 0,
    scenario: Annotated[str, typer.Option("--scenario", help="flight experiment")] = "target-seek",
    duration: DurationOpt = 6.0, preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    controller: ControllerOpt = "mahjoubi2012",
    workers: WorkersOpt = None, scheduler: SchedulerOpt = None, force: ForceOpt = False, chunk_size: ChunkOpt = 32,
    keep_trajectories: KeepOpt = False,
) -> None:
    """Success rate of seeded noisy flights over a grid of noise levels (Section 7.4 at scale)."""
    from .studies.study import parse_levels

    _run_study(ctx, out, workers, scheduler, force, config, keep_trajectories, kind="noise", scenario=scenario, runs=runs, seed=seed,
               duration_s=duration, noise_pos_mm=parse_levels(noise_pos, "--noise-pos"),
               noise_ang_deg=parse_levels(noise_ang, "--noise-ang"), preset=preset, sets=tuple(set_ or ()),
               chunk_size=chunk_size, controller=controller)


@study_app.command("perturbation")
def study_perturbation(
    ctx: typer.Context,
    impulse_force: Annotated[str, typer.Option("--impulse-force", help="force magnitude range MIN:MAX [N]")],
    impulse_torque: Annotated[str, typer.Option("--impulse-torque", help="torque magnitude range MIN:MAX [N m]")],
    runs: RunsOpt, out: StudyOut, seed: SeedOpt = 0, duration: DurationOpt = 6.0,
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    controller: ControllerOpt = "mahjoubi2012", workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
    force: ForceOpt = False, chunk_size: ChunkOpt = 32, keep_trajectories: KeepOpt = False,
) -> None:
    """Recovery from 7 ms impulses of random size and direction at t = 1 s (Section 7.5 at scale)."""
    from .studies.study import parse_span

    _run_study(ctx, out, workers, scheduler, force, config, keep_trajectories, kind="perturbation", scenario="perturbation", runs=runs, seed=seed,
               duration_s=duration, impulse_force_N=parse_span(impulse_force, "--impulse-force"),
               impulse_torque_Nm=parse_span(impulse_torque, "--impulse-torque"), preset=preset,
               sets=tuple(set_ or ()), chunk_size=chunk_size, controller=controller)


@study_app.command("wind")
def study_wind(
    ctx: typer.Context,
    runs: RunsOpt, out: StudyOut,
    gust: Annotated[Optional[str], typer.Option("--gust", help="1-cosine gust peaks M/S,M/S,...")] = None,
    turbulence: Annotated[Optional[str], typer.Option("--turbulence", help="Dryden intensities M/S,M/S,... (instead of --gust)")] = None,
    direction: Annotated[str, typer.Option("--direction", help="horizontal headings DEG,DEG,... from +x towards +y")] = "0",
    gust_start: Annotated[float, typer.Option("--gust-start", help="gust start (s)")] = 2.0,
    gust_length: Annotated[float, typer.Option("--gust-length", help="gust length (s)")] = 0.5,
    scenario: Annotated[str, typer.Option("--scenario", help="perturbation (hover, no blow) or target-seek")] = "perturbation",
    noise_pos: Annotated[float, typer.Option("--noise-pos", help="position noise, standard deviation (mm)")] = 0.0,
    noise_ang: Annotated[float, typer.Option("--noise-ang", help="angle noise, standard deviation (deg)")] = 0.0,
    seed: SeedOpt = 0, duration: DurationOpt = 6.0,
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    controller: ControllerOpt = "mahjoubi2012", workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
    force: ForceOpt = False, chunk_size: ChunkOpt = 32,
) -> None:
    """Success (and hold within 5 cm) over gust peak or turbulence intensity and direction."""
    from .studies.study import parse_levels

    if (gust is None) == (turbulence is None):
        raise InputError("--gust, --turbulence: give one of them (the levels to study)")
    levels = parse_levels(gust if gust is not None else turbulence, "--gust" if gust is not None else "--turbulence")
    if any(v < 0 for v in levels):
        raise InputError(f"{'--gust' if gust is not None else '--turbulence'}: levels must be >= 0 (got {levels})")
    _run_study(ctx, out, workers, scheduler, force, config, kind="wind", scenario=scenario, runs=runs, seed=seed,
               duration_s=duration, disturbance="gust" if gust is not None else "turbulence", wind_m_s=levels,
               direction_deg=parse_levels(direction, "--direction"), gust_start_s=gust_start, gust_length_s=gust_length,
               noise_pos_mm=(noise_pos,), noise_ang_deg=(noise_ang,), preset=preset, sets=tuple(set_ or ()),
               chunk_size=chunk_size, controller=controller)


@app.command()
def sensitivity(
    ctx: typer.Context,
    out: Annotated[Path, typer.Option("--out", help="folder (resumed if it holds this run)")],
    seeds: Annotated[int, typer.Option("--seeds", help="seeded 2 mm / 1 deg flights per variant (the 7.4 rate)")] = 100,
    seed: SeedOpt = 0,
    change: Annotated[float, typer.Option("--change", help="relative change of each value, down and up")] = 0.25,
    preset: PresetOpt = "mahjoubi2012", workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
    force: ForceOpt = False,
) -> None:
    """Section 7 outcomes with each unprinted or chosen value scaled down and up: table.md and tornado.png."""
    from .studies.sensitivity import make_config, run_sensitivity

    if workers is not None and workers < 1:
        raise InputError(f"--workers: need at least 1 worker (got {workers})")
    config = make_config({"seeds": "--seeds", "seed": "--seed", "change": "--change", "preset": "--preset"},
                         seeds=seeds, seed=seed, change=change, preset=preset)
    with _interrupted(ctx, "variants", out / "chunks"):
        table = run_sensitivity(out, config, workers=workers, scheduler=scheduler, force=force,
                                log=lambda m: typer.echo(m, err=True))
    typer.echo(table)
    typer.echo(f"wrote {out}/results.nc, table.md, tornado.png")


@app.command()
def reproduce(out: Annotated[Path, typer.Option("--out", help="results folder")] = Path("results"),
              jobs: Annotated[Optional[int], typer.Option(
                  "--jobs", help="worker processes for the report's parts [default: one per core, at most 2]")] = None,
              ) -> None:
    """The paper reproduction: figures, force map and report.md under OUT."""
    if jobs is not None and jobs < 1:
        raise InputError(f"--jobs: need at least 1 worker process (got {jobs})")
    _writable(out / "report.md")
    from .report.reproduce import default_jobs, run

    run(out, log=lambda msg: typer.echo(msg, err=True), jobs=default_jobs() if jobs is None else jobs)


@app.command()
def authority(
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", help="folder for authority.json and attainable.png")] = None,
) -> None:
    """Control authority at the hover trim: the cycle-mean wrench Jacobian over the five inputs, its SVD."""
    if out is not None:
        _writable(out / "authority.json")
    from .analysis.authority import attainable_figure, control_authority, text

    p = _params(preset, config, set_)
    result = control_authority(p)
    if out is not None:
        from .results import write_json

        write_json(result, out / "authority.json")
        attainable_figure(p, out / "attainable.png", result["trim_wrench"])
    typer.echo(json.dumps(result) if as_json else text(result))
    if out is not None:
        typer.echo(f"wrote {out}/authority.json, attainable.png", err=True)


@app.command()
def stability(
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object: a list of modes (growth rate and "
                                                          "frequency each) and the averaged model's")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", help="folder for stability.json and multipliers.png")] = None,
) -> None:
    """Floquet modes of the hovering orbit: the stroke-to-stroke map of the full model, open loop, beside
    the stroke-averaged model's eigenvalues."""
    if out is not None:
        _writable(out / "stability.json")
    from .analysis.floquet import analyse, figure, text

    p = _params(preset, config, set_)
    report = analyse(p)
    if out is not None:
        from .results import write_json

        write_json(report, out / "stability.json")
        figure(report, out / "multipliers.png")
    typer.echo(json.dumps({k: report[k] for k in ("period_s", "modes", "integrators", "averaged_modes", "comparison")})
               if as_json else text(report))
    if out is not None:
        typer.echo(f"wrote {out}/stability.json, multipliers.png", err=True)


def parse_range(text: str, name: str):
    """``START:STOP:N`` -> N evenly spaced values (inclusive), checked."""
    import numpy as np

    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"{name}: expected START:STOP:N, got {text!r}")
    try:
        start, stop = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise InputError(f"{name}: START and STOP must be numbers and N a whole number, got {text!r}") from None
    if n < 1 or (n == 1 and start != stop):
        raise InputError(f"{name}: N must be >= 2 (or 1 with START = STOP), got {n}")
    return np.linspace(start, stop, n)


def _warn_far_outside(values: dict, names: dict[str, str]) -> None:
    """A warning on stderr for each value far outside its plausible range (wingbeat.ranges)."""
    from .ranges import far_outside

    for line in far_outside(values, names):
        typer.echo(f"wingbeat: warning: {line}", err=True)


def _warn_small_psi0(values) -> None:
    """A set point is given in degrees: below 1 deg in magnitude, it was probably meant in radians."""
    largest = max(abs(float(v)) for v in values)
    if 0 < largest < 1:
        typer.echo(f"wingbeat: warning: --psi0 is in degrees; {largest:g} deg is tiny (in radians that would be "
                   f"{math.degrees(largest):.3g} deg)", err=True)


def _writable(path: Path) -> None:
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot create folder {str(folder)!r} ({exc.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise InputError(f"--out: folder {str(folder)!r} is not writable")


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the app, turning input errors into one line and exit status 2."""
    command = typer.main.get_command(app)
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        code = command.main(args=argv, prog_name="wingbeat", standalone_mode=False, obj={"argv": argv})
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        typer.echo("aborted", err=True)
        return 130
    except TyperException as exc:  # usage errors: unknown option, a value that is not a number, ...
        message = " ".join((exc.format_message() if hasattr(exc, "format_message") else str(exc)).split())
        if message:  # empty after the help text that a bare `wingbeat` prints
            typer.echo(f"wingbeat: error: {message}", err=True)
        return 2
    except InputError as exc:
        typer.echo(f"wingbeat: error: {exc}", err=True)
        return 2
    except DivergenceError as exc:
        typer.echo(f"wingbeat: diverged: {exc}", err=True)
        return 3
    return code if isinstance(code, int) else 0  # click returns typer.Exit codes when not standalone


if __name__ == "__main__":
    sys.exit(main())
