"""The report's moving-air section (issue 11): passive damping, the physical vehicle, gust tolerance."""

from __future__ import annotations

import math
from pathlib import Path

from ..analysis.stability import counter_force_estimate, derivatives
from ..params import load_params
from ..sim.trim import flight_setup
from ..studies.study import make_config, run_study
from .flight import fly

PHYSICAL = "wingbeat-physical"
GUST_LEVELS = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0)   # m/s, peak of a 0.5 s 1-cosine gust
GUST_HEADINGS = (0.0, 90.0, 180.0, 270.0)       # deg: from ahead of the vehicle... to its right
GUST_STUDY = dict(kind="wind", disturbance="gust", runs=1, seed=2012, duration_s=6.0, wind_m_s=GUST_LEVELS,
                  direction_deg=GUST_HEADINGS, gust_length_s=0.5, chunk_size=24)
# (aerodynamics, its --set items, controller): the paper's controller in both aerodynamics, and the
# full-authority controller (issue 12) in the paper's
CASES = (("paper's (wings see only the stroke)", (), "mahjoubi2012"),
         ("body-relative", ("aero.body_relative=true",), "mahjoubi2012"),
         ("paper's (wings see only the stroke)", (), "full-authority"))


def _g(x: float) -> str:
    return f"{x:.3g}"


def damping_table(log=print) -> tuple[str, object]:
    """Stroke-averaged derivatives of the physical vehicle at hover beside Table 2 and the estimate."""
    params = load_params(PHYSICAL)
    log(f"Moving air: stroke-averaged damping derivatives ({PHYSICAL})")
    s = flight_setup(params)
    d = derivatives(s)
    est = counter_force_estimate(s)
    paper = load_params()
    b_v, b_w = paper.body.b_v, paper.body.b_omega
    rows = [
        ("dF_x/du (surge)", d.force_velocity[0, 0], est["dFx_du"], f"-2 b_v abs(v): 0 at hover, {_g(-2 * b_v)} at 1 m/s", "N s/m"),
        ("dF_y/dv (sway)", d.force_velocity[1, 1], est["dFy_dv"], f"-2 b_v abs(v): 0 at hover, {_g(-2 * b_v)} at 1 m/s", "N s/m"),
        ("dF_z/dw (heave)", d.force_velocity[2, 2], None, f"-2 b_v abs(v): 0 at hover, {_g(-2 * b_v)} at 1 m/s", "N s/m"),
        ("dM_x/dp (roll)", d.moment_rate[0, 0], est["dMx_dp"], f"-b_omega = {_g(-b_w)}", "N m s"),
        ("dM_y/dq (pitch)", d.moment_rate[1, 1], None, f"-b_omega = {_g(-b_w)}", "N m s"),
        ("dM_z/dr (yaw)", d.moment_rate[2, 2], None, f"-b_omega = {_g(-b_w)}", "N m s"),
    ]
    lines = ["| derivative | flapping wings (ours) | first-order estimate | Table 2's stand-in | unit |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {_g(v)} | {'-' if e is None else _g(e)} | {t} | {u} |" for name, v, e, t, u in rows]
    coupling = (f"Largest couplings: dM_y/du = {_g(d.moment_velocity[1, 0])} N s (a surge pitches the nose up), "
                f"dM_x/dv = {_g(d.moment_velocity[0, 1])} N s, dF_x/dq = {_g(d.force_rate[0, 1])} N s.")
    return "\n".join(lines) + "\n\n" + coupling, s


def physical_section(setup, log=print) -> str:
    """Section 7 with the physical vehicle and the paper's controller, beside the inertia it uses."""
    params = load_params(PHYSICAL)
    jxx, jyy, jzz = params.body.inertia_diagonal
    paper = load_params().body
    lines = [f"Inertia (kg m^2): J_xx = {_g(jxx)}, J_yy = {_g(jyy)}, J_zz = {_g(jzz)}, against Eq 36's printed "
             f"{_g(paper.J_xx)}, {_g(paper.J_yy)}, {_g(paper.J_zz)}.  Hover trim: k_rot = {setup.trim.k_rot:.4g} N m/rad, "
             f"beta = {math.degrees(setup.trim.beta):.2f} deg, psi_0 = {math.degrees(setup.trim.psi_0):.2f} deg.", "",
             "| experiment (paper's controller, unchanged) | outcome |", "|---|---|"]
    quiet = {"impulse_force_N": (0.0, 0.0, 0.0), "impulse_torque_Nm": (0.0, 0.0, 0.0)}
    for label, name, fields in (("hover, nothing happening", "perturbation", quiet), ("hover-takeoff", "hover-takeoff", {}),
                                ("pitch-tracking", "pitch-tracking", {}), ("target-seek", "target-seek", {}),
                                ("perturbation", "perturbation", {})):
        log(f"Moving air: {label} with {PHYSICAL}")
        s = fly(params, name, **fields).summary
        outcome = (f"crashed at {s['crash_time_s']:.2f} s ({s['crash_reason'].split(' between')[0]}), "
                   f"largest roll {s['max_abs_roll_deg']:.0f} deg" if s["crashed"]
                   else f"final error {s['final_error_m']:.3f} m, arrival {s['arrival_time_s']}")
        lines.append(f"| {label} | {outcome} |")
    return "\n".join(lines)


