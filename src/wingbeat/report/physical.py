"""The report's physical-flight section (issue 23): the paper's questions on a vehicle that can exist.

`wingbeat-physical` (body-relative wings, the inertia of a stated body) through the design command
(trim placement, then the periodic LQG of :mod:`wingbeat.control.periodic`), and the same placed vehicle
under the paper's controller, full-authority and split-cycle: hover, the (1, 1, 1) seek, the Section 7.5
blow and the Section 7.4 noise study at 2 mm / 1 deg, each controller's flights one batch.
"""

from __future__ import annotations

import math
from pathlib import Path

import jax
import numpy as np

from ..control.full_authority import seek_scores
from ..control.periodic import design_report
from ..control.registry import get_controller
from ..control.protocol import scheme_of
from ..params import load_params
from ..results import write_json
from ..sim.scenario_config import IMPULSE_TORQUE, make_scenario
from ..sim.scenarios import fly_batches
from ..sim.trim import flight_setup
from .ti_vs_sc import actuator_power

PRESET = "wingbeat-physical"
CONTROLLERS = ("mahjoubi2012", "full-authority", "split-cycle", "periodic-split-cycle", "periodic")
AVERAGED = ("mahjoubi2012", "full-authority", "split-cycle")  # designed on the stroke-averaged model
NOISE_FLIGHTS = {"periodic": 200}  # seeds of the noise study, flown with the rest; any other controller flies
OTHER_NOISE_FLIGHTS = 100          # this many, unless its seek without noise crashed
DURATION_S = 7.0  # the (1, 1, 1) seek arrives by 4.6 s; the blow and its recovery are over by 3 s
SEED = 2012


def _wilson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return float(ci.low), float(ci.high)


def blow_torque(params) -> tuple[float, float, float]:
    """Section 7.5's torque scaled by this body's inertia over Eq 36's, axis by axis: the same change of
    body rates (0.4 rad/s about each axis) as the paper's blow gives the paper's vehicle.  Unscaled, it
    would spin a body 2,600 times lighter in roll at 1,000 rad/s."""
    paper = load_params().body
    ratio = np.array(params.body.inertia_diagonal) / np.array([paper.J_xx, paper.J_yy, paper.J_zz])
    return tuple(float(x) for x in np.array(IMPULSE_TORQUE) * ratio)


def _flights(params, n_noise: int) -> list:
    seek = dict(name="target-seek", target_m=(1.0, 1.0, 1.0), duration_s=DURATION_S)
    return ([make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=DURATION_S), make_scenario(**seek),
             make_scenario(name="perturbation", duration_s=DURATION_S, impulse_torque_Nm=blow_torque(params))]
            + [make_scenario(**seek, noise_pos_mm=2.0, noise_ang_deg=1.0, seed=SEED + i) for i in range(n_noise)])


