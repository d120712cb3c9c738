"""Validated parameters: defaults, presets, TOML files and ``--set name=value`` overrides.

Every physical parameter lives at a dotted name (``wing.J_psi``) with a unit.  The defaults are
the default preset ``mahjoubi2012`` (the paper's tables, with the wing's pitch inertia and damping
read as docs/reproduction.md explains), so ``Params()`` equals ``load_params()``; other presets,
the tables exactly as printed among them, are small TOML files of overrides in ``wingbeat/presets``.  All values are SI unless the name says otherwise
(``_deg``, ``_hz``).
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Literal, NamedTuple

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .errors import InputError, validated

DEFAULT_PRESET = "mahjoubi2012"
FLIGHT_SECTIONS = ("wind", "sensors")  # config-file sections of a flight's conditions (wingbeat.sim.scenario_config)


def _unit(unit: str, description: str, **kw: Any) -> Any:
    return Field(description=description, json_schema_extra={"unit": unit}, **kw)


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class Environment(Section):
    rho: float = _unit("kg/m^3", "air density (Table 1)", default=1.28, gt=0)
    g: float = _unit("m/s^2", "standard gravity (Table 1)", default=9.81, gt=0)


class Stroke(Section):
    phi_0_deg: float = _unit("deg", "stroke amplitude phi_0 (Eq 22); 0 holds the wings still", default=60.0, ge=0, le=90)
    frequency_hz: float = _unit("Hz", "flapping frequency, omega / 2 pi (Eq 22)", default=25.0, gt=0)
    split_cycle: float = _unit("1", "split cycle tau: the fraction of the period the downstroke (phi falling: backwards) "
                                    "takes; 0.5 is the paper's sinusoid (docs/conventions.md, 'Stroke waveforms')",
                               default=0.5, gt=0.2, lt=0.8)
    amplitude_offset_deg: float = _unit("deg", "per wing: the left wing's amplitude is phi_0 + this, the right's phi_0 - this",
                                        default=0.0, ge=-90, le=90)
    split_offset: float = _unit("1", "per wing: the left wing's split is split_cycle + this, the right's split_cycle - this",
                                default=0.0, ge=-0.6, le=0.6)

    @model_validator(mode="after")
    def _check_wings(self) -> Stroke:
        for side, sign in (("left", 1), ("right", -1)):
            amplitude = self.phi_0_deg + sign * self.amplitude_offset_deg
            if not 0 <= amplitude <= 90:
                raise ValueError(f"the {side} wing's amplitude phi_0_deg {'+-'[sign < 0]} amplitude_offset_deg = "
                                 f"{amplitude:g} deg must be within [0, 90]")
            split = self.split_cycle + sign * self.split_offset
            if not 0.2 < split < 0.8:
                raise ValueError(f"the {side} wing's split split_cycle {'+-'[sign < 0]} split_offset = {split:g} "
                                 "must be within (0.2, 0.8)")
        return self

    @property
    def sinusoidal(self) -> bool:
        """Both wings on the paper's phi_0 cos(omega t) (Eq 22)."""
        return self.split_cycle == 0.5 and self.amplitude_offset_deg == 0 and self.split_offset == 0

    def wing_shapes(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((amplitude [rad], split) left, (amplitude, split) right)."""
        return tuple((math.radians(self.phi_0_deg + s * self.amplitude_offset_deg), self.split_cycle + s * self.split_offset)
                     for s in (1, -1))


AERO_MODELS = ("mahjoubi2012", "dickinson1999")  # the quasi-steady forms of aero.model (docs/conventions.md)
# Sane & Dickinson 2002's rotational coefficient, pi (3/4 - x_0), x_0 the pitch axis's chordwise place (0 here: the
# leading edge), in their F_rot = C_rot rho U c^2 alpha' per span; Eq 20 writes rho/2, so twice that on its scale
SANE_DICKINSON_C_ROT = 2 * math.pi * 0.75


class Aero(Section):
    model: Literal["mahjoubi2012", "dickinson1999"] = Field(
        "mahjoubi2012", description="quasi-steady force coefficients: the paper's delayed-stall form (Eqs 16-20) or "
                                    "Dickinson, Lehmann & Sane 1999's fits with Sane & Dickinson 2002's C_rot "
                                    "(docs/conventions.md, 'Aerodynamic model form')")
    added_mass: bool = Field(False, description="add the added-mass force and pitch moment of the air the wing "
                                                "accelerates (Sane & Dickinson 2001; docs/conventions.md)")
    C_N_max: float = _unit("1", "delayed-stall normal coefficient amplitude (Eq 18; model mahjoubi2012)", default=3.4, gt=0)
    C_T_max: float = _unit("1", "tangential coefficient amplitude (Eq 19; model mahjoubi2012)", default=0.4, ge=0)
    C_T_cutoff_deg: float = _unit(
        "deg", "angle of attack above which C_T = 0 (Eq 19; model mahjoubi2012)", default=45.0, gt=0, le=90
    )
    C_rot: float = _unit("1", "rotational circulation coefficient (Eq 20; model dickinson1999 uses Sane & Dickinson's "
                              "2 pi (3/4 - 0) on this scale)", default=math.pi, ge=0)
    body_relative: bool = Field(False, description="blade elements see the body's velocity and rotation and the wind, "
                                                   "not only the stroke (off: the paper's Section 3; docs/conventions.md)")

    @property
    def rotational_coefficient(self) -> float:
        """C_rot on Eq 20's scale (rho/2): ``C_rot``, or Sane & Dickinson's with ``model = "dickinson1999"``."""
        return SANE_DICKINSON_C_ROT if self.model == "dickinson1999" else self.C_rot


class PlanformTable(Section):
    """A chord distribution as a table: r and c both divided by the span R_W."""

    r: list[float] = Field(description="radial stations r / R_W, increasing, within [0, 1]")
    c: list[float] = Field(description="chord at each station, c / R_W, >= 0")

    @model_validator(mode="after")
    def _check(self) -> PlanformTable:
        if len(self.r) != len(self.c) or len(self.r) < 2:
            raise ValueError("r and c need the same length, at least 2 points")
        if any(b <= a for a, b in zip(self.r, self.r[1:])) or self.r[0] < 0 or self.r[-1] > 1:
            raise ValueError("r must increase strictly within [0, 1]")
        if any(c < 0 for c in self.c):
            raise ValueError("chords must be >= 0")
        return self


class Wing(Section):
    R_W: float = _unit("m", "wing span (Table 1)", default=8e-2, gt=0)
    J_psi: float = _unit("kg m^2", "pitch moment of inertia of one wing (Table 1 prints 1.5e-4; a light wing's, "
                                   "docs/reproduction.md)", default=1.0e-9, gt=0)
    b_psi: float = _unit("N m s", "passive pitch damping of one wing (Table 1 prints 1e-8; fitted to Section 4)",
                         default=5.7e-6, ge=0)
    J_phi: float = _unit("kg m^2", "stroke moment of inertia of one wing about its stroke axis, for stroke power (not "
                                   "printed: a uniform plate with J_psi's areal density, docs/reproduction.md)",
                         default=1.16e-8, ge=0)
    cop_chord_fraction: float = _unit(
        "1", "chordwise centre of pressure of each blade element, from the pitch axis",
        default=0.25, gt=0, le=1,
    )
    planform: Literal["mahjoubi2012", "rectangle"] | PlanformTable = Field(
        default="mahjoubi2012",
        description="chord distribution: a built-in name or a table {r = [...], c = [...]}",
    )
    rectangle_chord_ratio: float = _unit(
        "1", "chord / span of the 'rectangle' planform", default=0.27, gt=0, le=2
    )


class Joint(Section):
    """Muscle pair on a pulley (Fig 4, Eqs 1-15).  The paper gives no values; these are illustrative."""

    pulley_radius: float = _unit("m", "pulley radius R of the joint (Fig 4)", default=1e-3, gt=0)
    A: float = _unit("N/m^2", "quadratic spring coefficient A (Eq 13)", default=1e6, ge=0)
    B: float = _unit("N/m", "linear spring coefficient B (Eq 13)", default=200.0, ge=0)
    C: float = _unit("N", "spring pre-load C (Eq 13)", default=0.0)


class Body(Section):
    m_body: float = _unit("kg", "vehicle mass (Table 1)", default=4e-3, gt=0)
    J_xx: float = _unit("kg m^2", "body inertia about x (Eq 36, printed N.m.s^2)", default=30e-5, gt=0)
    J_yy: float = _unit("kg m^2", "body inertia about y (Eq 36)", default=3e-5, gt=0)
    J_zz: float = _unit("kg m^2", "body inertia about z (Eq 36)", default=3e-5, gt=0)
    b_omega: float = _unit("N m s", "passive rotational damping of the body (Table 2)", default=3e-3, ge=0)
    b_v: float = _unit("N s^2/m^2", "quadratic translational drag of the body (Table 2)", default=1e-2, ge=0)
    H_0: float = _unit("m", "height of each wing's CoP above the CoM at psi = 0 (Table 2)", default=2.89e-2)
    R_0: float = _unit("m", "lateral distance of each wing's CoP from the CoM at phi = 0 (Table 2)", default=6.35e-2, gt=0)
    U_0: float = _unit("m", "CoP ahead (> 0) of the CoM at phi = 0; Table 2 prints the distance 5.8e-3, "
                            "not the side: behind reproduces Section 7 (docs/reproduction.md)", default=-5.8e-3)
    W_body: float = _unit("m", "body width at the wing roots (Table 2)", default=1.16e-2, gt=0)
    inertia: Literal["table", "geometry"] = Field(
        "table", description="'table': J_xx, J_yy, J_zz as given (Eq 36); 'geometry': from a slender body of "
                             "length `length` and diameter W_body plus two point-mass wings at their CoP "
                             "(J_xx, J_yy, J_zz are then not used)")
    length: float = _unit("m", "body length along x, for inertia = 'geometry'", default=6e-2, gt=0)
    wing_mass: float = _unit("kg", "mass of one wing, included in m_body, for inertia = 'geometry'", default=5e-6, ge=0)

    @model_validator(mode="after")
    def _check_span(self) -> Body:
        if self.R_0 <= self.W_body / 2:
            raise ValueError("R_0 must exceed W_body / 2: the CoP lies outboard of the wing root")
        if self.inertia == "geometry":
            if 2 * self.wing_mass >= self.m_body:
                raise ValueError("two wings must weigh less than m_body")
        return self

    @property
    def inertia_diagonal(self) -> tuple[float, float, float]:
        """(J_xx, J_yy, J_zz) [kg m^2]: as given, or from the stated geometry (docs/reproduction.md, section 11).

        Geometry: a solid cylinder of mass m_body - 2 wing_mass, length ``length`` along x and diameter
        W_body, and each wing a point mass at its CoP at phi = psi = 0, (U_0, +-R_0, H_0); moments about
        the CoM of the whole.  Its product of inertia J_xz (about 1 % of J_xx) is dropped, as Eq 36 does."""
        if self.inertia == "table":
            return self.J_xx, self.J_yy, self.J_zz
        m_w, m_b = self.wing_mass, self.m_body - 2 * self.wing_mass
        r = self.W_body / 2
        # the cylinder's centre sits where the whole's CoM is at the origin
        cx, cz = -2 * m_w * self.U_0 / m_b, -2 * m_w * self.H_0 / m_b
        wings = [(self.U_0, side * self.R_0, self.H_0) for side in (1, -1)]
        jxx = m_b * (r * r / 2 + cz * cz) + sum(m_w * (y * y + z * z) for _, y, z in wings)
        jyy = m_b * (self.length**2 / 12 + r * r / 4 + cx * cx + cz * cz) + sum(m_w * (x * x + z * z) for x, _, z in wings)
        jzz = m_b * (self.length**2 / 12 + r * r / 4 + cx * cx) + sum(m_w * (x * x + y * y) for x, y, _ in wings)
        return jxx, jyy, jzz


class Controller(Section):
    """Section 6 and Table 3.  Values the paper does not print are chosen (docs/reproduction.md)."""

    rate_hz: float = _unit("Hz", "control rate: 4 commands per 25 Hz stroke (Section 6)", default=100.0, gt=0)
    average_cycles: int = _unit("1", "the controller acts on means over this many stroke cycles (not printed)", default=1, ge=1, le=50)
    # pitch (Section 6.1): beta = -(Kp e + Ki int e), e = pitch_ref - pitch, angles in rad
    pitch_Kp: float = _unit("1", "PI pitch controller, proportional (Table 3)", default=10.0, ge=0)
    pitch_Ki: float = _unit("1/s", "PI pitch controller, integral (Table 3)", default=0.1, ge=0)
    beta_max_deg: float = _unit("deg", "stroke-bias saturation (Section 6.1)", default=15.0, gt=0, le=30)
    beta_crossover: float = _unit("rad/s", "stroke-bias filter crossover (not printed)", default=40.0, gt=0)
    # lift (Section 6.2): k_rot = k_nominal - k_unit * u
    V_V: float = _unit("m/s", "reference vertical speed (Section 6.2)", default=1.0, gt=0)
    vz_Kp: float = _unit("1", "proportional vertical-velocity controller (Table 3)", default=25.0, ge=0)
    z_Kp: float = _unit("1", "PID vertical position controller, proportional (Table 3)", default=100.0, ge=0)
    z_Ki: float = _unit("1", "PID vertical position controller, integral (Table 3)", default=1.0, ge=0)
    z_Kd: float = _unit("1", "PID vertical position controller, derivative (Table 3)", default=5.0, ge=0)
    k_unit: float = _unit("N m/rad", "stiffness per unit of lift-controller output (not printed)", default=2e-4, gt=0)
    k_nominal: float = _unit("N m/rad", "nominal joint stiffness (Section 6.2)", default=3.7e-3, gt=0)
    k_min: float = _unit("N m/rad", "lowest joint stiffness (Section 6.2)", default=1.4e-3, gt=0)
    k_max: float = _unit("N m/rad", "highest joint stiffness (Section 6.2)", default=1.11e-2, gt=0)
    k_crossover: float = _unit("rad/s", "stiffness filter crossover (not printed)", default=40.0, gt=0)
    # thrust (Section 6.3): psi_0 = -psi0_unit * u (same sign) or +-steer (opposite signs)
    V_H: float = _unit("m/s", "reference horizontal speed (Section 6.3)", default=1.0, gt=0)
    steer_Kp: float = _unit("deg/deg", "proportional steering controller (Table 3)", default=75.0, ge=0)
    steer_min_deg: float = _unit("deg", "steer while the deviation angle exceeds this (Section 6.3)", default=2.0, ge=0, lt=90)
    steer_release_deg: float = _unit("deg", "stop steering once the deviation is below this (not printed)", default=1.0, ge=0, lt=90)
    vh_Kp: float = _unit("1", "proportional horizontal-velocity controller (Table 3)", default=25.0, ge=0)
    h_Kp: float = _unit("1", "PID horizontal position controller, proportional (Table 3)", default=500.0, ge=0)
    h_Ki: float = _unit("1", "PID horizontal position controller, integral (Table 3)", default=1.0, ge=0)
    h_Kd: float = _unit("1", "PID horizontal position controller, derivative (Table 3)", default=100.0, ge=0)
    psi0_unit_deg: float = _unit("deg", "set point per unit of horizontal-controller output (not printed)", default=1.0, gt=0)
    psi0_max_deg: float = _unit("deg", "set-point limit (Section 6.3)", default=15.0, gt=0, lt=90)
    psi0_crossover: float = _unit("rad/s", "set-point filter crossover (not printed)", default=40.0, gt=0)
    eta: float = _unit("1/rad", "roll attenuation gain of Eq 38", default=100.0, ge=0)
    roll_filter_s: float = _unit("s", "time constant of the low-pass on the roll that Eq 38 sees (not printed)", default=0.1, ge=0)
    # hybrid switching (Sections 6.2-6.3), shared by the vertical and horizontal controllers
    slow_radius: float = _unit("m", "reference speed falls linearly to 0 within this distance", default=0.1, gt=0)
    hold_error: float = _unit("m", "switch to position control below this error (Section 6.2)", default=0.01, gt=0)
    hold_speed: float = _unit("m/s", "and below this speed (Section 6.2)", default=0.1, gt=0)
    release_error: float = _unit("m", "return to velocity control above this error (not printed)", default=0.1, gt=0)
    steer_radius: float = _unit("m", "no steering within this horizontal distance of the target (not printed)", default=0.05, ge=0)
    crash_tilt_deg: float = _unit("deg", "a flight has crashed once the body tilts further", default=60.0, gt=0, le=180)

    @model_validator(mode="after")
    def _check_ranges(self) -> Controller:
        if not self.k_min <= self.k_nominal <= self.k_max:
            raise ValueError("need k_min <= k_nominal <= k_max")
        if self.hold_error >= self.release_error:
            raise ValueError("hold_error must be below release_error")
        return self


class SplitCycle(Section):
    """The split-cycle (SC) vehicle of ``--controller split-cycle``: passive joints, a stroke actuator per wing."""

    k_rot: float = _unit("N m/rad", "stiffness of both passive joints (set point 0), as on flexure-hinged vehicles; the TI "
                                    "hover trim's (4.12e-3), so that both schemes hover on the paper's 60 deg stroke",
                         default=4.12e-3, gt=0)
    amplitude_min_deg: float = _unit("deg", "smallest stroke amplitude the actuators give", default=30.0, gt=0, lt=90)
    amplitude_max_deg: float = _unit("deg", "largest stroke amplitude (75 + controller.beta_max_deg = 15 keeps the "
                                            "stroke within +-90 deg)", default=75.0, gt=0, lt=90)
    split_min: float = _unit("1", "smallest split cycle the actuators give", default=0.3, gt=0.2, lt=0.8)
    split_max: float = _unit("1", "largest split cycle", default=0.7, gt=0.2, lt=0.8)
    crossover: float = _unit("rad/s", "amplitude and split filter crossover, as the joints' (not printed)", default=40.0, gt=0)

    @model_validator(mode="after")
    def _check_box(self) -> SplitCycle:
        if not self.amplitude_min_deg < self.amplitude_max_deg:
            raise ValueError("need amplitude_min_deg < amplitude_max_deg")
        if not self.split_min < 0.5 < self.split_max:
            raise ValueError("need split_min < 0.5 < split_max")
        return self


Precision = Literal["float64", "float32"]  # numerics.precision (sim/precision.py)


class Numerics(Section):
    steps_per_cycle: int = _unit("1", "fixed RK4 steps per stroke cycle", default=64, ge=16, le=100000)
    flight_steps_per_cycle: int = _unit("1", "flights: wing-pitch RK4 steps per stroke cycle (at least the stable count)",
                                        default=200, ge=16, le=100000)
    wing_substeps: int = _unit("1", "flights: wing-pitch steps per body step (even)", default=10, ge=2, le=64, multiple_of=2)
    span_nodes: int = _unit("1", "blade-element stations along the span of body-relative aerodynamics (a Gauss rule)",
                            default=3, ge=1, le=12)
    max_cycles: int = _unit("1", "most stroke cycles run to reach the periodic state", default=60, ge=2, le=10000)
    periodic_tol: float = _unit(
        "rad", "periodic state reached when one cycle changes psi and psi'/omega by less", default=1e-8, gt=0
    )
    precision: Precision = Field(
        "float64", description="the floats flights and environments compute in; trims, designs, force maps and the "
                               "report always use float64 (docs/conventions.md, 'Precision')")


class Params(Section):
    environment: Environment = Environment()
    stroke: Stroke = Stroke()
    aero: Aero = Aero()
    wing: Wing = Wing()
    joint: Joint = Joint()
    body: Body = Body()
    controller: Controller = Controller()
    split_cycle: SplitCycle = SplitCycle()
    numerics: Numerics = Numerics()

    @property
    def weight(self) -> float:
        """Body weight m_body g in newtons: the unit of the paper's force plots."""
        return self.body.m_body * self.environment.g

    def model_key(self) -> dict:
        """Every parameter but ``numerics.precision`` (JSON): what files a float64 result (a trim, a design)
        in a cache, which a float32 flight of the same vehicle starts from too."""
        d = self.model_dump(mode="json")
        del d["numerics"]["precision"]
        return d


# --------------------------------------------------------------------------- names and units


def _sections() -> dict[str, type[Section]]:
    return {name: f.annotation for name, f in Params.model_fields.items()}  # type: ignore[misc]


class ParameterRow(NamedTuple):
    name: str          # dotted, e.g. wing.J_psi
    value: Any         # what the model uses
    unit: str
    description: str
    derived: bool      # computed from other parameters; the value given for it (``given``) is not used
    given: Any = None


def derived_values(params: Params) -> dict[str, Any]:
    """Parameters the model computes from others rather than reads: dotted name -> the value it uses.

    The body's inertia, with ``body.inertia = "geometry"`` (the wingbeat-physical preset), and the
    rotational coefficient of ``aero.model = "dickinson1999"`` (:data:`SANE_DICKINSON_C_ROT`)."""
    out = {}
    if params.body.inertia == "geometry":
        out.update(zip(("body.J_xx", "body.J_yy", "body.J_zz"), params.body.inertia_diagonal))
    if params.aero.model == "dickinson1999":
        out["aero.C_rot"] = SANE_DICKINSON_C_ROT
    return out


def parameter_table(params: Params) -> list[ParameterRow]:
    """Every parameter with the value the model uses; derived ones (:func:`derived_values`) marked."""
    derived = derived_values(params)
    rows = []
    for sec_name, sec_cls in _sections().items():
        section = getattr(params, sec_name)
        for name, field in sec_cls.model_fields.items():
            extra = field.json_schema_extra or {}
            value = getattr(section, name)
            if isinstance(value, BaseModel):
                value = "table"
            dotted = f"{sec_name}.{name}"
            unit, description = extra.get("unit", ""), field.description or ""
            if dotted in derived:
                rows.append(ParameterRow(dotted, derived[dotted], unit, description, True, value))
            else:
                rows.append(ParameterRow(dotted, value, unit, description, False))
    return rows


def _parse_value(dotted: str, text: str) -> Any:
    sec_name, name = dotted.split(".", 1)
    field = _sections()[sec_name].model_fields[name]
    if field.annotation in (float, int):
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"{dotted}: expected a number, got {text!r}") from None
        if field.annotation is int:
            if not value.is_integer():
                raise InputError(f"{dotted}: expected a whole number, got {text!r}")
            return int(value)
        return value
    return text


