"""The report's section "What tunable impedance can do" (issue 12): authority, averaged model, two controllers.

Everything here is flown on the full flapping model unless it says "averaged"; ``make reproduce``
calls :func:`section`.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..analysis import averaged as av, authority
from ..analysis.authority import text as authority_text
from ..analysis.averaged import map_error
from ..control.full_authority import directions, hover_roll, roll_scores, seek_scores, full_authority
from ..params import Params, load_params
from ..results import write_json
from ..sim.scenario_config import make_scenario, IMPULSE_FORCE, IMPULSE_TORQUE
from ..sim.scenarios import fly, paper_controller, fly_batches
from ..sim.trim import flight_setup

VALIDATION_FLIGHTS = ("hover-takeoff", "pitch-tracking", "target-seek", "perturbation")
VALIDATION_TIMES = (2.0, 4.0, 6.0)
NOISE_SCALES = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)  # multiples of the paper's 2 mm / 1 deg
NOISE_FLIGHTS = 200


def averaged_validation(params: Params) -> list[dict]:
    """The Section 7 flights under the paper's controller, full model against averaged model.

    Per flight: the distance between the two positions at VALIDATION_TIMES and at worst, the largest
    attitude difference, and each model's wall time for the flight (compiled, one flight)."""
    s = flight_setup(params)
    ctrl = paper_controller(s)
    rows = []
    for name in VALIDATION_FLIGHTS:
        sc = make_scenario(name=name)
        full, _ = fly(s, sc, ctrl)
        av.fly_averaged(params, sc, ctrl)  # compile
        begin = time.perf_counter()
        fast = av.fly_averaged(params, sc, ctrl)
        wall_avg = time.perf_counter() - begin
        _, wall_full = fly(s, sc, ctrl)
        gap = np.linalg.norm(full.position - fast.position, axis=1)
        t = np.arange(len(gap)) * s.controller.dt
        angle = np.degrees(np.abs(np.angle(np.exp(1j * (full.angles - fast.angles))))).max()
        rows.append({"flight": name, **{f"at_{x:g}s_m": float(gap[np.argmin(np.abs(t - x))]) for x in VALIDATION_TIMES},
                     "max_m": float(gap.max()), "max_angle_deg": float(angle), "wall_full_s": wall_full,
                     "wall_averaged_s": wall_avg, "duration_s": sc.duration_s})
    return rows