def fly_controller(params, name: str, controller=None, log=print) -> dict:
    """One controller's batch on the placed vehicle: hover, seek, blow and noise study outcomes."""
    controller = get_controller(name, params) if controller is None else controller
    s = flight_setup(params, scheme_of(controller))
    # the design expected to fly flies its noise study in the same batch (one compiled program); any other
    # controller flies it only if its seek without noise did not crash
    n_noise = NOISE_FLIGHTS.get(name, 0)
    flights = _flights(params, max(n_noise, OTHER_NOISE_FLIGHTS))
    log(f"Physical flight: {name}, hover, seek, blow{f' and {n_noise} noisy seeks' if n_noise else ''} ({DURATION_S:g} s)")
    rec = fly_batches(s, flights[:3 + n_noise], controller=controller)  # one program for both batches
    if not n_noise and not rec.crash[1].any():
        n_noise = OTHER_NOISE_FLIGHTS
        log(f"Physical flight: {name}, {n_noise} noisy seeks")
        noisy = fly_batches(s, flights[3:3 + n_noise], controller=controller)
        rec = jax.tree_util.tree_map(lambda a, b: np.concatenate([a, b]), rec, noisy)
    flights = flights[:3 + n_noise]
    dt = s.controller.dt
    t = np.arange(rec.position.shape[1]) * dt
    crash_time = [float(t[np.argmax(c != 0)]) if c.any() else None for c in rec.crash]
    err = np.linalg.norm(rec.position - np.array([f.target_m for f in flights])[:, None], axis=-1)
    seeks = seek_scores(rec.at(slice(1, None)), np.array([f.target_m for f in flights[1:]]), dt)
    noise_ok = np.isfinite(seeks["arrival_s"][2:]) & ~seeks["crashed"][2:]
    k = int(noise_ok.sum())
    lo, hi = _wilson(k, n_noise) if n_noise else (None, None)
    power = {}
    for i, what in ((0, "hover"), (1, "seek")):  # power and bandwidth of the flights that did not crash
        if crash_time[i] is None:
            a = actuator_power(s, params, rec.at(i))
            power[what] = {k: a[k] for k in ("stroke_positive_W_per_N", "stroke_peak_W_per_N", "joint_absolute_W_per_N",
                                             "joint_f95_hz", "stroke_f95_hz")}
    return {
        "controller": name,
        "hover": {"crash_s": crash_time[0], "max_drift_after_2s_m": float(err[0, t >= 2.0].max())},
        "seek": {"crash_s": crash_time[1], "arrival_s": _finite(seeks["arrival_s"][0]), "final_error_m": float(err[1, -1])},
        "perturbation": {"crash_s": crash_time[2], "final_error_m": float(err[2, -1]),
                         "recovered": bool(crash_time[2] is None and err[2, -1] < 0.05)},
        "noise": {"flights": n_noise, "arrived": k, "rate": k / n_noise if n_noise else None, "ci95": [lo, hi],
                  "crashed": int(seeks["crashed"][2:].sum()),
                  "median_arrival_s": _finite(np.median(seeks["arrival_s"][2:][noise_ok])) if k else None},
        "power": power,
    }


def _hover_power_text(rows) -> str:
    """Hover stroke power, TI's periodic design against SC's, where both hover."""
    power = {r["controller"]: r["power"]["hover"]["stroke_positive_W_per_N"] for r in rows if "hover" in r["power"]}
    if "periodic" not in power or "periodic-split-cycle" not in power:
        return ""
    ti, sc = power["periodic"], power["periodic-split-cycle"]
    return (f"Hovering, SC's stroke costs {sc:.1f} W/N against TI's {ti:.1f} ({sc / ti - 1:+.0%}): TI's placed trim sits at "
            f"60 % of the stiffness range, SC's passive joints at `split_cycle.k_rot` (the default vehicle's trim, softer), "
            f"so on this vehicle the power comparison turns on where each scheme's joints sit, not on the scheme.")


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _outcome(crash_s, ok_text: str) -> str:
    return f"crashed at {crash_s:.2f} s" if crash_s is not None else ok_text


