"""The report's section "TI against SC" (issue 14): the paper's central claim, measured.

The paper's conclusion argues that tunable impedance (TI) beats split-cycle (SC) control: one stroke
actuator for both wings instead of one per wing, no change of the stroke's shape (which "increases
the power consumption of stroke actuators"), and no need for stroke actuators of higher bandwidth.
Here the three controllers fly the same vehicle, aerodynamics and manoeuvres on the full model:

- ``mahjoubi2012``, the paper's TI controller;
- ``full-authority``, TI with all five inputs (issue 12);
- ``split-cycle``, the SC baseline (:mod:`wingbeat.control.split_cycle`): passive joints, a stroke actuator
  per wing, the same cascade and tuning method as full-authority.

Each manoeuvre is flown once clean (times, power, bandwidth: :mod:`wingbeat.analysis.power`) and with the
paper's 2 mm / 1 deg measurement noise over ``SEEDS`` seeds (the success rate, with its 95 %
Wilson interval).  The stroke power is also given with the air's added mass, with and without elastic
storage (:mod:`wingbeat.analysis.power`).  Everything is flown again at a second operating point,
where the hover trim sits near the lift optimum k* (:func:`efficient_params`).  ``make reproduce``
calls :func:`section`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.calibrate import K_STAR
from ..analysis.forcemap import stroke_map
from ..analysis.power import f95, flight_samples, highest_harmonic, stroke_arms
from ..control.protocol import scheme_of
from ..control.registry import get_controller
from ..figures.plots import _save, stroke_map_figure
from ..params import Params, load_params, with_overrides
from ..results import write_json, write_netcdf
from ..sim.scenario_config import make_scenario
from ..sim.scenarios import fly_batches, summarize
from ..sim.trim import flight_setup
from .authority import _wilson

MANOEUVRES = ("hover-takeoff", "target-seek", "perturbation")
SEEDS = 100
NOISE = (2.0, 1.0)  # mm, deg: the paper's Section 7.4
CONTROLLERS = ("mahjoubi2012", "full-authority", "split-cycle")
# The second operating point (issue 26): the stroke amplitude at which hover trims near the lift optimum k*
# (1.4e-3 N m/rad, at any amplitude).  At 53.4 deg hover would need k* itself, where dL/dk_rot = 0: no lift left
# to climb and no authority.  At 54 deg (trim 2.0e-3, 1.43 k*, lift at most 1.05 weights) the paper's TI controller
# does not reach the (1, 1, 1) target; 55 deg (trim 2.37e-3, 1.7 k*, at most 1.11 weights) is the smallest whole
# degree at which it flies all three manoeuvres (measured).  The amplitude, not the wing: the vehicle (wing, body,
# inertia, arms) stays the same, only the stroke actuator's setting changes.
EFFICIENT_AMPLITUDE_DEG = 55.0
# what each scheme drives: (stroke actuators, joint actuators)
ACTUATORS = {"tunable-impedance": ("1 stroke actuator for both wings", "2 muscles (linear actuators) per wing joint"),
             "split-cycle": ("1 stroke actuator per wing (2)", "none: passive flexure joints")}


def actuator_power(setup, params: Params, rec) -> dict:
    """Stroke and joint actuator power and bandwidth of one flight (a ``plant.Record``), in W per N of weight.

    TI's one stroke actuator drives both wings (its power is the two wings' sum); SC has one per
    wing.  Mean positive power counts no regeneration; the peak is the largest of any one actuator.
    The ``*_per_wing`` lists give each wing's share (left, right), what it takes of its actuator."""
    samples = flight_samples(setup, params, rec)
    ticks, n = samples.phi.shape[:2]
    per_cycle = setup.samples * n
    w = params.weight
    shared = rec.amplitude is None  # the TI vehicle: one stroke actuator
    per_wing = samples.stroke_power.reshape(ticks * n, 2)
    stroke = per_wing.sum(axis=1, keepdims=True) if shared else per_wing
    phi = samples.phi.reshape(ticks * n, 2)[:, :1 if shared else 2]
    shape = samples.waveform.reshape(ticks * n, 2)[:, :1 if shared else 2]
    muscles = samples.muscles.reshape(ticks * n, 4)
    x = samples.x.reshape(ticks * n, 4)
    dt = setup.controller.dt / n
    joints = shared  # TI: two muscles per joint; SC: passive joints
    whole = ticks // setup.samples * per_cycle  # the samples of whole stroke cycles
    # with the air's added mass: the same samples, the stroke inertia J_phi + J_a
    added = samples.power(stroke_arms(params, added_mass=True)).reshape(ticks * n, 2)
    added = added.sum(axis=1, keepdims=True) if shared else added

    def cycles(a):
        return a[:whole].reshape(-1, per_cycle, a.shape[1])

    return {
        "stroke_mean_W_per_N": float(stroke.mean(axis=0).sum() / w),
        "stroke_positive_W_per_N": float(np.maximum(stroke, 0.0).mean(axis=0).sum() / w),
        "stroke_absolute_W_per_N": float(np.abs(stroke).mean(axis=0).sum() / w),
        "stroke_peak_W_per_N": float(stroke.max() / w),
        "stroke_total_peak_W_per_N": float(stroke.sum(axis=1).max() / w),
        "added_mass_spring_W_per_N": float(added.mean(axis=0).sum() / w),  # perfect storage: negative power returned
        "added_mass_none_W_per_N": float(np.maximum(added, 0.0).mean(axis=0).sum() / w),  # none: it is lost
        "added_mass_peak_W_per_N": float(added.max() / w),
        "joint_positive_W_per_N": float(np.maximum(muscles, 0.0).mean(axis=0).sum() / w),
        "joint_absolute_W_per_N": float(np.abs(muscles).mean(axis=0).sum() / w),
        "joint_peak_W_per_N": float(muscles.max() / w),
        "stroke_f95_hz": max(f95(phi[:, i], dt) for i in range(phi.shape[1])),
        "stroke_highest_harmonic": max(highest_harmonic(shape[:, i], per_cycle) for i in range(phi.shape[1])),
        "joint_f95_hz": max(f95(x[:, i], dt) for i in range(4)) if joints else 0.0,
        "stroke_actuators": phi.shape[1], "joint_actuators": 4 if joints else 0,
        "stroke_mean_per_wing_W_per_N": (per_wing.mean(axis=0) / w).tolist(),
        "stroke_positive_per_wing_W_per_N": (np.maximum(per_wing, 0.0).mean(axis=0) / w).tolist(),
        "stroke_absolute_per_wing_W_per_N": (np.abs(per_wing).mean(axis=0) / w).tolist(),
        "stroke_peak_per_wing_W_per_N": (per_wing.max(axis=0) / w).tolist(),
        "cycle_power_W_per_N": (cycles(stroke).mean(axis=1).sum(axis=1) / w).tolist(),
        "cycle_peak_W_per_N": (cycles(stroke).max(axis=(1, 2)) / w).tolist(),
        "cycle_joint_W_per_N": (np.abs(cycles(muscles)).mean(axis=1).sum(axis=1) / w).tolist(),
    }


