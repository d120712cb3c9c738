"""Plausible ranges of what a user asks for, with where each comes from, checked in one place.

A value can be wrong in two ways:

- the model cannot hold it (a latency over 1 s, |psi_0| >= 90 deg, a sensor rate that does not
  divide the control rate): the validated fields' own rules (``scenario_config.Scenario``,
  ``params``) raise an InputError naming the field, and the command line exits with status 2;
- the model computes it, but it is far outside the paper's or the model's scale (a 100 m/s gust on a
  4 g vehicle, a joint 100 times stiffer than the paper's): :data:`PLAUSIBLE` says how far is far,
  and why; :func:`far_outside` gives one warning line per such value.  The command line prints them
  on stderr (``wingbeat: warning: ...``), the Python API as ``warnings.warn``, and the work goes on.

The ranges are generous (mostly ten times beyond what the paper or ``make reproduce`` uses), so a
warning means "probably a slip", never "a study off the paper's path".
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Plausible:
    """Magnitudes within [low, high] (in ``unit``) are plausible; ``why`` says where the range comes from."""

    low: float
    high: float
    unit: str
    why: str

    def text(self) -> str:
        if math.isinf(self.high):
            return f"range, at least {self.low:g} {self.unit}"
        return f"range {self.low:g} to {self.high:g} {self.unit}"


_AIR = Plausible(0.0, 10.0, "m/s", "the vehicle cruises at 1 m/s (V_V, V_H) and its wings' mean tip speed is about 8 m/s "
                                   "(4 phi_0 f R_W): faster air is beyond the model's quasi-steady aerodynamics and body drag")

# Keyed by the Python name (a Scenario field, or the argument of a force computation).
PLAUSIBLE: dict[str, Plausible] = {
    "k_rot": Plausible(1e-5, 0.2, "N m/rad", "ten times beyond either end of the Fig 9 map that `make reproduce` "
                                             "draws, 1e-4 to 2e-2; the paper's controller uses 1.4e-3 to 1.11e-2"),
    "psi0_deg": Plausible(0.0, 60.0, "deg", "Fig 9 spans +-45 deg and the controller's set points +-15 deg"),
    "wind_m_s": _AIR,
    "gust_m_s": _AIR,
    "gust_length_s": Plausible(0.04, math.inf, "s", "one stroke cycle at 25 Hz: the quasi-steady aerodynamics "
                                                    "neglect the unsteady flow of a sharper gust"),
    "turbulence_m_s": Plausible(0.0, 3.0, "m/s", "severe low-altitude turbulence has sigma = 0.1 W_20 = 2.3 m/s "
                                                 "(MIL-HDBK-1797, W_20 = 45 knots)"),
    "turbulence_scale_m": Plausible(0.2, 533.0, "m", "the wind is taken at the centre of mass, so eddies smaller than "
                                                     "the vehicle (about 0.17 m from wing tip to wing tip) are not "
                                                     "resolved; 533 m is MIL-HDBK-1797's scale above 2000 ft"),
    "latency_s": Plausible(0.0, 0.1, "s", "ten control ticks, and the body's slowest time constant "
                                          "(roll, J_xx / b_omega = 0.1 s); motion capture takes a few ms"),
    "noise_pos_mm": Plausible(0.0, 20.0, "mm", "ten times the 2 mm the paper's controller handles (Section 7.4)"),
    "noise_ang_deg": Plausible(0.0, 10.0, "deg", "ten times the 1 deg the paper's controller handles (Section 7.4)"),
    "bias_pos_mm": Plausible(0.0, 100.0, "mm", "ten times the controller's 1 cm hold error (Section 6.2)"),
    "bias_ang_deg": Plausible(0.0, 10.0, "deg", "ten times the paper's 1 deg angle noise (Section 7.4)"),
    "duration_s": Plausible(0.0, 60.0, "s", "ten times the paper's 6 s flights (Figs 13-17); the cost grows with it"),
    "target_m": Plausible(0.0, 10.0, "m", "ten times the paper's 1 m targets (Section 7); at V_V = V_H = 1 m/s "
                                          "a 6 s flight reaches a few metres"),
    "impulse_force_N": Plausible(0.0, 2.0, "N", "ten times the paper's 0.2 N blow of 7 ms (Section 7.5)"),
    "impulse_torque_Nm": Plausible(0.0, 0.3, "N m", "ten times the paper's 0.03 N m (Section 7.5)"),
}


def far_outside(values: dict[str, object], names: dict[str, str] | None = None) -> list[str]:
    """One warning line for each entry of ``values`` (Python name -> a number, or several: a study's
    levels) whose magnitude is outside its :data:`PLAUSIBLE` range; zero (off) is always plausible.

    A line names the value as ``names`` gives it (a command-line flag) or by its Python name, the
    range, and where the range comes from.  A vector is checked by its length (:func:`scenario_values`)."""
    lines = []
    for field, value in values.items():
        rule = PLAUSIBLE.get(field)
        if rule is None or value is None:
            continue
        sizes = [abs(float(v)) for v in (value if isinstance(value, Iterable) else [value])]
        outside = [m for m in sizes if m > rule.high or 0 < m < rule.low]
        if outside:
            found = max(outside, key=lambda m: max(m / rule.high, rule.low / m if m else 0))  # the farthest
            lines.append(f"{(names or {}).get(field, field)}: {found:g} {rule.unit} is outside the plausible "
                         f"{rule.text()} ({rule.why})")
    return lines


def scenario_values(scenario) -> dict[str, float]:
    """What :func:`far_outside` checks of a flight experiment (``scenario_config.Scenario``): its moving
    air, sensors, length and target (vectors by their length); a gust's length only with a gust, a
    turbulence scale only with turbulence, the blow only in the perturbation."""
    values = {name: getattr(scenario, name) for name in (
        "wind_m_s", "gust_m_s", "turbulence_m_s", "latency_s", "noise_pos_mm", "noise_ang_deg", "bias_pos_mm",
        "bias_ang_deg", "duration_s", "target_m")}
    if scenario.has_impulse:
        values.update(impulse_force_N=scenario.impulse_force_N, impulse_torque_Nm=scenario.impulse_torque_Nm)
    values = {name: math.hypot(*v) if isinstance(v, tuple) else v for name, v in values.items()}
    if any(scenario.gust_m_s):
        values["gust_length_s"] = scenario.gust_length_s
    if scenario.turbulence_m_s > 0:
        values["turbulence_scale_m"] = scenario.turbulence_scale_m
    return values


class FarOutsideWarning(UserWarning):
    """A value far outside its plausible range (:func:`warn_far_outside`)."""


def warn_far_outside(values: dict[str, object], stacklevel: int = 3) -> None:
    """``warnings.warn`` (:class:`FarOutsideWarning`, a UserWarning) for each value of :func:`far_outside`:
    the Python API's form, named by the Python argument; ``stacklevel`` 3 points at the caller of the
    function that checks."""
    import warnings

    for line in far_outside(values):
        warnings.warn(line, FarOutsideWarning, stacklevel=stacklevel)
