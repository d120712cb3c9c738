"""The ``wingbeat`` command line (typer).  Bad input: one line on stderr, exit status 2.

The studies' commands (``study ...``, ``sensitivity``) are in cli_studies.py, the options both use in
cli_common.py."""

from __future__ import annotations

import json
import math
import os
import shlex
import sys
import warnings
from pathlib import Path
from typing import Annotated, Optional

import typer
from typer.exceptions import TyperException

from .cli_common import ConfigOpt, ControllerOpt, PresetOpt, SetOpt, _warn_far_outside
from .cli_studies import sensitivity, study_app
from .errors import DivergenceError, InputError, named_as

# Each command imports what it runs inside itself: `wingbeat --help` and `wingbeat params` load no JAX.

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="Flapping-wing MAV simulator with tunable-impedance wing joints (Mahjoubi & Byl 2012).")
plot_app = typer.Typer(no_args_is_help=True, help="Draw figures from result files.")
app.add_typer(plot_app, name="plot")
app.add_typer(study_app, name="study")  # cli_studies.py, with sensitivity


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
                    "turbulence_model": "--turbulence-model", "turbulence_altitude_m": "--turbulence-altitude",
                    "turbulence_wind_6m_m_s": "--turbulence-wind-6m",
                    "latency_s": "--latency", "sensor_rate_hz": "--sensor-rate", "bias_pos_mm": "--bias-pos",
                    "bias_ang_deg": "--bias-ang", "impulse_torque_Nm": "--impulse-torque"}
JOINT_OPTIONS = {"k_rot": "--k-rot", "psi0_deg": "--psi0", "split": "--split-cycle", "amplitude_deg": "--amplitude-deg"}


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
    turbulence_model: Annotated[Optional[str], typer.Option(
        "--turbulence-model", help="frozen (carried at 1 m/s, the default), taylor (carried by --wind) or temporal "
        "(a time series at the vehicle: for hover)")] = None,
    turbulence_altitude: Annotated[Optional[float], typer.Option(
        "--turbulence-altitude",
        help="height for MIL-F-8785C's low-altitude sigma and L per axis (m; with --turbulence-wind-6m)")] = None,
    turbulence_wind_6m: Annotated[Optional[float], typer.Option(
        "--turbulence-wind-6m", help="wind speed at 6 m (20 ft) for MIL-F-8785C's low-altitude rules (m/s)")] = None,
    latency: Annotated[Optional[float], typer.Option("--latency", help="measurement latency, 0 to 1 (s)")] = None,
    sensor_rate: Annotated[Optional[float], typer.Option("--sensor-rate", help="sensor sample rate, dividing the control rate (Hz)")] = None,
    bias_pos: Annotated[Optional[str], typer.Option("--bias-pos", help="position sensor bias X,Y,Z (mm)")] = None,
    bias_ang: Annotated[Optional[str], typer.Option("--bias-ang", help="angle sensor bias ROLL,PITCH,YAW (deg)")] = None,
    impulse_torque: Annotated[Optional[str], typer.Option(
        "--impulse-torque", help="perturbation's blow, TX,TY,TZ in the body frame (N m); by default Section 7.5's "
        "-0.0173,-0.0173,0.0173, sized for Eq 36's inertia (docs/reproduction.md section 14 gives wingbeat-physical's)")] = None,
) -> None:
    """Fly one of the paper's Section 7 experiments; exit status 3 if the vehicle crashed.

    Wind and sensors come from the options or from the [wind] and [sensors] sections of --config."""
    from .api import fly as fly_flight, get_controller
    from .ranges import FarOutsideWarning, scenario_values
    from .sim.scenario_config import FLIGHT_SECTIONS, SCENARIOS, make_scenario, sensor_ticks

    if scenario not in SCENARIOS:
        raise InputError(f"SCENARIO: unknown scenario {scenario!r} (known: {', '.join(SCENARIOS)})")
    from_file = _flight_config(config)
    fields = {**from_file, "name": scenario, "noise_pos_mm": noise_pos, "noise_ang_deg": noise_ang,
              "seed": seed, "duration_s": duration}
    options = {"wind_m_s": _vector(wind, "--wind", "m/s"), "gust_m_s": _vector(gust, "--gust", "m/s"),
               "gust_start_s": gust_start, "gust_length_s": gust_length, "turbulence_m_s": turbulence,
               "turbulence_scale_m": turbulence_scale, "turbulence_model": turbulence_model,
               "turbulence_altitude_m": turbulence_altitude, "turbulence_wind_6m_m_s": turbulence_wind_6m,
               "latency_s": latency, "sensor_rate_hz": sensor_rate,
               "bias_pos_mm": _vector(bias_pos, "--bias-pos", "mm"), "bias_ang_deg": _vector(bias_ang, "--bias-ang", "deg"),
               "impulse_torque_Nm": _vector(impulse_torque, "--impulse-torque", "N m")}
    fields.update({name: value for name, value in options.items() if value is not None})
    if (tgt := _vector(target)) is not None:
        fields["target_m"] = tgt
    # a field is named as the user gave it: by its flag, or by its key in the config file
    names = {**SCENARIO_OPTIONS, **{field: f"--config {config} [{section}] {key}" for section, keys in FLIGHT_SECTIONS.items()
                                    for key, field in keys.items() if field in from_file and options.get(field) is None}}
    sc = make_scenario(names, **fields)
    if impulse_torque is not None and not sc.has_impulse:
        raise InputError(f"--impulse-torque: only the perturbation scenario has a blow (got {scenario})")
    if not (math.isfinite(slow) and slow > 0):
        raise InputError(f"--slow: must be > 0 (got {slow})")
    p = _params(preset, config, set_)
    with named_as(names):
        sensor_ticks(sc.latency_s, sc.sensor_rate_hz, 1.0 / p.controller.rate_hz)  # now, not after the trim
    _warn_far_outside(scenario_values(sc), names)
    _writable(out / "summary.json")
    with named_as(names), warnings.catch_warnings():
        warnings.simplefilter("ignore", FarOutsideWarning)  # said above, by its flag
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