def efficient_params(params: Params) -> Params:
    """The second operating point: the stroke amplitude ``EFFICIENT_AMPLITUDE_DEG``, and SC's passive
    joints at that stroke's TI hover trim, so that both schemes again hover on the same stroke."""
    p = with_overrides(params, stroke={"phi_0_deg": EFFICIENT_AMPLITUDE_DEG})
    return with_overrides(p, split_cycle={"k_rot": flight_setup(p).trim.k_rot})


def compare(params: Params, log=print) -> dict:
    """Every controller on every manoeuvre: clean (numbers and power) and noisy (success rate)."""
    out = {}
    for name in CONTROLLERS:
        controller = get_controller(name, params)
        s = flight_setup(params, scheme_of(controller))
        log(f"  {name}: {', '.join(MANOEUVRES)}, each clean and {SEEDS} seeds at {NOISE[0]:g} mm / {NOISE[1]:g} deg")
        flights = [make_scenario(name=m, **({} if seed < 0 else {"noise_pos_mm": NOISE[0], "noise_ang_deg": NOISE[1],
                                                                 "seed": seed}))
                   for m in MANOEUVRES for seed in range(-1, SEEDS)]
        rec = fly_batches(s, flights, controller=controller)  # the program authority's flights use too
        rows = {}
        for j, manoeuvre in enumerate(MANOEUVRES):
            first = j * (SEEDS + 1)
            summaries = [summarize(s, flights[i], rec.at(i), 0.0) for i in range(first, first + SEEDS + 1)]
            ok = sum(1 for x in summaries[1:] if x["arrival_time_s"] is not None and not x["crashed"])
            clean = summaries[0]
            rows[manoeuvre] = {"arrival_s": clean["arrival_time_s"], "crashed": clean["crashed"],
                               "final_error_m": clean["final_error_m"], "successes": ok, "rate": ok / SEEDS,
                               "ci95": _wilson(ok, SEEDS), **actuator_power(s, params, rec.at(first))}
        out[name] = {"scheme": scheme_of(controller), "manoeuvres": rows}
    return out