def _check_known(overrides: dict[str, Any], origin: str) -> None:
    sections = _sections()
    for sec_name, values in overrides.items():
        if sec_name not in sections:
            raise InputError(f"{origin}: unknown section {sec_name!r} (known: {', '.join(sections)})")
        if not isinstance(values, dict):
            raise InputError(f"{origin}: {sec_name!r} must be a table of parameters")
        known = sections[sec_name].model_fields
        for name in values:
            if name not in known:
                raise InputError(
                    f"{origin}: unknown parameter '{sec_name}.{name}' (known in {sec_name}: {', '.join(known)})"
                )


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for sec, values in extra.items():
        out.setdefault(sec, {}).update(values)
    return out


def _validate(data: dict[str, Any]) -> Params:
    return validated(Params, data)


def preset_names() -> list[str]:
    files = resources.files("wingbeat") / "presets"
    return sorted(p.name.removesuffix(".toml") for p in files.iterdir() if p.name.endswith(".toml"))


def _read_toml(text: str, origin: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{origin}: not valid TOML ({exc})") from None


def preset_overrides(name: str) -> dict[str, Any]:
    path = resources.files("wingbeat") / "presets" / f"{name}.toml"
    if not path.is_file():
        raise InputError(f"--preset: unknown preset {name!r} (known: {', '.join(preset_names())})")
    data = _read_toml(path.read_text(), f"preset {name}")
    data.pop("about", None)
    return data


def parse_sets(items: list[str]) -> dict[str, Any]:
    """``["wing.J_psi=2e-9", ...]`` -> nested overrides, every name and value checked."""
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"--set {item!r}: expected NAME=VALUE, e.g. wing.J_psi=2e-9")
        dotted, text = (s.strip() for s in item.split("=", 1))
        if dotted.count(".") != 1:
            raise InputError(f"--set {dotted!r}: expected a dotted name section.parameter, e.g. wing.J_psi")
        sec_name, name = dotted.split(".")
        _check_known({sec_name: {name: None}}, "--set")
        out.setdefault(sec_name, {})[name] = _parse_value(dotted, text)
    return out