def gust_section(out: Path, log=print) -> str:
    """The paper's controller in 1-cosine gusts: hovering (held within 5 cm) and the target seek."""
    lines = ["| controller | aerodynamics | experiment | gust peak [m/s] held / reached in all 4 directions | first failing |",
             "|---|---|---|---|---|"]
    for label, sets, controller in CASES:
        for scenario, start, key in (("perturbation", 2.0, "held"), ("target-seek", 2.0, "success")):
            config = make_config(**GUST_STUDY, scenario=scenario, gust_start_s=start, sets=sets, controller=controller)
            folder = out / "wind-study" / f"{scenario}-{'relative' if sets else 'paper'}-{controller}"
            log(f"Moving air: {config.flights} {scenario} flights in gusts ({controller}, {label} aerodynamics)")
            summary = run_study(folder, config, progress=False, log=log)
            ok = {w: all(p[f"{key}_rate"] == 1.0 for p in summary["pairs"] if p["wind_m_s"] == w) for w in GUST_LEVELS}
            passed = [w for w in GUST_LEVELS if all(ok[v] for v in GUST_LEVELS if v <= w)]
            failing = [p for p in summary["pairs"] if p[f"{key}_rate"] < 1.0]
            first = min(failing, key=lambda p: (p["wind_m_s"], p["direction_deg"]), default=None)
            what = "hover (held within 5 cm)" if key == "held" else "target seek (reached by 6 s)"
            lines.append(f"| {controller} | {label} | {what} | {f'up to {max(passed):g}' if passed else 'not even in still air'} | "
                         + ("none" if first is None else f"{first['wind_m_s']:g} m/s towards {first['direction_deg']:g} deg")
                         + " |")
    return "\n".join(lines)


def section(out: Path, log=print) -> str:
    table, setup = damping_table(log)
    return SECTION.format(damping=table, physical=physical_section(setup, log), gusts=gust_section(out, log),
                          levels=", ".join(f"{w:g}" for w in GUST_LEVELS))


SECTION = """The paper's blade elements see only the stroke; Table 2's b_v and b_omega stand in for the damping
the wings would give.  With body-relative blade elements (`aero.body_relative`, docs/conventions.md,
"Moving air") that damping comes from the wings themselves (the flapping counter-force and torque).

**Passive damping at hover** (`{PHYSICAL}`, body held level at its hover trim, wing pitch periodic,
averaged over a stroke; the estimate linearises the translational force alone, docs/reproduction.md
section 11):

{damping}

**The physically consistent vehicle** (`{PHYSICAL}`: body-relative aerodynamics, inertia of a stated
geometry, b_v and b_omega of the body alone; docs/reproduction.md section 11), flown through Section 7
by the paper's controller with nothing retuned:

{physical}

Its roll diverges under that controller from whatever small asymmetry starts it (in hover, round-off
alone), so these crash times move by about a tenth of a second with any change of rounding: a trim
compiled differently moved them from 1.00-1.12 s to 0.99 s, and integrating a single flight's body and
wings as arrays to 1.00-1.17 s.  That it crashes within about a second does not move.

**Gusts** (preset `mahjoubi2012`, the paper's controller and the full-authority one, no sensor noise; a 0.5 s 1-cosine gust from
t = 2 s, peaks {levels} m/s, towards 0, 90, 180 and 270 deg, i.e. from behind, from the right, from ahead and
from the left; one flight per cell, since nothing else is random):

{gusts}

Files: `wind-study/<experiment>-<aerodynamics>-<controller>/` (results.nc, summary.json, success.png).
""".replace("{PHYSICAL}", PHYSICAL)