def power_figure(results: dict, dt_cycle: float, path: Path) -> Path:
    """Stroke power over the (1, 1, 1) target seek, per stroke cycle, for each controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True, layout="constrained")
    for name, r in results.items():
        m = r["manoeuvres"]["target-seek"]
        t = (np.arange(len(m["cycle_power_W_per_N"])) + 0.5) * dt_cycle
        axes[0].plot(t, m["cycle_power_W_per_N"], label=name)
        axes[1].plot(t, m["cycle_peak_W_per_N"], label=name)
        axes[2].plot(t, m["cycle_joint_W_per_N"], label=name)
    axes[0].set_ylabel("stroke power, cycle mean\n[W per N of weight]")
    axes[1].set_ylabel("peak stroke power of\nany one actuator [W/N]")
    axes[2].set_ylabel("joint actuators, mean\n|power| [W/N]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend()
    axes[0].set_title("Target seek to (1, 1, 1): stroke and joint actuator power (TI against SC)")
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, path, tight=False)


SPLITS = np.linspace(0.3, 0.7, 9)
AMPLITUDES_DEG = np.linspace(40.0, 80.0, 9)


def section(out: Path, log=print) -> str:
    """Fly the comparison, write ``comparison/`` (summary.json, power.png, stroke_map.nc and .png),
    return the report text."""
    params = load_params("mahjoubi2012")
    folder = Path(out) / "comparison"
    log(f"TI against SC: the stroke map ({len(SPLITS)} splits x {len(AMPLITUDES_DEG)} amplitudes, one wing)")
    ds = stroke_map(params, SPLITS, AMPLITUDES_DEG, params.split_cycle.k_rot, progress=False)
    write_netcdf(ds, folder / "stroke_map.nc")
    stroke_map_figure(ds, folder / "stroke_map.png")
    log(f"TI against SC: {len(CONTROLLERS)} controllers x {len(MANOEUVRES)} manoeuvres x (1 + {SEEDS}) flights")
    results = compare(params, log)
    efficient = efficient_params(params)
    log(f"TI against SC at the second operating point ({EFFICIENT_AMPLITUDE_DEG:g} deg stroke): the same flights")
    second = compare(efficient, log)  # the same batch shapes: the flights compiled above run again
    point = {"amplitude_deg": EFFICIENT_AMPLITUDE_DEG, "trim_k_rot": efficient.split_cycle.k_rot,
             "default_trim_k_rot": flight_setup(params).trim.k_rot}
    write_json({**results, "second_operating_point": {**point, "controllers": second}}, folder / "summary.json")
    power_figure(results, 1.0 / params.stroke.frequency_hz, folder / "power.png")
    return (text(results) + "\n\n" + second_point_text(second, point) + "\n\n"
            + claims(results, ds, params.stroke.frequency_hz, second, point))


def _sc_extra(results: dict, key: str, m: str) -> float:
    """SC's ``key`` against the cheaper of the TI controllers on manoeuvre ``m``, in percent."""
    ti = [r["manoeuvres"][m][key] for r in results.values() if r["scheme"] == "tunable-impedance"]
    return 100 * (results["split-cycle"]["manoeuvres"][m][key] / min(ti) - 1)