def section(out: Path, log=print) -> str:
    """Design, fly, write ``out/physical/summary.json`` and return the report's text."""
    base = load_params(PRESET)
    log(f"Physical flight: trim placement and periodic design ({PRESET})")
    report, params, d = design_report(base)
    periodic = d.controller
    rows = [fly_controller(params, name, periodic if name == "periodic" else None, log) for name in CONTROLLERS]
    sc_periodic = next(r for r in rows if r["controller"] == "periodic-split-cycle")
    rows[-1]["design_wall_s"] = report["wall_s"]
    write_json({"design": report, "flights": rows}, Path(out) / "physical" / "summary.json")

    pl, cl, ol = report["placement"], report["closed_loop"], report["open_loop"]
    lines = [f"Trim placement chose a stroke amplitude of {pl['amplitude_deg']:.2f} deg (the preset's {pl['preset_amplitude_deg']:g}), "
             f"which puts the hover trim at {pl['fraction']:.0%} of the stiffness range (the hovering orbit's k_rot "
             f"{pl['k_rot']:.4g} N m/rad).  Open loop the orbit's largest Floquet multiplier is {ol['largest_multiplier']:.3f} per "
             f"stroke ({ol['growth_rate_per_s']:+.2f} 1/s); the periodic LQG's closed loop {cl['largest_multiplier']:.3f} "
             f"({cl['growth_rate_per_s']:+.2f} 1/s), its filter {cl['filter_largest_multiplier']:.3f}.  All {len(CONTROLLERS)} controllers fly "
             f"this placed vehicle, {DURATION_S:g} s flights.",
             "",
             "The Section 7.5 blow keeps its force and the change of body rates it gives the paper's vehicle: its torque is "
             "scaled by this body's inertia over Eq 36's, axis by axis.",
             "",
             "| controller | hover | (1, 1, 1) seek | Section 7.5 blow | noise 2 mm / 1 deg: arrived (95 % interval) |",
             "|---|---|---|---|---|"]
    for r in rows:
        h, s, p, n = r["hover"], r["seek"], r["perturbation"], r["noise"]
        seek = _outcome(s["crash_s"], f"arrived {s['arrival_s']:.2f} s" if s["arrival_s"] is not None
                        else f"not within 5 cm ({100 * s['final_error_m']:.1f} cm at the end)")
        blow = _outcome(p["crash_s"], "recovered" if p["recovered"] else f"{100 * p['final_error_m']:.1f} cm off at the end")
        crashed = f", {n['crashed']} crashed" if n["crashed"] else ""
        hover = _outcome(h["crash_s"], f"held, {1000 * h['max_drift_after_2s_m']:.1f} mm after 2 s")
        noise = (f"{n['arrived']}/{n['flights']} = {n['rate']:.0%} [{n['ci95'][0]:.0%}, {n['ci95'][1]:.0%}]{crashed}"
                 if n["flights"] else "not flown: the seek without noise crashed")
        lines.append(f"| {r['controller']} | {hover} | {seek} | {blow} | {noise} |")
    lines += ["", "A crash time here is when round-off, grown on the unstable orbit, tips the vehicle over: the last bits "
              "of the arithmetic (another CPU, another compiled form of the same integrator) move it by tenths of a "
              "second; that the flight crashes does not move."]
    lines += ["", "Power and bandwidth (the flights that did not crash; W per N of weight; TI has one stroke actuator for both wings, SC one per wing; "
              "body-relative forces as flown):", "",
              "| controller | flight | stroke power (mean positive) | stroke peak | joint muscles | joint f95 |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        for what, a in r["power"].items():
            lines.append(f"| {r['controller']} | {what} | {a['stroke_positive_W_per_N']:.1f} | {a['stroke_peak_W_per_N']:.1f} "
                         f"| {a['joint_absolute_W_per_N']:.3g} | {a['joint_f95_hz']:.1f} Hz |")
    ok = rows[-1]
    held = [r["controller"] for r in rows if r["controller"] in AVERAGED and r["hover"]["crash_s"] is None]
    lines += ["", (f"What holds of the paper's conclusion on this vehicle: tuning the wing joints alone (the five TI inputs, "
                   f"roll through differential stiffness) flies it, at the paper's 100 Hz and with its sensing, once the "
                   f"controller is designed from the full periodic model: the periodic LQG "
                   f"{'holds hover and seeks' if ok['hover']['crash_s'] is None and ok['seek']['arrival_s'] else 'does not fly it'}"
                   f"{', recovers from the blow' if ok['perturbation']['recovered'] else ', but does not recover from the blow'}"
                   f", and {ok['noise']['arrived']} of {ok['noise']['flights']} noisy seeks arrive.  What does not hold: "
                   + ("no controller designed on the stroke-averaged model holds it" if not held else
                      f"the controllers designed on the stroke-averaged model crash in the seek, and only "
                      f"{', '.join(held)} holds hover")
                   + f".  Split-cycle designed by the same periodic method (`periodic-split-cycle`: passive joints, each "
                   f"wing's stroke amplitude and split and the stroke bias as inputs, the same tolerances and reference limits) "
                   f"{'holds hover' if sc_periodic['hover']['crash_s'] is None else 'crashes in hover'} and "
                   + ("arrives in the (1, 1, 1) seek" if sc_periodic["seek"]["arrival_s"] is not None else
                      "does not complete the (1, 1, 1) seek" + (f" (crashed at {sc_periodic['seek']['crash_s']:.2f} s)"
                                                                 if sc_periodic["seek"]["crash_s"] is not None else ""))
                   + ": with controllers designed alike, TI " + ("and SC both fly this vehicle" if sc_periodic["seek"]["arrival_s"] is not None
                                                                 else "flies the manoeuvre SC does not") + ".  "
                   + _hover_power_text(rows))]
    return "\n".join(lines)


__all__ = ["section", "fly_controller", "CONTROLLERS"]