def _wilson(successes: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest

    ci = binomtest(successes, n).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


def acceptance(params: Params, controller, log=print) -> dict:
    """Issue 12's acceptance measures for one controller, on the full model."""
    s = flight_setup(params)
    dt = s.controller.dt
    out = {}
    log("  26 directions at 1.2 m and the (1, 1, 1) seek")
    targets = np.vstack([directions(1.2), [1.0, 1.0, 1.0]])
    rec = fly_batches(s, [make_scenario(name="target-seek", target_m=tuple(x), duration_s=7.0) for x in targets],
                      controller=controller)
    sc = seek_scores(rec, targets, dt)
    t = np.arange(rec.position.shape[1]) * dt
    off = np.flatnonzero(np.abs(rec.position[26, :, 2] - 1.0) >= 0.01)
    out.update(directions_reached=int(((sc["arrival_s"][:26] <= 6.0) & (sc["held_m"][:26] <= 0.02)).sum()),
               latest_arrival_s=float(sc["arrival_s"][:26].max()), held_m=float(sc["held_m"][:26].max()),
               crashed=int(sc["crashed"].sum()), seek_arrival_s=float(sc["arrival_s"][26]),
               altitude_settled_s=float(t[off[-1] + 1]) if len(off) and off[-1] < len(t) - 1 else
               (0.0 if not len(off) else math.inf))
    force, torque = np.array(IMPULSE_FORCE), np.array(IMPULSE_TORQUE)
    blows = []
    for scale in (1.0, 2.0):
        for k in range(8):
            a = k * math.pi / 4
            turn = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
            blows.append(make_scenario(name="perturbation", impulse_force_N=tuple(turn @ force),
                                       impulse_torque_Nm=tuple(scale * (turn @ torque))))
    noisy = [make_scenario(name="target-seek", noise_pos_mm=2.0 * scale, noise_ang_deg=1.0 * scale, seed=i)
             for scale in NOISE_SCALES for i in range(NOISE_FLIGHTS)]
    log(f"  the Section 7.5 blow from 8 horizontal directions, torque once and twice, and noise: {NOISE_FLIGHTS} "
        f"seeded target seeks at each of {len(NOISE_SCALES)} levels")
    rec = fly_batches(s, blows + noisy, controller=controller)  # the same compiled batch
    sc = seek_scores(rec.at(slice(0, len(blows))), np.zeros((len(blows), 3)), dt)
    out.update(blows_recovered=int((sc["arrival_s"] <= 4.0).sum()), blows=len(blows),
               latest_recovery_s=float(sc["arrival_s"].max()))
    rates = []
    for level, scale in enumerate(NOISE_SCALES):
        first = len(blows) + level * NOISE_FLIGHTS
        sc = seek_scores(rec.at(slice(first, first + NOISE_FLIGHTS)), np.tile([1.0, 1.0, 1.0], (NOISE_FLIGHTS, 1)), dt)
        ok = int((np.isfinite(sc["arrival_s"]) & ~sc["crashed"]).sum())
        rates.append({"scale": scale, "successes": ok, "rate": ok / NOISE_FLIGHTS, "ci95": _wilson(ok, NOISE_FLIGHTS)})
    log("  hover with 2 deg of roll")
    out.update(roll_scores(hover_roll(params, controller, 2.0), dt))
    out["noise"] = rates
    holds = [r["scale"] for r in rates]
    passing = [r["rate"] >= 0.95 for r in rates]
    upto = 0.0
    for scale, good in zip(holds, passing):
        if not good:
            break
        upto = scale
    out["noise_95_upto_scale"] = upto
    return out


def _rate(r: dict) -> str:
    lo, hi = r["ci95"]
    return f"{r['rate']:.1%} [{lo:.1%}, {hi:.1%}]"


def _upto(r: dict) -> str:
    x = r["noise_95_upto_scale"]
    return f"below {NOISE_SCALES[0]:g} x" if x == 0 else f"{x:g} x ({2 * x:g} mm / {x:g} deg)"


def _time(x: float) -> str:
    return "never" if not math.isfinite(x) else f"{x:.2f} s"


def section(out: Path, log=print) -> str:
    """Write ``out/authority/`` (authority.json, attainable.png) and return the report's section."""
    params = load_params("mahjoubi2012")
    folder = Path(out) / "authority"
    log("Authority: the cycle-mean wrench Jacobian at the hover trim")
    result = authority.control_authority(params)
    write_json(result, folder / "authority.json")
    authority.attainable_figure(params, folder / "attainable.png", result["trim_wrench"])
    log("Averaged model against the full one on the Section 7 flights")

    errors = map_error(params)
    rows = averaged_validation(params)
    controllers = {"mahjoubi2012 (paper)": paper_controller(flight_setup(params)), "full-authority": full_authority(params)}
    results = {}
    for name, ctrl in controllers.items():
        log(f"Acceptance, controller {name}")
        results[name] = acceptance(params, ctrl, log)
    write_json({"validation": rows, "map_error": errors, "acceptance": results}, folder / "summary.json")
    return _text(result, errors, rows, results)


def _text(result: dict, errors: dict, rows: list[dict], results: dict) -> str:
    val = ["| flight (paper's controller) | " + " | ".join(f"at {x:g} s" for x in VALIDATION_TIMES)
           + " | largest | largest attitude difference | wall time full / averaged |",
           "|---|" + "---:|" * (len(VALIDATION_TIMES) + 3)]
    for r in rows:
        val.append(f"| {r['flight']} | " + " | ".join(f"{100 * r[f'at_{x:g}s_m']:.1f} cm" for x in VALIDATION_TIMES)
                   + f" | {100 * r['max_m']:.1f} cm | {r['max_angle_deg']:.2f} deg | "
                   f"{1e3 * r['wall_full_s']:.0f} / {1e3 * r['wall_averaged_s']:.0f} ms |")
    names = list(results)
    a, b = (results[n] for n in names)
    lines = [f"| acceptance (full model) | {names[0]} | {names[1]} |", "|---|---|---|",
             f"| 26 directions at 1.2 m: within 5 cm by 6 s and 2 cm to 7 s | {a['directions_reached']} of 26 | "
             f"{b['directions_reached']} of 26 |",
             f"| ... latest arrival / largest error 6-7 s | {_time(a['latest_arrival_s'])} / {100 * a['held_m']:.1f} cm | "
             f"{_time(b['latest_arrival_s'])} / {100 * b['held_m']:.1f} cm |",
             f"| (1, 1, 1): altitude within 1 cm for good (paper: 3.4 s) / arrival | {_time(a['altitude_settled_s'])} / "
             f"{_time(a['seek_arrival_s'])} | {_time(b['altitude_settled_s'])} / {_time(b['seek_arrival_s'])} |",
             f"| Section 7.5 blow, 8 directions x torque 1 and 2: back within 5 cm by 4 s / latest | "
             f"{a['blows_recovered']} of {a['blows']} / {_time(a['latest_recovery_s'])} | "
             f"{b['blows_recovered']} of {b['blows']} / {_time(b['latest_recovery_s'])} |",
             f"| hover, 2 deg of roll: largest roll after 1 s / largest drift | {a['roll_after_1s_deg']:.3f} deg / "
             f"{100 * a['displacement_m']:.2f} cm | {b['roll_after_1s_deg']:.3f} deg / {100 * b['displacement_m']:.2f} cm |"]
    for ra, rb in zip(a["noise"], b["noise"]):
        lines.append(f"| noise {2 * ra['scale']:g} mm / {ra['scale']:g} deg: {NOISE_FLIGHTS} seeded (1, 1, 1) seeks "
                     f"arrive [95 % Wilson] | {_rate(ra)} | {_rate(rb)} |")
    lines.append(f"| noise up to which >= 95 % arrive (multiples of 2 mm / 1 deg tried: "
                 f"{', '.join(f'{x:g}' for x in NOISE_SCALES)}) | {_upto(a)} | {_upto(b)} |")
    worst = max(errors.values())
    return "\n".join([
        "### Control authority at the hover trim", "", authority_text(result), "",
        "The five inputs command five of the six wrench components on their own (F_x through the common set "
        "point, F_z through the common stiffness, roll M_x through differential stiffness, M_y through the "
        "stroke bias, yaw M_z through differential set points); the sixth, the lateral force F_y, is only "
        "reached together with roll and yaw moments, so the sideways force must come from attitude: roll the "
        "lift vector, as a helicopter does.  Attainable set: `authority/attainable.png`.", "",
        "### The stroke-averaged model", "",
        f"Wrench map: 33 x 25 nodes over (1/k_rot, psi_0), bilinear; largest interpolation error at the cell "
        f"centres {worst:.1e} (weights, or weight x R_0 for moments).  Distance between the averaged and the full "
        "model's positions, same controller and inputs:", "", *val, "",
        "The averaged model starts at rest (the full one in its periodic hover, with its millimetre ripple) and "
        "has no 25 Hz shaking; the paper's hybrid controller switches modes on thresholds, which turns small "
        "differences into the centimetres above.  Its speed: `make bench`.", "",
        "### The paper's controller and the full-authority controller", "", *lines, "",
        "The full-authority controller (`--controller full-authority`, `wingbeat.control.full_authority`) is designed "
        "and tuned on the averaged model (`python -m wingbeat.control.full_authority`) and flown here on the full one."])