def second_point_text(results: dict, point: dict) -> str:
    """The table of the second operating point (:func:`efficient_params`)."""
    names = list(results)
    lines = [f"*At the second operating point*: stroke amplitude {point['amplitude_deg']:g} deg (the paper's: 60), "
             f"hover trim k_rot = {point['trim_k_rot']:.3g} N m/rad = {point['trim_k_rot'] / K_STAR:.1f} k* "
             f"(the default's: {point['default_trim_k_rot']:.3g} = {point['default_trim_k_rot'] / K_STAR:.1f} k*; "
             f"k* = {K_STAR:g}), SC's passive joints at that trim.  The same flights and seeds.", "",
             "| manoeuvre | quantity | " + " | ".join(names) + " | SC against the cheaper TI |",
             "|---|---|" + "---:|" * (len(names) + 1)]
    for m in MANOEUVRES:
        r = {n: results[n]["manoeuvres"][m] for n in names}
        lines.append(f"| {m} | clean arrival; {SEEDS} noisy seeds arrive | " + " | ".join(
            _time(x["arrival_s"]) + (" (crashed)" if x["crashed"] else "") + f"; {x['rate']:.0%}" for x in r.values())
            + " | |")
        lines.append(f"| {m} | stroke power: mean / positive [W/N] | " + " | ".join(
            f"{x['stroke_mean_W_per_N']:.2f} / {x['stroke_positive_W_per_N']:.2f}" for x in r.values())
            + f" | {_sc_extra(results, 'stroke_positive_W_per_N', m):+.1f} % (positive) |")
    return "\n".join(lines)