def load_params(
    preset: str = DEFAULT_PRESET, config: str | Path | None = None, sets: list[str] | None = None,
    overrides: dict[str, Any] | None = None, config_text: str = "",
) -> Params:
    """The validated parameters: the preset, then the TOML file (or ``config_text``, a file's
    contents), then ``--set`` items, then ``overrides``.

    Each later one wins.  ``overrides`` maps dotted names to values,
    ``{"wing.J_psi": 2e-9, "controller.rate_hz": 200}``; an unknown name or a value that breaks a
    rule is an InputError naming it.
    """
    data = preset_overrides(preset)
    origin = "--config"
    if config is not None:
        path = Path(config)
        if not path.is_file():
            raise InputError(f"--config: no such file {str(path)!r}")
        config_text, origin = path.read_text(), f"--config {path}"
    if config_text:
        file_data = _read_toml(config_text, origin)
        for section in FLIGHT_SECTIONS:  # what a flight meets, not what the vehicle is: scenario_config reads them
            file_data.pop(section, None)
        _check_known(file_data, origin)
        data = _merge(data, file_data)
    if sets:
        data = _merge(data, parse_sets(sets))
    if overrides:
        data = _merge(data, _nest(overrides))
    return _validate(data)


def _nest(overrides: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"wing.J_psi": 2e-9}`` -> ``{"wing": {"J_psi": 2e-9}}``, every name checked."""
    if not isinstance(overrides, dict):
        raise InputError(f"overrides: expected a dict of dotted names to values, e.g. {{'wing.J_psi': 2e-9}} "
                         f"(got {type(overrides).__name__})")
    out: dict[str, dict[str, Any]] = {}
    for dotted, value in overrides.items():
        if not isinstance(dotted, str) or dotted.count(".") != 1:
            raise InputError(f"overrides: expected a dotted name section.parameter, e.g. wing.J_psi (got {dotted!r})")
        section, name = dotted.split(".")
        _check_known({section: {name: None}}, "overrides")
        out.setdefault(section, {})[name] = value
    return out


def with_dotted(params: Params, overrides: dict[str, Any]) -> Params:
    """A copy of ``params`` with values replaced by dotted name, validated."""
    return _validate(_merge(params.model_dump(), _nest(overrides)))


def with_overrides(params: Params, **sections: dict[str, Any]) -> Params:
    """A copy of ``params`` with some values replaced, validated: ``with_overrides(p, wing={"J_psi": 1e-8})``."""
    _check_known(sections, "override")
    return _validate(_merge(params.model_dump(), sections))


# --------------------------------------------------------------------------- joint settings


def check_stiffness(k_rot: float, name: str = "k_rot") -> None:
    """A wing joint needs a finite, positive stiffness."""
    if not math.isfinite(k_rot) or k_rot <= 0:
        raise InputError(f"{name}: stiffness must be a finite number > 0 N m/rad (got {k_rot})")


def check_set_point(psi0_deg: float, name: str = "psi0_deg") -> None:
    """A set point must lie strictly inside (-90, 90) deg."""
    if not math.isfinite(psi0_deg) or abs(psi0_deg) >= 90:
        raise InputError(f"{name}: set point must satisfy |psi_0| < 90 deg (got {psi0_deg})")


def check_split(split: float, name: str = "split") -> None:
    """A split cycle (the downstroke's fraction of the period) must lie strictly inside (0.2, 0.8)."""
    if not math.isfinite(split) or not 0.2 < split < 0.8:
        raise InputError(f"{name}: split cycle must satisfy 0.2 < tau < 0.8 (got {split})")


def check_amplitude(amplitude_deg: float, name: str = "amplitude_deg") -> None:
    """A stroke amplitude must lie strictly inside (0, 90) deg."""
    if not math.isfinite(amplitude_deg) or not 0 < amplitude_deg < 90:
        raise InputError(f"{name}: stroke amplitude must satisfy 0 < amplitude < 90 deg (got {amplitude_deg})")


def check_joint_setting(k_rot: float, psi0_deg: float) -> None:
    check_stiffness(k_rot)
    check_set_point(psi0_deg)
