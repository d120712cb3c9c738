"""The command line's studies: ``wingbeat study noise|perturbation|wind`` and ``wingbeat sensitivity``
(registered by cli.py).  Ctrl-C: one line saying what is safe and how to resume, exit status 130."""

from __future__ import annotations

import contextlib
import shlex
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .cli_common import ConfigOpt, ControllerOpt, PresetOpt, SetOpt, _warn_far_outside
from .errors import InputError

# As in cli.py, each command imports what it runs inside itself: `--help` loads no JAX, xarray or Dask.

study_app = typer.Typer(no_args_is_help=True, help="Monte Carlo studies of many seeded flights (resumable).")

STUDY_OPTIONS = {"config_toml": "--config", "noise_pos_mm": "--noise-pos", "noise_ang_deg": "--noise-ang", "runs": "--runs", "seed": "--seed",
                 "impulse_force_N": "--impulse-force", "impulse_torque_Nm": "--impulse-torque",
                 "duration_s": "--duration", "chunk_size": "--chunk-size", "scenario": "--scenario",
                 "controller": "--controller", "wind_m_s": "--gust/--turbulence", "direction_deg": "--direction",
                 "gust_start_s": "--gust-start", "gust_length_s": "--gust-length"}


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
    from .studies.runner import Interrupted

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


# `wingbeat sensitivity`: registered by cli.py, where --help lists it (between fly and reproduce)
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