def claims(results: dict, ds, frequency_hz: float, second: dict | None = None, point: dict | None = None) -> str:
    """The paper's three claims, each against the numbers above (docs/reproduction.md, "TI against SC");
    ``second``: :func:`compare` at the second operating point ``point`` (:func:`section`)."""
    sc = results["split-cycle"]["manoeuvres"]
    ti = {n: results[n]["manoeuvres"] for n in results if results[n]["scheme"] == "tunable-impedance"}

    def extra(key, m):  # SC against the cheaper of the TI controllers, in percent
        best = min(r[m][key] for r in ti.values())
        return 100 * (sc[m][key] / best - 1)

    power = [extra("stroke_positive_W_per_N", m) for m in MANOEUVRES]
    hover_cost = min(r["hover-takeoff"]["stroke_mean_W_per_N"] for r in ti.values())
    k_trim = 4.12e-3 if point is None else point["default_trim_k_rot"]
    operating = (f"These differences rest on the default operating point: hover trims at k_rot = {k_trim:.3g}, "
                 f"{k_trim / K_STAR:.1f} times the lift optimum k* = {K_STAR:g}, where the stroke costs "
                 f"{hover_cost:.0f} W/N.")
    if second is not None:
        second_power = [_sc_extra(second, "stroke_positive_W_per_N", m) for m in MANOEUVRES]
        second_cost = min(r["manoeuvres"]["hover-takeoff"]["stroke_mean_W_per_N"] for r in second.values()
                          if r["scheme"] == "tunable-impedance")
        operating += (f"  At the second operating point ({point['amplitude_deg']:g} deg stroke, trim "
                      f"{point['trim_k_rot'] / K_STAR:.1f} k*, {second_cost:.0f} W/N) they are "
                      + ", ".join(f"{x:+.1f} %" for x in second_power) + " (same order of manoeuvres).")
    spring = [r[m]["added_mass_spring_W_per_N"] / r[m]["stroke_mean_W_per_N"] - 1 for r in [*ti.values(), sc]
              for m in MANOEUVRES]
    lost = max(r[m]["added_mass_none_W_per_N"] / r[m]["stroke_positive_W_per_N"] - 1
               for r in [*ti.values(), sc] for m in MANOEUVRES)
    peaks = max(r[m]["added_mass_peak_W_per_N"] / r[m]["stroke_peak_W_per_N"] for r in [*ti.values(), sc] for m in MANOEUVRES)
    added = (f"With the air's added mass (J_a = 6.8 J_phi) the means hardly move: with a perfect spring by at most "
             f"{100 * max(abs(x) for x in spring):.2f} %, with no elastic storage by at most {100 * lost:.1f} %; "
             f"the peak of any one actuator rises up to {peaks:.2f} times.")
    a60 = int(np.argmin(np.abs(ds.amplitude.values - 60.0)))
    p = ds.mean_stroke_power_per_weight.values[:, a60]
    thrust = ds.mean_thrust_per_weight.values[:, a60]
    i5, i4 = int(np.argmin(np.abs(ds.split.values - 0.5))), int(np.argmin(np.abs(ds.split.values - 0.4)))
    joint_share = max(r[m]["joint_positive_W_per_N"] / r[m]["stroke_positive_W_per_N"]
                      for r in ti.values() for m in MANOEUVRES)
    joint_f95 = max(r[m]["joint_f95_hz"] for r in ti.values() for m in MANOEUVRES)
    sc_harmonic = max(sc[m]["stroke_highest_harmonic"] for m in MANOEUVRES)
    ti_harmonic = max(r[m]["stroke_highest_harmonic"] for r in ti.values() for m in MANOEUVRES)
    f95 = max(m["stroke_f95_hz"] for r in results.values() for m in r["manoeuvres"].values())
    peak_one = [sc[m]["stroke_peak_W_per_N"] / min(r[m]["stroke_peak_W_per_N"] for r in ti.values()) for m in MANOEUVRES]
    peak_all = [sc[m]["stroke_total_peak_W_per_N"] / min(r[m]["stroke_total_peak_W_per_N"] for r in ti.values())
                for m in MANOEUVRES]
    return "\n".join([
        "**Claim by claim** (this model, these manoeuvres):", "",
        "1. *SC needs one stroke actuator per wing, TI one for both.*  True by construction: SC flies on two stroke "
        "actuators, TI on one.  But TI needs what the paper does not count: two muscles per wing joint, four in all.  "
        f"They are small actuators: at most {100 * joint_share:.2f} % of the stroke actuator's positive power, and "
        f"slow (f_95 at most {joint_f95:.1f} Hz, against the {frequency_hz:g} Hz stroke).",
        "2. *SC changes the stroke's shape, which costs stroke power.*  "
        + ("Holds, but by little: " if min(power) > 0 else "Not clearly: ")
        + "SC's mean positive stroke power against the cheaper TI controller is "
        + ", ".join(f"{x:+.1f} % ({m})" for x, m in zip(power, MANOEUVRES)) + ".  " + operating + "  " + added + "  "
        f"On one wing at 60 deg, a split of 0.4 (a faster downstroke) gives {thrust[i4]:+.2f} weights of thrust for "
        f"{100 * (p[i4] / p[i5] - 1):+.0f} % stroke power over the sinusoid: forward thrust by the stroke's shape is "
        "expensive, but these manoeuvres need splits within a few hundredths of 0.5.  Peak power of any one "
        "actuator: SC/TI = " + ", ".join(f"{x:.2f}" for x in peak_one) + "; of all stroke actuators together: "
        + ", ".join(f"{x:.2f}" for x in peak_all) + " (SC's two actuators each carry one wing).",
        "3. *SC needs stroke actuators of higher bandwidth.*  In f_95 no: every stroke actuator here has 95 % of its "
        f"motion's power at or below the {frequency_hz:g} Hz wing beat (f_95 at most {f95:.1f} Hz, the spectrum's "
        "bin there).  In waveform, yes: in its worst stroke cycle SC's "
        f"stroke needs harmonics up to the {sc_harmonic}{_th(sc_harmonic)} (amplitude >= 1 % of the fundamental), "
        f"TI's up to the {ti_harmonic}{_th(ti_harmonic)}, so an SC stroke actuator must follow "
        f"{frequency_hz * sc_harmonic:g} Hz content; and it changes its waveform every cycle.", "",
        "How sure: the success rates carry their 95 % intervals; the power and bandwidth numbers are deterministic "
        "but rest on the quasi-steady aerodynamics (no wake capture, which matters more for SC's asymmetric strokes), "
        "the unprinted stroke inertia J_phi (it moves the peaks, not the means), the illustrative muscle springs "
        "(joint power scales with them) and SC's fixed joint stiffness (chosen so both schemes hover on the same "
        "stroke).  Both full-authority and SC were tuned with the same 18-point grid and score."])


