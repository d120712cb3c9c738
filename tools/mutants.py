"""Mutation trial of the test suite (`make mutants`; not part of CI).

Each mutation is one plausible one-line physics bug: (file under src/wingbeat, exact original text,
replacement, the tests that should catch it).  The script first checks that every original text occurs
exactly once (a file edited since the list was written makes it stop, naming the stale patterns), then
copies src/ and tests/ to a temporary folder once and, for each mutation in turn, writes the mutated
file there, runs its tests (stopping at the first failure; tests marked ``source_guard`` are not run,
see :func:`run_tests`), reports the test that caught it and puts the file back.  The caches are off
(``WINGBEAT_CACHE_DIR=off``, which tests/conftest.py keeps).  The working tree is never touched.
Exit status: 0 if every mutation is caught, 1 if one is missed, 2 on a stale pattern.

    python tools/mutants.py            # all of them
    python tools/mutants.py body aero  # those whose name contains one of the words
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path("src/wingbeat")
TIMEOUT_S = 900  # a mutation that makes the tests hang counts as caught, and says so


class Mutant(NamedTuple):
    name: str
    file: str      # relative to src/wingbeat
    original: str  # must occur exactly once in the file
    mutated: str
    tests: tuple[str, ...]  # pytest arguments


AERO = ("tests/test_aero.py", "tests/test_wing.py")
WING = ("tests/test_wing.py",)
BODY = ("tests/test_body.py",)
VEHICLE = ("tests/test_vehicle.py",)
CONTROL = ("tests/test_controller.py",)

MUTANTS = [
    # aerodynamics (Eqs 18-26, 30-31)
    Mutant("aero: C_N ~ sin^2 alpha", "physics/aero.py", "return C_N_max * sin_alpha", "return C_N_max * sin_alpha**2", AERO),
    Mutant("aero: C_T ~ cos 2 alpha, not its square", "physics/aero.py", "C_T_max * cos_2alpha**2", "C_T_max * cos_2alpha", AERO),
    Mutant("aero: C_T cutoff at 40 deg", "params.py",
           '"angle of attack above which C_T = 0 (Eq 19; model mahjoubi2012)", default=45.0',
           '"angle of attack above which C_T = 0 (Eq 19; model mahjoubi2012)", default=40.0', AERO),
    Mutant("aero: rotational force along the pitch velocity", "physics/aero.py",
           "f_rot = -model.K_rot * jnp.abs(phi_dot) * psi_dot", "f_rot = model.K_rot * jnp.abs(phi_dot) * psi_dot", AERO),
    Mutant("aero: lift projection sign", "physics/aero.py", "jnp.sign(sin_psi))\n    lift = f_n * sin_psi - f_t * cos_psi",
           "jnp.sign(sin_psi))\n    lift = f_n * sin_psi + f_t * cos_psi", AERO),
    Mutant("aero: thrust projection drops F_Tn", "physics/aero.py",  # the paper's form, not the body-relative one
           "thrust = f_n * cos_psi + f_t * sin_psi\n    return WingForces(f_n, f_t, lift, thrust)\n\n\nclass",
           "thrust = f_n * cos_psi\n    return WingForces(f_n, f_t, lift, thrust)\n\n\nclass", AERO),
    # wing pitch (Eqs 22, 29)
    Mutant("wing: spring pulls towards -psi_0", "physics/wing.py", "- k_rot * (psi - psi_0)) / model.J",
           "- k_rot * (psi + psi_0)) / model.J", WING),
    Mutant("wing: hinge damping dropped", "physics/wing.py", "(model.z_cop * f_normal - model.b * psi_dot",
           "(model.z_cop * f_normal - 0.0 * psi_dot", WING),
    Mutant("wing: stroke rate sign", "physics/wing.py", "-model.phi_0 * (model.omega * rate) * jnp.sin(theta)",
           "model.phi_0 * (model.omega * rate) * jnp.sin(theta)", WING),
    Mutant("wing: step for one step per cycle more (off by one)", "physics/wing.py", "h = 2 * jnp.pi / model.omega / steps",
           "h = 2 * jnp.pi / model.omega / (steps + 1)", WING),
    Mutant("wing: stroke frequency in Hz as rad/s", "physics/wing.py", 'omega=2 * math.pi * get("stroke.frequency_hz")',
           'omega=math.pi * get("stroke.frequency_hz")', WING),
    # planform (Eqs 23-25, 27)
    Mutant("planform: Eq 23 with int c r", "physics/planform.py", "translational=0.5 * m_12,",
           "translational=0.5 * planform.moment(1, 1),", ("tests/test_planform.py",)),
    Mutant("planform: z_CoP with int c^2 r", "physics/planform.py", "z_cop=cop_chord_fraction * planform.moment(2, 2) / m_12",
           "z_cop=cop_chord_fraction * planform.moment(2, 1) / m_12", ("tests/test_planform.py",)),
    # rigid body (Eqs 32-33)
    Mutant("body: omega x v dropped (x)", "physics/body.py", "force[0] / model.mass - drag * ax - gx - (r_ * vz - s_ * vy)",
           "force[0] / model.mass - drag * ax - gx", BODY),
    Mutant("body: omega x v with the wrong sign (z)", "physics/body.py", "- gz - (p * vy - r_ * vx)", "- gz + (p * vy - r_ * vx)",
           BODY),
    Mutant("body: gyroscopic term sign (roll)", "physics/body.py", "(torque[0] - (jz - jy) * r_ * s_", "(torque[0] + (jz - jy) * r_ * s_",
           BODY),
    Mutant("body: gyroscopic term sign (pitch)", "physics/body.py", "(torque[1] - (jx - jz) * s_ * p", "(torque[1] + (jx - jz) * s_ * p",
           BODY),
    Mutant("body: gravity's body z with swapped axes", "physics/body.py", "model.g * (1 - 2 * (x * x + y * y))",
           "model.g * (1 - 2 * (x * x + z * z))", BODY),
    Mutant("body: quaternion kinematics sign", "physics/body.py", "0.5 * (w * r_ - x * s_ + z * p)", "0.5 * (w * r_ + x * s_ + z * p)",
           BODY),
    Mutant("body: linear instead of quadratic drag", "physics/body.py",
           "drag = model.b_v * jnp.where(speed2 > 0, jnp.sqrt(jnp.where(speed2 > 0, speed2, 1.0)), 0.0) / model.mass",
           "drag = model.b_v / model.mass", BODY),
    Mutant("body: yaw sign in the ZXY angles", "physics/body.py", "yaw = jnp.arctan2(-r[0, 1], r[1, 1])",
           "yaw = jnp.arctan2(r[0, 1], r[1, 1])", BODY),
    # vehicle geometry (Eqs 34-35, 37) and integrator
    Mutant("vehicle: Eq 34 lateral sign", "physics/vehicle.py", "fx, fy, fz = thrust * cos_phi, -side * thrust * sin_phi, lift",
           "fx, fy, fz = thrust * cos_phi, side * thrust * sin_phi, lift", VEHICLE),
    Mutant("vehicle: U swings backwards with phi", "physics/vehicle.py", "u = model.U_0 + model.r_cop * sin_phi",
           "u = model.U_0 - model.r_cop * sin_phi", VEHICLE),
    Mutant("vehicle: H with 1 + cos psi", "physics/vehicle.py", "h = model.H_0 + z * (1.0 - cos_psi)", "h = model.H_0 + z * (1.0 + cos_psi)",
           VEHICLE),
    Mutant("vehicle: pitch moment of the cross product reversed", "physics/vehicle.py", "h * fx - u * fz,", "u * fz - h * fx,", VEHICLE),
    Mutant("vehicle: stroke bias subtracted (Eq 37)", "physics/vehicle.py", "phi = w.phi_0 * jnp.cos(w.omega * t) + act.beta",
           "phi = w.phi_0 * jnp.cos(w.omega * t) - act.beta", VEHICLE),
    Mutant("vehicle: CoP span from the CoM, not the root", "physics/vehicle.py", "b.R_0 - b.W_body / 2, c.beta_crossover",
           "b.R_0, c.beta_crossover", VEHICLE),
    Mutant("vehicle: body midpoint wrench one wing step early", "physics/vehicle.py", "if i + 1 == half:",
           "if i + 2 == half:", VEHICLE),
    Mutant("vehicle: actuator lag twice as fast", "physics/vehicle.py", "return target + (x - target) * jnp.exp(-rate * sigma)",
           "return target + (x - target) * jnp.exp(-2 * rate * sigma)", VEHICLE),
    # joint (Eqs 3, 14)
    Mutant("joint: k_rot without the factor 2", "physics/joint.py", "return 2 * R**2 * (joint.A * x_c + joint.B), x_d / R",
           "return R**2 * (joint.A * x_c + joint.B), x_d / R", ("tests/test_joint.py",)),
    Mutant("joint: springs swapped", "physics/joint.py", "return x_c - R * d_psi, x_c + R * d_psi", "return x_c + R * d_psi, x_c - R * d_psi",
           ("tests/test_joint.py",)),
    # presets and controller limits
    Mutant("preset: b_psi 5.8e-6", "presets/mahjoubi2012.toml", "b_psi = 5.7e-6", "b_psi = 5.8e-6", WING),
    Mutant("preset: CoP ahead by default (U_0 sign)", "params.py", "default=-5.8e-3)", "default=5.8e-3)", VEHICLE),
    Mutant("controller: set-point limit 20 deg", "params.py", '"set-point limit (Section 6.3)", default=15.0',
           '"set-point limit (Section 6.3)", default=20.0', CONTROL),
    Mutant("controller: one control sample per stroke too many (off by one)", "control/protocol.py",
           "return max(1, round(params.controller.rate_hz / params.stroke.frequency_hz))",
           "return max(1, round(params.controller.rate_hz / params.stroke.frequency_hz) + 1)", VEHICLE),
    # the pure controller functions (Sections 6.1-6.3, Eq 38)
    Mutant("controller: pitch PI sign", "control/mahjoubi2012.py", "beta = jnp.clip(-(model.pitch_Kp * error", "beta = jnp.clip((model.pitch_Kp * error",
           CONTROL),
    Mutant("controller: no reversed reference speed", "control/mahjoubi2012.py", "jnp.clip(error / model.slow_radius, -1.0, 1.0)",
           "jnp.clip(error / model.slow_radius, 0.0, 1.0)", CONTROL),
    Mutant("controller: hold released at the hold error", "control/mahjoubi2012.py", "jnp.abs(error) <= model.release_error",
           "jnp.abs(error) <= model.hold_error", CONTROL),
    Mutant("controller: Eq 38 on the upper wing", "control/mahjoubi2012.py", "left_down = roll < 0", "left_down = roll > 0", CONTROL),
    Mutant("controller: Eq 38 without |roll|", "control/mahjoubi2012.py", "1.0 - model.eta * jnp.abs(roll)", "1.0 - model.eta * roll",
           CONTROL),
    Mutant("controller: derivative term sign", "control/mahjoubi2012.py", "Kp * error - Kd * speed", "Kp * error + Kd * speed", CONTROL),
    # the kinds of bug a held-out trial found unseen (issue 21): moving air, sensors, power, the newer modules
    Mutant("wind: frozen turbulence carried upwind", "physics/wind.py",
           "tau = t - field.frozen * (jnp.dot(jnp.asarray(position), adv) / jnp.dot(adv, adv))",
           "tau = t + field.frozen * (jnp.dot(jnp.asarray(position), adv) / jnp.dot(adv, adv))", ("tests/test_wind.py",)),
    Mutant("wind: vertical Dryden component on the longitudinal filter", "physics/wind.py",
           "        if i == 0:\n            out.append(([sig * math.sqrt(2 * L",
           "        if i in (0, 2):\n            out.append(([sig * math.sqrt(2 * L", ("tests/test_wind.py",)),
    Mutant("plant: fractional-latency weights swapped", "sim/plant.py",
           "(1.0 - f) * history[m] + f * history[m + 1]", "f * history[m] + (1.0 - f) * history[m + 1]",
           ("tests/test_latency.py",)),
    Mutant("vehicle: body-relative omega x root, a sign in z", "physics/vehicle.py", "vz + p * y0 - q * u0", "vz + p * y0 + q * u0",
           ("tests/test_body_relative.py",)),
    Mutant("vehicle: body-relative omega x span, a sign in z", "physics/vehicle.py", "side * p * cos_phi - q * sin_phi",
           "side * p * cos_phi + q * sin_phi", ("tests/test_body_relative.py",)),
    Mutant("power: muscle 1's rate without the set point's", "analysis/power.py", "spring_force(joint, d1) * (x_c_dot + x_d_dot)",
           "spring_force(joint, d1) * x_c_dot", ("tests/test_power.py",)),
    Mutant("power: rotational thrust share with sin psi", "analysis/power.py", "psi_dot * jnp.cos(psi)  # Eq 25's part of F_T",
           "psi_dot * jnp.sin(psi)  # Eq 25's part of F_T", ("tests/test_power.py",)),
    Mutant("split_cycle: upper amplitude limit in degrees", "control/split_cycle.py",
           "upper = np.array([*[math.radians(sc.amplitude_max_deg)] * 2,", "upper = np.array([*[sc.amplitude_max_deg] * 2,",
           ("tests/test_split_cycle_limits.py",)),
    Mutant("averaged: the impulse's torque from its force", "analysis/averaged.py", "tuple(overlap[i] * impulse.torque))",
           "tuple(overlap[i] * impulse.force))", ("tests/test_averaged_impulse.py",)),
    Mutant("authority: stiffness scaled by the full range", "analysis/authority.py", "half_k = 0.5 * (c.k_max - c.k_min)",
           "half_k = c.k_max - c.k_min", ("tests/test_authority_scales.py",)),
    Mutant("envs: observed velocity reversed", "sim/envs.py", "rates = (now - past) / T", "rates = (past - now) / T",
           ("tests/test_envs_observations.py",)),
    Mutant("envs: angle noise in degrees as radians", "sim/envs.py", "[math.radians(noise_ang_deg)] * 3", "[noise_ang_deg] * 3",
           ("tests/test_envs_observations.py",)),
    Mutant("study: noise seed without the position level", "studies/study.py",
           '"flight_seed": _seed(config.seed, _bits(pos), _bits(ang), r)', '"flight_seed": _seed(config.seed, _bits(ang), r)',
           ("tests/test_study_flights.py",)),
    Mutant("study: gust heading from +y", "studies/study.py", "direction = (math.cos(heading), math.sin(heading), 0.0)",
           "direction = (math.sin(heading), math.cos(heading), 0.0)", ("tests/test_study_flights.py",)),
    Mutant("floquet: the design verdict blind to the averaged model's own instability", "analysis/floquet.py",
           'wrong = [r for r in missed if grows(r["full"]) or grows(r["averaged"])]',
           'wrong = [r for r in missed if grows(r["full"])]',
           ("tests/test_floquet.py::test_the_design_verdict_refuses_an_averaged_model_that_misses_an_instability",)),
    Mutant("study: a Ctrl-C held during a write raised even when ignored", "results.py",
           "signal.raise_signal(signal.SIGINT)  # to the handler", "raise KeyboardInterrupt  # to the handler",
           ("tests/test_study_interrupt.py::test_a_study_started_with_ctrl_c_ignored_keeps_ignoring_it",)),
    Mutant("study: the Ctrl-C latch set over an ignored SIGINT", "studies/runner.py",
           "ours = main and callable(previous)", "ours = main", ("tests/test_study_interrupt.py",)),
    Mutant("comparison: power samples a control tick apart", "report/ti_vs_sc.py", "dt = setup.controller.dt / n",
           "dt = setup.controller.dt", ("tests/test_comparison_power.py",)),
    Mutant("params: the right wing's amplitude checked as the left's", "params.py",
           "amplitude = self.phi_0_deg + sign * self.amplitude_offset_deg",
           "amplitude = self.phi_0_deg + self.amplitude_offset_deg", ("tests/test_params_wings.py",)),
    Mutant("cache: source fingerprint of the file names", "cache.py", "digest.update(path.relative_to(package).as_posix().encode() + b\"\\0\" + path.read_bytes())",
           "digest.update(path.relative_to(package).as_posix().encode())", ("tests/test_cache_keys.py",)),
    Mutant("cli: forces answer cache keyed without --k-rot", "cli.py",
           'cache.key("forces", p.model_dump(mode="json"), k_rot, psi0)', 'cache.key("forces", p.model_dump(mode="json"), psi0)',
           ("tests/test_cache_keys.py",)),
    # a held-out trial of the newer modules (2026-12-24): ten of these twelve passed the suite before their tests
    Mutant("floquet: stroke period one control tick short", "analysis/floquet.py",
           "period = setup.samples * setup.controller.dt", "period = (setup.samples - 1) * setup.controller.dt",
           ("tests/test_floquet.py",)),
    Mutant("floquet: mode frequency with atan2's arguments swapped", "analysis/floquet.py",
           "freq = math.atan2(mu.imag, mu.real) / period", "freq = math.atan2(mu.real, mu.imag) / period",
           ("tests/test_floquet.py",)),
    Mutant("stability: dF/domega and dM/dv blocks swapped", "analysis/stability.py",
           "return Derivatives(jac[:3, :3], jac[3:, 3:], jac[:3, 3:], jac[3:, :3])",
           "return Derivatives(jac[:3, :3], jac[3:, 3:], jac[3:, :3], jac[:3, 3:])", ("tests/test_moving_air.py",)),
    Mutant("periodic: Kalman covariance propagated with the previous phase's A", "control/periodic.py",
           "S = A[i] @ (np.eye(n) - L[i] @ C) @ S @ A[i].T + W", "S = A[i - 1] @ (np.eye(n) - L[i] @ C) @ S @ A[i - 1].T + W",
           ("tests/test_periodic.py",)),
    Mutant("aero: body-relative Dickinson sin(alpha) without |u_n|", "physics/aero.py",
           "dickinson_normal_tangential(jnp.where(moving, jnp.abs(u_n), 1.0) / safe, jnp.abs(u_d) / safe)",
           "dickinson_normal_tangential(jnp.where(moving, u_n, 1.0) / safe, jnp.abs(u_d) / safe)",
           ("tests/test_moving_air.py",)),
    Mutant("wing: added-mass force projected on thrust with sin psi", "physics/wing.py",
           "f.thrust + f_am * cos_psi)", "f.thrust + f_am * sin_psi)", ("tests/test_aero_forms.py",)),
    Mutant("wing: stable_steps rounds the step count down", "physics/wing.py",
           "return max(requested, 4 * math.ceil(needed / 4))", "return max(requested, 4 * (needed // 4))",
           ("tests/test_wing.py",)),
    Mutant("wind: temporal sweeping speed with |W|, not |W|^2", "physics/wind.py",
           "float(np.dot(steady, steady))", "float(np.linalg.norm(steady))", ("tests/test_turbulence.py",)),
    Mutant("precision: to_precision narrows the float64 flights, not the float32 ones", "sim/precision.py",
           'if precision_of(what) == "float64":\n        return tree', 'if precision_of(what) != "float64":\n        return tree',
           ("tests/test_precision.py",)),
    Mutant("sensitivity: noisy seeks at 2 deg of angle noise", "studies/sensitivity.py",
           "noise_ang_deg=NOISE[1]", "noise_ang_deg=NOISE[0]", ("tests/test_sensitivity.py",)),
    Mutant("forcemap: positive stroke power as max(mean, 0)", "analysis/forcemap.py",
           "jnp.mean(jnp.maximum(power, 0.0))", "jnp.maximum(jnp.mean(power), 0.0)", ("tests/test_split_cycle.py",)),
    Mutant("calibrate: k* condition normalised by the -15 deg lift", "analysis/calibrate.py",
           "slope * K_STAR / at0.mean_lift", "slope * K_STAR / at15.mean_lift", ("tests/test_calibrate.py",)),
    # a second held-out trial (2026-12-24): six of these eight passed the suite before their tests
    Mutant("model_form: the k_trim > k* verdict reversed", "report/model_form.py",
           '[r["k_rot"] > r["k_star"] for r in rows]', '[r["k_rot"] < r["k_star"] for r in rows]',
           ("tests/test_aero_forms.py",)),
    Mutant("summary: success interval at 90 %", "studies/summary.py",
           'ci = binomtest(int(ok.sum()), len(ok)).proportion_ci(confidence_level=0.95, method="wilson")',
           'ci = binomtest(int(ok.sum()), len(ok)).proportion_ci(confidence_level=0.90, method="wilson")',
           ("tests/test_study.py::test_the_summary_statistics_are_the_wilson_interval_median_and_95th_percentile",)),
    Mutant("summary: p95 arrival as the 90th percentile", "studies/summary.py",
           '"p95_arrival_s": float(np.percentile(times, 95))', '"p95_arrival_s": float(np.percentile(times, 90))',
           ("tests/test_study.py::test_the_summary_statistics_are_the_wilson_interval_median_and_95th_percentile",)),
    Mutant("scenarios: crash dated one tick late", "sim/scenarios.py", "last = max(i - 1, 0)", "last = max(i, 0)",
           ("tests/test_flight.py::test_a_crash_is_dated_by_its_last_state_before_the_limit",)),
    Mutant("envs: effort term divided by the observation size", "sim/envs.py",
           '1.0 - jnp.sum(a**2) / ACT_SIZE if name == "effort"', '1.0 - jnp.sum(a**2) / OBS_SIZE if name == "effort"',
           ("tests/test_envs_observations.py",)),
    Mutant("split_cycle: right wing flown with the left split", "control/split_cycle.py",
           "right = wing_harmonics(with_stroke(vm, u[1], u[3])", "right = wing_harmonics(with_stroke(vm, u[1], u[2])",
           ("tests/test_split_cycle.py::test_split_cycle_flies_to_the_paper_controllers_limits",)),
    Mutant("averaged: RK4 third stage from k1", "analysis/averaged.py",
           "k3 = f(axpy(0.5 * h, k2, body), w1)", "k3 = f(axpy(0.5 * h, k1, body), w1)",
           ("tests/test_authority_averaged.py::test_carried_wrench_is_rk4_with_every_stage_looked_up",)),
    Mutant("full_authority: observer lag one sample long", "control/full_authority.py",
           "lag = 0.5 * (c.window - 1) * dt", "lag = 0.5 * c.window * dt",
           ("tests/test_authority_controller.py::test_the_observer_tracks_a_ramp_without_lag",)),
]


def check_patterns(mutants) -> list[str]:
    """Every original text must occur exactly once in its file: otherwise the list is stale."""
    stale = []
    for m in mutants:
        path = ROOT / PACKAGE / m.file
        count = path.read_text().count(m.original) if path.is_file() else -1
        if count != 1:
            where = "file not found" if count < 0 else f"found {count} times"
            stale.append(f"{m.name}: {m.file}: {m.original!r} {where}")
    return stale


def run_tests(tree: Path, tests, env) -> tuple[int, str]:
    """pytest's exit status and what to report: the first failing test's id, else its last line.

    Tests marked ``source_guard`` fail on any code edit of the source they guard (the shipped trim's), so
    they would count every mutant there as caught: they are not run."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not source_guard", *tests]
    try:
        out = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return -1, "timed out"
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    failed = [ln.split(" - ")[0].split(" ", 1)[1] for ln in lines if ln.startswith(("FAILED ", "ERROR "))]
    return out.returncode, failed[0] if failed else lines[-1] if lines else out.stderr.strip()[-200:]


