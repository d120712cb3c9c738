"""The paper reproduction (the main job): Section 4 figures, the force map, Section 7 flights and the report."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..compile_flags import quick_compile
from ..analysis.calibrate import CONDITIONS, calibrate_section4
from ..analysis.forcemap import force_map, lift_optimum, point_forces, stroke_history
from ..figures.plots import forcemap_figures, stroke_figure
from ..params import load_params, with_overrides
from ..results import write_netcdf, write_text
from ..sim.scenarios import BATCH, make_scenario
from ..sim.trim import flight_setup
from ..studies.sensitivity import make_config as sensitivity_config, run_sensitivity
from ..studies.study import make_config, run_study
from . import authority as authority_report, model_form, physical as physical_report, ti_vs_sc as comparison, wind as wind_report
from .flight import fly

K_STAR = 1.4e-3          # N m/rad, the paper's lift-optimal stiffness (Figs 6, 10)
K_NOMINAL = 3.7e-3       # N m/rad, the controller's nominal stiffness (Section 6.2)
K_MAX = 1.11e-2          # N m/rad, the controller's upper stiffness limit (Section 6.2)
PRESETS = ("mahjoubi2012", "mahjoubi2012-kgcm2", "mahjoubi2012-printed")


@dataclass
class Row:
    quantity: str
    paper: float | None   # None: a claim without a number
    claim: str            # how the paper states it
    values: dict[str, float]
    check: str            # "rel" compare to paper, "below" / "above": value must lie below / above paper
    basis: str            # for the default preset: fitted (used by calibrate), chosen or predicted


def section4_numbers(params) -> dict[str, float]:
    at0 = point_forces(params, K_STAR, 0.0)
    minus, plus = point_forces(params, K_STAR, -15.0), point_forces(params, K_STAR, 15.0)
    sweep = force_map(params, [K_STAR], np.linspace(-15, 15, 31), progress=False).mean_lift_per_weight.values[0]
    return {
        "lift0": at0["mean_lift_per_weight"],
        "thrust0": at0["mean_thrust_per_weight"],
        "lift_m15": minus["mean_lift_per_weight"],
        "lift_p15": plus["mean_lift_per_weight"],
        "thrust_m15": minus["mean_thrust_per_weight"],
        "thrust_p15": plus["mean_thrust_per_weight"],
        "k_star": lift_optimum(params),
        "lift_loss15": 1 - float(np.nanmin(sweep)) / at0["mean_lift_per_weight"],
        "lift_nominal": point_forces(params, K_NOMINAL, 0.0)["mean_lift_per_weight"],
        "lift_kmax": point_forces(params, K_MAX, 0.0)["mean_lift_per_weight"],
    }


def build_rows(numbers: dict[str, dict[str, float]]) -> list[Row]:
    def vals(key):
        return {p: numbers[p][key] for p in numbers}

    fit, mirror = "fitted", "fitted (mirror of -15 deg)"
    return [
        Row("mean lift per wing at k* = 1.4e-3, psi_0 = 0 [weights]", 0.7252, "0.7252 g", vals("lift0"), "rel", fit),
        Row("mean thrust per wing there [weights]", 9.312e-7, "9.312e-7 g (~0)", vals("thrust0"), "abs",
            "predicted (symmetry)"),
        Row("mean lift at psi_0 = -15 deg", 0.6366, "0.6366 g", vals("lift_m15"), "rel", fit),
        Row("mean lift at psi_0 = +15 deg", 0.6366, "0.6366 g", vals("lift_p15"), "rel", mirror),
        Row("mean thrust at psi_0 = -15 deg", 0.3098, "+0.3098 g", vals("thrust_m15"), "rel", fit),
        Row("mean thrust at psi_0 = +15 deg", -0.3098, "-0.3098 g", vals("thrust_p15"), "rel", mirror),
        Row("lift-optimal stiffness k* at psi_0 = 0 [N m/rad]", K_STAR, "1.4e-3", vals("k_star"), "rel", fit),
        Row("largest lift loss for psi_0 within +-15 deg at k*", 0.13, "no larger than 13 %", vals("lift_loss15"), "below",
            "predicted"),
        Row("lift at the nominal k_rot = 3.7e-3 (hover needs 0.5)", 0.5, "enough to hover", vals("lift_nominal"),
            "above", "predicted"),
        Row("lift at the stiffest k_rot = 1.11e-2 (descent needs < 0.5)", 0.5, "range used to descend",
            vals("lift_kmax"), "below", "predicted"),
    ]


def _cell(row: Row, value: float) -> str:
    if not math.isfinite(value):
        return "diverged"
    if row.check == "rel":
        return f"{value:.4g} ({(value - row.paper) / abs(row.paper):+.1%})"
    if row.check == "abs":
        return f"{value:.2e}"
    ok = value < row.paper if row.check == "below" else value > row.paper
    return f"{value:.4g} ({'yes' if ok else 'NO'})"


def report_table(rows: list[Row]) -> str:
    presets = list(rows[0].values)
    head = "| quantity | paper | " + " | ".join(f"`{p}`" for p in presets) + f" | basis (`{presets[0]}`) |"
    lines = [head, "|" + "---|" * (3 + len(presets))]
    for r in rows:
        lines.append(f"| {r.quantity} | {r.claim} | " + " | ".join(_cell(r, r.values[p]) for p in presets)
                     + f" | {r.basis} |")
    return "\n".join(lines)


PROFILE_J = (3e-10, 1e-9, 2e-9, 4e-9, 1.5e-8)


def calibration_profile(printed) -> str:
    """Markdown table: for each J_psi, the best-fitting b_psi and the misfits it leaves."""
    lines = ["| J_psi [kg m^2] | fitted b_psi [N m s] | lift(0) | lift(-15) | thrust(-15) | dL/dlog k |",
             "|---|---|---|---|---|---|"]
    for J in PROFILE_J:
        cal = calibrate_section4(with_overrides(printed, wing={"J_psi": J}))
        lines.append(f"| {J:.1e} | {cal.b_psi:.3e} | " + " | ".join(f"{r:+.2%}" for r in cal.residuals) + " |")
    return "\n".join(lines)


def leave_one_out(params) -> str:
    """Markdown table: b_psi fitted on three of the four Section 4 conditions, the fourth predicted."""
    paper = {"lift0": 0.7252, "lift_m15": 0.6366, "thrust_m15": 0.3098, "k_star": K_STAR}
    lines = ["| left out | b_psi fitted on the other three [N m s] | predicted | paper | misfit |", "|---|---|---|---|---|"]
    for left_out, key in enumerate(paper):
        cal = calibrate_section4(params, use=tuple(i for i in range(4) if i != left_out))
        fitted = with_overrides(params, wing={"b_psi": cal.b_psi})
        if key == "k_star":
            value = lift_optimum(fitted)
        else:
            psi0 = 0.0 if key == "lift0" else -15.0
            kind = "thrust" if key.startswith("thrust") else "lift"
            value = point_forces(fitted, K_STAR, psi0)[f"mean_{kind}_per_weight"]
        lines.append(f"| {CONDITIONS[left_out]} | {cal.b_psi:.3e} | {value:.4g} | {paper[key]:.4g} | "
                     f"{(value - paper[key]) / paper[key]:+.1%} |")
    return "\n".join(lines)


FLIGHTS = (  # (folder, scenario fields): Section 7's experiments
    ("hover-takeoff", {"name": "hover-takeoff"}),
    ("pitch-tracking", {"name": "pitch-tracking"}),
    ("target-seek", {"name": "target-seek"}),
    ("target-seek-noise", {"name": "target-seek", "noise_pos_mm": 2.0, "noise_ang_deg": 1.0, "seed": 0}),
    ("perturbation", {"name": "perturbation"}),
    ("target-seek-12s", {"name": "target-seek", "duration_s": 12.0}),
)
OTHER_READING = "mahjoubi2012-cop-ahead"  # Table 2's U on the other side of the CoM: the contrast


def _s(value, unit="s", digits=2):
    return "never" if value is None else f"{value:.{digits}f} {unit}"


def flight_section(out: Path, noise: dict, log=print) -> str:
    """Run the Section 7 experiments into ``out/flight/*`` and return the report's table.

    ``noise``: the noise study's statistics at the paper's 2 mm / 1 deg (the 7.4 row)."""
    params = load_params("mahjoubi2012")
    s = flight_setup(params)
    runs = {}

    def run(folder, params, fields):
        flight = fly(params, make_scenario(**fields))
        flight.save(out / "flight" / folder)
        return flight.summary

    for folder, fields in FLIGHTS:
        log(f"Section 7: {folder}")
        runs[folder] = run(folder, params, fields)
    log(f"Section 7: target-seek with preset {OTHER_READING}")
    runs["target-seek-cop-ahead"] = run("target-seek-cop-ahead", load_params(OTHER_READING), {"name": "target-seek"})
    h, p, ts, pt = (runs[k] for k in ("hover-takeoff", "pitch-tracking", "target-seek", "perturbation"))
    ts12, ahead = runs["target-seek-12s"], runs["target-seek-cop-ahead"]
    k_unit, side, filt = "chosen (k_unit)", "chosen (side of U)", "chosen (side of U, roll filter)"
    rows = [
        ("7.1 takeoff: altitude within 1 cm of 1 m from", "smooth, negligible error", _s(h["altitude_settled_s"]), k_unit),
        ("7.1 takeoff: horizontal drift after t = 4 s", "quickly restabilised", _s(h["late_max_horizontal_drift_m"], "m", 3),
         "predicted"),
        ("7.1 takeoff: largest roll / pitch", "negligible", f"{h['max_abs_roll_deg']:.2f} / {h['max_abs_pitch_deg']:.2f} deg",
         "predicted"),
        ("7.2 pitch tracking: rms pitch error, 0.3 s after each step", "keeps up", _s(p["pitch_rms_error_deg"], "deg"),
         "predicted"),
        ("7.2 pitch tracking: largest distance from the start", "stays close", _s(p["max_position_error_m"], "m", 3),
         "predicted"),
        ("7.3 target seek: reoriented (heading within 2 deg)", "2.4 s", _s(ts["reorient_time_s"]), side),
        ("7.3 target seek: altitude within 1 cm", "3.4 s", _s(ts["altitude_settled_s"]), side),
        ("7.3 target seek: target reached (within 5 cm)", "4 s", _s(ts["arrival_time_s"]), filt),
        ("7.3 target seek: final error at 6 s / largest roll", "hovering at the target",
         f"{ts['final_error_m']:.3f} m / {ts['max_abs_roll_deg']:.2f} deg", filt),
        ("7.3 target seek, 12 s run: final error", "hovering at the target", _s(ts12["final_error_m"], "m", 3), filt),
        (f"7.3 with the CoP ahead of the CoM (`{OTHER_READING}`): reoriented / reached / error at 6 s", "2.4 s / 4 s",
         f"{_s(ahead['reorient_time_s'])} / {_s(ahead['arrival_time_s'])} / {ahead['final_error_m']:.3f} m",
         "contrast (the other side of U)"),
        ("7.4 noise 2 mm / 1 deg: reached by 6 s [95 % interval] / median / 95th-percentile arrival",
         "reached, little degradation", f"{rate_text(noise)} of {noise['flights']} seeds / {arrival_text(noise)}", "chosen (roll filter)"),
        ("7.5 perturbation: back within 5 cm of the origin", "hovering by 4 s", _s(pt["arrival_time_s"]), side),
        ("7.5 perturbation: final error at 6 s", "recovered", _s(pt["final_error_m"], "m", 3), side),
    ]
    crashed = [k for k, r in runs.items() if r["crashed"]]
    lines = ["| experiment | paper | ours | basis |", "|---|---|---|---|"] + [f"| {' | '.join(r)} |" for r in rows]
    lines.append("")
    lines.append(f"Crashed: {', '.join(crashed) if crashed else 'none'}.  Hover trim: k_rot = {s.trim.k_rot:.4g} N m/rad, "
                 f"beta = {math.degrees(s.trim.beta):.2f} deg, psi_0 = {math.degrees(s.trim.psi_0):.2f} deg; RK4 steps: "
                 f"wing pitch {ts['step_s'] * 1e6:.1f} us ({ts['steps_per_cycle']} per stroke), body "
                 f"{ts['body_step_s'] * 1e6:.0f} us ({ts['body_steps_per_cycle']} per stroke).  Each folder under `flight/` holds "
                 "trajectory.nc, figure.png and summary.json.")
    return "\n".join(lines)


NOISE_STUDY = dict(kind="noise", scenario="target-seek", runs=100, seed=2012, duration_s=6.0,
                   noise_pos_mm=(0.0, 1.0, 2.0, 4.0), noise_ang_deg=(0.0, 0.5, 1.0, 2.0),
                   chunk_size=BATCH)  # the width the report's other batches fly at: one program
PAPER_NOISE = (2.0, 1.0)  # Section 7.4: 2 mm and 1 deg


def rate_text(stats: dict) -> str:
    """A success rate with its 95 % Wilson interval, e.g. '63% [53%, 72%]'."""
    lo, hi = stats["success_ci95"]
    return f"{stats['success_rate']:.0%} [{lo:.0%}, {hi:.0%}]"


def arrival_text(stats: dict) -> str:
    return f"{_s(stats['median_arrival_s'])} / {_s(stats['p95_arrival_s'])}"


def noise_section(out: Path, log=print) -> tuple[str, dict]:
    """The Section 7.4 claim at scale: a 4 x 4 grid of noise levels, 100 seeded flights each.

    Returns the report's text and the statistics of the paper's noise pair."""
    config = make_config(**NOISE_STUDY)
    log(f"Section 7.4 at scale: {config.flights} noisy target-seek flights")
    summary = run_study(out / "noise-study", config, progress=False, log=log)
    pos, ang = config.noise_pos_mm, config.noise_ang_deg
    stats = {(p["noise_pos_mm"], p["noise_ang_deg"]): p for p in summary["pairs"]}
    lines = ["| position noise [mm] \\ angle noise [deg] | " + " | ".join(f"{a:g}" for a in ang) + " |",
             "|---|" + "---|" * len(ang)]
    for p in pos:
        lines.append(f"| {p:g} | " + " | ".join(rate_text(stats[(p, a)]) for a in ang) + " |")
    ok = [(p, a) for (p, a), st in stats.items() if st["success_ci95"][0] >= 0.9]
    best_pos = max((p for p, a in ok if a == 0.0), default=None)
    best_ang = max((a for p, a in ok if p == 0.0), default=None)
    at_paper = stats[PAPER_NOISE]
    answer = (f"Reached (within 5 cm, by t = {config.duration_s:g} s, no crash) with the 95 % interval above 90 %: "
              f"{', '.join(f'{p:g} mm / {a:g} deg' for p, a in sorted(ok)) or 'no noise pair'}.  "
              f"Position noise alone: up to {'none' if best_pos is None else f'{best_pos:g} mm'}; angle noise alone: "
              f"up to {'none' if best_ang is None else f'{best_ang:g} deg'}.  At the paper's 2 mm / 1 deg: "
              f"{rate_text(at_paper)} of {at_paper['flights']} flights, median / 95th-percentile arrival of those that arrive "
              f"{arrival_text(at_paper)}; the paper says it \"can handle\" that much.")
    text = "\n".join(lines) + "\n\n" + answer + (
        f"\n\nSuccess rate [95 % Wilson interval], {config.runs} flights per cell, {config.duration_s:g} s each "
        f"(the paper's), seed {config.seed}; without noise (0 / 0) the {config.runs} flights are one flight repeated, so its "
        "interval means nothing.  Files in `noise-study/` (per-cell times in summary.json).")
    return text, at_paper


SENSITIVITY_SEEDS = 8  # reduced here to keep `make reproduce` short; the full run: `wingbeat sensitivity` (100 seeds)


def sensitivity_section(out: Path, log=print) -> str:
    log(f"Sensitivity: each unprinted or chosen value -25 % and +25 % ({SENSITIVITY_SEEDS} seeds for 7.4)")
    return run_sensitivity(out / "sensitivity", sensitivity_config(seeds=SENSITIVITY_SEEDS), log=log)


def _figures_and_section4(out: Path, log=print) -> str:
    """Figs 6-10 and the force map into ``out``; the Section 4 table."""
    params = load_params("mahjoubi2012")
    log("Figs 6-8: stroke-cycle time histories")
    stroke_figure([("", stroke_history(params, K_STAR, 0.0))],
                  "Fig 6: k_rot = 1.4e-3 N m/rad, psi_0 = 0", out / "fig06_stroke.png", normal_tangential=True)
    stroke_figure([(f"{m:g} k*", stroke_history(params, m * K_STAR, 0.0)) for m in (0.5, 1, 2, 4)],
                  "Fig 7: psi_0 = 0, k_rot = multiples of k*", out / "fig07_stiffness.png")
    stroke_figure([(f"psi_0 = {p:+g}", stroke_history(params, K_STAR, p)) for p in (-15.0, 0.0, 15.0)],
                  "Fig 8: k_rot = k*, several set points", out / "fig08_setpoint.png")
    log("Figs 9-10: force map 101 x 61")
    ds = force_map(params, np.geomspace(1e-4, 2e-2, 101), np.linspace(-45, 45, 61))
    write_netcdf(ds, out / "forcemap.nc")
    forcemap_figures(ds, out)
    log("Section 4 numbers for each preset")
    return report_table(build_rows({p: section4_numbers(load_params(p)) for p in PRESETS}))


def _calibration(out: Path, log=print) -> tuple[str, str]:
    log("Fitting b_psi to the printed numbers for a range of J_psi")
    profile = calibration_profile(load_params("mahjoubi2012-printed"))
    log("Leave-one-out: b_psi fitted on three Section 4 conditions, the fourth predicted")
    return profile, leave_one_out(load_params("mahjoubi2012"))


def _noise_and_flights(out: Path, log=print) -> tuple[str, str]:
    noise, at_paper = noise_section(out, log)
    return noise, flight_section(out, at_paper, log)


# The report's parts, longest first (so that parallel workers finish together), by their cold times on 2
# cores (the log's "part" lines: 278, 168, 91, 87, 76, 76, 37, 18 and 17 s): name, function of (out, log)
PARTS = (("physical", physical_report.section), ("ti_sc", comparison.section), ("authority", authority_report.section),
         ("model_form", model_form.section), ("moving_air", wind_report.section), (("profile", "loo"), _calibration),
         (("noise", "flights"), _noise_and_flights), ("sensitivity", sensitivity_section), ("table", _figures_and_section4))


def _log_stderr(message: str) -> None:
    import sys

    print(message, file=sys.stderr, flush=True)


def _timed(name, function, out: Path, log):
    """One part, and a line saying how long it took and how much of that was XLA compiling (the part
    of a cold run that a warm cache removes)."""
    import jax.monitoring

    compiling = [0.0]

    def listener(event: str, seconds: float, **_):
        if event == "/jax/core/compile/backend_compile_duration":
            compiling[0] += seconds

    jax.monitoring.register_event_duration_secs_listener(listener)
    begin = time.perf_counter()
    try:
        return function(out, log)
    finally:
        jax.monitoring.unregister_event_duration_listener(listener)
        log(f"part {name if isinstance(name, str) else ' + '.join(name)}: {time.perf_counter() - begin:.0f} s, "
            f"{compiling[0]:.0f} s of it compiling")


def _part(name, function, out: Path):
    """One part in a worker process; its progress goes to stderr."""
    return _timed(name, function, out, _log_stderr)


def _exit_with_parent(parent: int) -> None:
    """A worker's watch (its initializer): it ends itself once the process that started it is gone.
    Ctrl-C reaches the whole process group, but SIGTERM or SIGKILL only the parent, whose workers would
    otherwise compute on for minutes."""
    import threading

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def default_jobs() -> int:
    """Worker processes for :func:`run`: one per CPU core, at most 2 (each part is single-threaded)."""
    return max(1, min(2, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))


def run(out: Path, log=print, jobs: int = 1) -> Path:
    """Write figures, the force map and report.md under ``out``; return the report's path.

    ``jobs`` > 1 computes the report's parts in that many worker processes (fresh ones, "spawn": JAX
    does not survive a fork); each part is the same computation as in one process, so the report's
    numbers are the same.  The workers' progress goes to stderr, not to ``log``.  Its programs compile with
    :data:`wingbeat.compile_flags.QUICK` (they compile for longer than they run)."""
    out = Path(out)
    t0 = time.perf_counter()
    if not quick_compile() and jobs <= 1:
        log("note: JAX had computed before the reproduction started, so this process keeps its XLA settings: "
            "the numbers it computes may differ from a fresh `wingbeat reproduce`'s by rounding")
    if jobs <= 1:
        results = [_timed(name, function, out, log) for name, function in PARTS]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        log(f"computing the report's {len(PARTS)} parts in {jobs} worker processes")
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            results = [f.result() for f in [pool.submit(_part, name, function, out) for name, function in PARTS]]
    parts = {}
    for (name, _), result in zip(PARTS, results):
        parts.update(zip(name, result) if isinstance(name, tuple) else [(name, result)])
    text = REPORT.format(version=__version__, **parts, seconds=time.perf_counter() - t0)
    write_text(text, out / "report.md")
    log(f"wrote {out / 'report.md'}")
    return out / "report.md"


REPORT = """# wingbeat reproduction report

wingbeat {version}: Mahjoubi & Byl (2012), Sections 4, 6 and 7.  Forces are per wing, in units of the
body weight m_body g (the paper's "g-Force").  Percentages are deviations from the paper's value;
yes/NO says whether the paper's qualitative claim holds.  Each row says what it rests on: *fitted* (one of
the conditions `wingbeat calibrate` fits b_psi to, or its mirror image, so it agrees by construction),
*chosen* (a reading of something the paper leaves open, picked because it reproduces this number) or
*predicted* (nothing was tuned to it).  Presets (see docs/reproduction.md):

- `mahjoubi2012` (default): Table 1 except J_psi = 1.0e-9 kg m^2 (a light wing) and b_psi = 5.7e-6 N m s, fitted
  from the paper's Section 4 numbers.
- `mahjoubi2012-kgcm2`: Table 1 with J_psi = 1.5e-4 read as kg cm^2 (1.5e-8 kg m^2).
- `mahjoubi2012-printed`: Table 1 exactly as printed (J_psi = 1.5e-4 kg m^2): the wing barely pitches.

## Section 4 and the Section 6 stiffness range

{table}

## Fitting the pitch damping

For each pitch inertia J_psi, the b_psi that best fits the four Section 4 conditions (relative
misfits; dL/dlog k = 0 at the optimum).  The fit improves steadily towards the quasi-static limit
J_psi -> 0, so J_psi is not identifiable from the paper; the default preset takes a light wing's
J_psi = 1e-9 kg m^2 and the b_psi fitted at it.

{profile}

**Leave one out.**  The default preset's b_psi is fitted to four conditions, so those rows above agree by
construction.  Fitting it to three of them (J_psi = 1e-9 kg m^2) and predicting the fourth shows how
much each one is implied by the others:

{loo}

## Section 7: flight experiments (preset `mahjoubi2012`)

{flights}

What each reading of Table 2 does to the turns: docs/reproduction.md, section 8.

## Section 7.4 at scale: success rate over noise levels

{noise}

## Sensitivity: how much Section 7 hangs on the unprinted and chosen values

{sensitivity}

Chart: `sensitivity/tornado.png`.  The 7.4 rates here use few seeds (wide intervals); the full version,
100 seeds per variant: `wingbeat sensitivity --out results/sensitivity-full --workers 2`.  Which conclusions
are robust: docs/reproduction.md, section 9.

## Beyond the paper: what tunable impedance can do (issue 12)

{authority}

Files: `authority/authority.json` (Jacobian, SVD), `authority/attainable.png` (the attainable wrench),
`authority/summary.json` (every number of this section).  Method and caveats: docs/reproduction.md, section 10.

## Moving air: passive damping, a physically consistent vehicle, gusts

{moving_air}

## TI against SC: the paper's central claim (issue 14)

The paper's TI controller, the full-authority TI controller and a split-cycle (SC) controller (passive
joints, a stroke actuator per wing, `--controller split-cycle`) on the same vehicle, aerodynamics and
manoeuvres, full model.  Power is per newton of body weight; TI's one stroke actuator drives both wings.

{ti_sc}

Files: `comparison/summary.json` (every number here, and the power per stroke cycle), `comparison/power.png`
(stroke power over the target seek), `comparison/stroke_map.nc` and `.png` (one wing over split and
amplitude).  Method and caveats: docs/reproduction.md, section 12.

## Model form: how much the conclusions hang on the aerodynamics (issue 26)

The paper's delayed-stall form (Eqs 16-20) against Dickinson, Lehmann & Sane (1999)'s coefficients with
Sane & Dickinson (2002)'s C_rot, each with and without the added mass of the air (`aero.model`,
`aero.added_mass`; docs/conventions.md, "Aerodynamic model form").  Nothing else changes: b_psi stays
the value fitted to the paper's form, so the alternatives are not refitted to Section 4.

{model_form}

## Flight on a vehicle that can exist (issue 23)

`wingbeat-physical` (body-relative wings; the inertia of a stated 10 cm, 4 g body, which Eq 36's is not)
through `wingbeat design`: trim placement (the stroke amplitude), then a periodic LQG designed from the full
model's hovering orbit (`--controller periodic`), beside the controllers designed on the stroke-averaged
model.  Method and caveats: docs/reproduction.md, section 14.

{physical}

## Files

- `fig06_stroke.png`, `fig07_stiffness.png`, `fig08_setpoint.png`: one periodic stroke cycle (Figs 6-8).
- `fig09_forcemap.png`, `fig10_sections.png`: mean lift and thrust over (psi_0, k_rot) (Figs 9-10).
- `forcemap.nc`: the 101 x 61 map (netCDF, dims k_rot [N m/rad] and psi0 [deg]).
- `flight/<experiment>/` (`target-seek-noise`: one noisy flight, seed 0, for its figure): `trajectory.nc`, `figure.png` (the eight panels of Figs 13-17) and `summary.json`.
- `noise-study/`: `results.nc` (one record per flight), `summary.json`, `success.png`, and the chunks.
- `sensitivity/`: `results.nc` (one record per variant), `table.md`, `tornado.png`, and the chunks.
- `authority/`: the control-authority Jacobian, the attainable wrench and the controllers' acceptance numbers.
- `wind-study/`: the gust studies of the moving-air section, one folder per experiment, aerodynamics and controller.
- `comparison/`: TI against SC: the numbers, the power figure and the split-cycle stroke map.
- `model-form/summary.json`: every number of the model-form section.
- `physical/summary.json`: the physical vehicle's design (placement, multipliers) and every flight number of its section.

Generated in {seconds:.0f} s.
"""