def _th(n: int) -> str:
    return {1: "st", 2: "nd", 3: "rd"}.get(n if n < 20 else n % 10, "th")


def _time(x) -> str:
    return "never" if x is None else f"{x:.2f} s"


def text(results: dict) -> str:
    names = list(results)
    head = "| manoeuvre | quantity | " + " | ".join(names) + " |"
    lines = [head, "|---|---|" + "---:|" * len(names)]

    def row(manoeuvre, label, fmt):
        lines.append(f"| {manoeuvre} | {label} | " + " | ".join(fmt(results[n]["manoeuvres"][manoeuvre]) for n in names) + " |")

    for m in MANOEUVRES:
        row(m, "clean flight: arrival within 5 cm", lambda r: _time(r["arrival_s"]) + (" (crashed)" if r["crashed"] else ""))
        row(m, f"{NOISE[0]:g} mm / {NOISE[1]:g} deg noise: arrive [95 % Wilson], {SEEDS} seeds",
            lambda r: f"{r['rate']:.0%} [{r['ci95'][0]:.0%}, {r['ci95'][1]:.0%}]")
        row(m, "stroke power: mean / positive [W/N]",
            lambda r: f"{r['stroke_mean_W_per_N']:.2f} / {r['stroke_positive_W_per_N']:.2f}")
        row(m, "stroke power peak: any one actuator / all together [W/N]",
            lambda r: f"{r['stroke_peak_W_per_N']:.1f} / {r['stroke_total_peak_W_per_N']:.1f}")
        row(m, "with the air's added mass: mean, perfect spring / no storage; peak [W/N]",
            lambda r: f"{r['added_mass_spring_W_per_N']:.2f} / {r['added_mass_none_W_per_N']:.2f}; "
                      f"{r['added_mass_peak_W_per_N']:.1f}")
        row(m, "joint actuators: positive / peak [W/N]",
            lambda r: f"{r['joint_positive_W_per_N']:.3f} / {r['joint_peak_W_per_N']:.2f}")
        row(m, "bandwidth: stroke f_95 / highest harmonic >= 1 %; joints f_95",
            lambda r: f"{r['stroke_f95_hz']:.1f} Hz / {r['stroke_highest_harmonic']}; {r['joint_f95_hz']:.1f} Hz")
    lines.append("| all | actuators | " + " | ".join(
        f"{ACTUATORS[results[n]['scheme']][0]}; {ACTUATORS[results[n]['scheme']][1]}" for n in names) + " |")
    return "\n".join(lines)


__all__ = ["MANOEUVRES", "CONTROLLERS", "SEEDS", "EFFICIENT_AMPLITUDE_DEG", "actuator_power", "efficient_params",
           "compare", "power_figure", "section", "text", "second_point_text", "claims"]