def main(argv: list[str]) -> int:
    chosen = [m for m in MUTANTS if not argv or any(a in m.name for a in argv)]
    stale = check_patterns(chosen)
    if stale:
        print("mutants: stale patterns (the files changed; update tools/mutants.py):", file=sys.stderr)
        for line in stale:
            print("  " + line, file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="wingbeat-mutants-") as tmp:
        tree = Path(tmp)
        shutil.copytree(ROOT / "src", tree / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        shutil.copytree(ROOT / "tests", tree / "tests", ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
        # the on-disk cache keys hover trims by parameters, not code: a mutant must not reuse one
        env = {**os.environ, "PYTHONPATH": str(tree / "src"), "PYTHONDONTWRITEBYTECODE": "1", "WINGBEAT_CACHE_DIR": "off"}
        probe = subprocess.run([sys.executable, "-c", "import wingbeat; print(wingbeat.__file__)"], env=env, cwd=tree,
                               capture_output=True, text=True)
        if not probe.stdout.strip().startswith(str(tree)):
            print(f"mutants: the copy is not the package imported ({probe.stdout.strip() or probe.stderr.strip()})",
                  file=sys.stderr)
            return 2
        suites = sorted({t for m in chosen for t in m.tests})
        code, last = run_tests(tree, suites, env)
        print(f"unmutated: {last}", flush=True)
        if code != 0:
            print("mutants: the tests fail without a mutation; fix them first", file=sys.stderr)
            return 2
        missed = 0
        for i, m in enumerate(chosen, 1):
            path = tree / PACKAGE / m.file
            original = path.read_text()
            path.write_text(original.replace(m.original, m.mutated))
            start = time.perf_counter()
            try:
                code, last = run_tests(tree, m.tests, env)
            finally:
                path.write_text(original)
            if code in (4, 5):  # pytest usage error or no tests collected: the list is wrong, not the code
                print(f"mutants: {m.name}: pytest could not run {m.tests} ({last})", file=sys.stderr)
                return 2
            verdict = {0: "MISSED", -1: "caught (tests timed out)"}.get(code, "caught")
            missed += code == 0
            by = f"by {last}" if verdict == "caught" else last
            print(f"[{i:2d}/{len(chosen)}] {verdict:8s} {time.perf_counter() - start:5.0f} s  {m.name}  ({by})", flush=True)
    print(f"{len(chosen) - missed} of {len(chosen)} mutations caught" + (f", {missed} MISSED" if missed else ""))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