app.command()(sensitivity)  # here: --help lists the commands in this order


@app.command()
def reproduce(out: Annotated[Path, typer.Option("--out", help="results folder")] = Path("results"),
              jobs: Annotated[Optional[int], typer.Option(
                  "--jobs", help="worker processes for the report's parts [default: one per core, at most 2]")] = None,
              ) -> None:
    """The paper reproduction: figures, force map and report.md under OUT."""
    if jobs is not None and jobs < 1:
        raise InputError(f"--jobs: need at least 1 worker process (got {jobs})")
    _writable(out / "report.md")
    from .compile_flags import quick_compile

    quick_compile()  # before JAX first computes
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
    _report(out, "authority.json", result, "attainable.png",
            lambda path: attainable_figure(p, path, result["trim_wrench"]), result if as_json else None, text(result))


@app.command()
def stability(
    preset: PresetOpt = "mahjoubi2012", config: ConfigOpt = None, set_: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the report (stability.json) as one JSON object: the "
                                                          "modes (growth rate and frequency each), the averaged model's, "
                                                          "the comparison and the verdict for design")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", help="folder for stability.json and multipliers.png")] = None,
) -> None:
    """Floquet modes of the hovering orbit: the stroke-to-stroke map of the full model, open loop, beside
    the stroke-averaged model's eigenvalues."""
    if out is not None:
        _writable(out / "stability.json")
    from .analysis.floquet import analyse, figure, text

    p = _params(preset, config, set_)
    report = analyse(p)
    _report(out, "stability.json", report, "multipliers.png", lambda path: figure(report, path),
            report if as_json else None, text(report))


@app.command()
def design(
    preset: PresetOpt = "wingbeat-physical", config: ConfigOpt = None, set_: SetOpt = None,
    fraction: Annotated[float, typer.Option("--fraction", help="where the hover trim sits in [k_min, k_max] "
                                                               "(strictly between 0 and 1): trim placement's target")] = 0.6,
    place: Annotated[bool, typer.Option("--place/--no-place", help="choose the stroke amplitude first (trim placement)")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="print the design report as one JSON object")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", help="folder for design.json and placement.png")] = None,
    tradeoff: Annotated[bool, typer.Option("--tradeoff", help="also measure margin against stroke power over five "
                                                              "placements (minutes): tradeoff.json, tradeoff.png in --out")] = False,
) -> None:
    """Design the periodic controller from the full model: trim placement (the stroke amplitude), then a
    periodic LQG at the hovering orbit.  Prints what it chose and how to fly it."""
    if tradeoff and out is None:
        raise InputError("--tradeoff: needs --out DIR for tradeoff.json and tradeoff.png")
    if out is not None:
        _writable(out / "design.json")
    if not 0.0 < fraction < 1.0:
        raise InputError(f"--fraction: the trim's place in the stiffness range must be within (0, 1) (got {fraction})")
    from .control.periodic import design_report, placement_figure, report_text

    p = _params(preset, config, set_)
    report, _, _ = design_report(p, fraction if place else None, log=lambda line: typer.echo(line, err=True))
    report["fly_with"] = fly_command(preset, config, set_, report["placement"]["amplitude_deg"])
    _report(out, "design.json", report, "placement.png", lambda path: placement_figure(report, path),
            report if as_json else None, report_text(report))
    if tradeoff:
        from .control.periodic import placement_tradeoff, tradeoff_figure
        from .results import write_json

        rows = placement_tradeoff(p, log=lambda line: typer.echo(line, err=True))
        write_json({"placements": rows}, out / "tradeoff.json")
        tradeoff_figure(rows, out / "tradeoff.png")
        typer.echo(f"wrote {out}/tradeoff.json, tradeoff.png", err=True)


def fly_command(preset: str, config: Optional[Path], sets: Optional[list[str]], amplitude_deg: float) -> str:
    """The `wingbeat fly` line that flies the vehicle a design placed (the same preset, file and --set
    options, and the chosen amplitude in full: it reuses the cached trim and design), quoted for a shell."""
    return shlex.join(["wingbeat", "fly", "target-seek", "--out", "seek", "--preset", preset,
                       *(["--config", str(config)] if config else []), *(x for s in sets or [] for x in ("--set", s)),
                       "--set", f"stroke.phi_0_deg={amplitude_deg!r}", "--controller", "periodic"])


def _report(out: Optional[Path], name: str, result: dict, figure_name: str, draw, as_json: dict | None,
            text: str) -> None:
    """An analysis command's output: ``result`` as JSON and its figure (``draw(path)``) in ``out`` if
    given; on stdout ``as_json`` (with --json) or else ``text``."""
    if out is not None:
        from .results import write_json

        write_json(result, out / name)
        draw(out / figure_name)
    typer.echo(json.dumps(as_json) if as_json is not None else text)
    if out is not None:
        typer.echo(f"wrote {out}/{name}, {figure_name}", err=True)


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
