"""The public Python API (docs/api.md): forces of one wing, flights, their records and figures.

Units: SI everywhere (m, kg, s, N, rad) except where a name ends in ``_deg`` (degrees) or ``_mm``.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

from .errors import InputError
from .params import Params, check_set_point, check_stiffness


def _warn_far_outside(values: dict) -> None:
    """``warnings.warn`` for each value far outside its plausible range (wingbeat.ranges), by its Python name."""
    import warnings

    from .ranges import far_outside

    for line in far_outside(values):
        warnings.warn(line, UserWarning, stacklevel=3)


def _concrete(value) -> float | None:
    """The value as a float, or None for a JAX tracer (under jit, grad or vmap)."""
    try:
        return float(value)
    except Exception:  # a tracer refuses to become a Python float
        return None


def cycle_average(params: Params, k_rot, psi0_deg, overrides: dict[str, Any] | None = None):
    """One wing's means over its periodic stroke cycle, as a :class:`wingbeat.wing.CycleAverage`.

    ``k_rot`` [N m/rad] and ``psi0_deg`` [deg] set the joint.  Fields: ``lift`` and ``thrust``
    [N, per wing], ``psi_min`` and ``psi_max`` [rad], ``state`` (psi [rad], psi' [rad/s] at phase 0).
    Works under ``jax.jit``, ``jax.vmap``, ``jax.grad``, ``jax.jacfwd`` and ``jax.jacrev`` with respect
    to the joint setting and to the float parameters in ``overrides`` (dotted names from
    ``wingbeat.wing.WING_PARAMETERS``).  Plain numbers in ``overrides`` are validated like
    ``load_params(overrides=...)``; traced ones (being differentiated) are not.
    Reverse mode differentiates the periodic fixed point implicitly (``wingbeat.wing.cycle_average``).

    The RK4 step count is the stable one for ``k_rot`` (``controller.k_max`` when ``k_rot`` is traced)
    and for the parameters with the plain override values, as ``wingbeat forces`` chooses it.  A traced
    parameter cannot choose the step: differentiate at the value ``params`` holds, e.g.
    ``jax.grad(lambda J: cycle_average(p, 1.4e-3, 0.0, {"wing.J_psi": J}).lift)(p.wing.J_psi)``; far
    lighter or larger wings than ``params``' can make the fixed step unstable (NaN).
    """
    import jax.numpy as jnp

    from .params import with_dotted
    from .wing import WING_PARAMETERS, cycle_average as _cycle_average, stable_steps, wing_model

    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(WING_PARAMETERS))
    if unknown:
        raise InputError(f"overrides: {unknown[0]!r} is not a parameter of one wing's cycle "
                         f"(those are: {', '.join(WING_PARAMETERS)})")
    plain = {k: v for k, v in overrides.items() if _concrete(v) is not None}
    params = with_dotted(params, {k: float(v) for k, v in plain.items()}) if plain else params
    traced = {k: v for k, v in overrides.items() if k not in plain}
    k_value, psi0_value = _concrete(k_rot), _concrete(psi0_deg)
    if k_value is not None:
        check_stiffness(k_value)
    if psi0_value is not None:
        check_set_point(psi0_value)
    _warn_far_outside({"k_rot": k_value, "psi0_deg": psi0_value})
    n = params.numerics
    steps = stable_steps(wing_model(params), params.controller.k_max if k_value is None else k_value,
                         n.steps_per_cycle)
    return _cycle_average(wing_model(params, traced), k_rot, jnp.radians(psi0_deg), steps=steps,
                          max_cycles=n.max_cycles, tol=n.periodic_tol)


@functools.lru_cache(maxsize=8)
def _setup(params_json: str, scheme: str):
    from .flight import setup

    return setup(Params.model_validate_json(params_json), scheme=scheme)


def flight_setup(params: Params, scheme: str = "tunable-impedance"):
    """The trimmed flight setup of these parameters, computed once per process.

    ``scheme="split-cycle"``: the split-cycle vehicle (passive joints, a stroke actuator per wing)."""
    return _setup(params.model_dump_json(), scheme)


def get_controller(name_or_object, params: Params):
    """A controller: a built-in name (``"mahjoubi2012"``), ``"module:factory"``, or the object itself."""
    from .controller import make_controller

    if isinstance(name_or_object, str):
        return make_controller(name_or_object, params)
    if isinstance(name_or_object, type) or (callable(name_or_object) and not hasattr(name_or_object, "step")):
        raise InputError(f"controller: got {getattr(name_or_object, '__name__', name_or_object)!r}, a class or "
                         "function: pass the controller itself (e.g. factory(params)) or 'module:factory'")
    if not (callable(getattr(name_or_object, "init", None)) and callable(getattr(name_or_object, "step", None))):
        raise InputError(f"controller: {type(name_or_object).__name__} has no init(trim, start) and "
                         "step(state, measurement, reference)")
    return name_or_object


def scheme_of(controller) -> str:
    """The vehicle a controller flies: "tunable-impedance", or the "split-cycle" one it declares (``scheme``)."""
    return getattr(controller, "scheme", "tunable-impedance")


@dataclasses.dataclass
class Flight:
    """One flight: its trajectory (the contents of trajectory.nc) and summary."""

    trajectory: Any     # wingbeat.scenarios.Trajectory: the arrays of trajectory.nc, one sample per control tick
    summary: dict       # the numbers of summary.json
    record: Any         # the raw per-tick arrays (wingbeat.plant.Record, numpy)
    params: Params
    scenario: Any       # wingbeat.scenarios.Scenario
    controller: Any

    @functools.cached_property
    def dataset(self):
        """The trajectory as an xarray Dataset, as trajectory.nc reads back (built on first use)."""
        return self.trajectory.dataset()

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """The eight-panel figure of the paper's Figs 13-17: written to ``path`` (PNG), or returned."""
        from .plots import flight_figure

        return flight_figure(self.trajectory, None if path is None else Path(path), title)

    def animate(self, path: str | Path, slow: float = 1.0) -> Path:
        """A GIF of the flight in 3-D (body, wings at stroke and pitch, path, target); ``slow`` > 1 slows it."""
        from .animate import animate

        return animate(self.dataset, Path(path), slow=slow)

    def save(self, folder: str | Path) -> Path:
        """Write trajectory.nc, figure.png and summary.json into ``folder``, as ``wingbeat fly`` does."""
        from .results import write_json, write_netcdf

        folder = Path(folder)
        write_netcdf(self.trajectory, folder / "trajectory.nc")
        self.plot(folder / "figure.png")
        write_json(self.summary, folder / "summary.json")
        return folder


def scenario(name="target-seek", **fields):
    """A validated flight experiment (``wingbeat.scenarios.Scenario``): see its fields for units."""
    from .ranges import scenario_values
    from .scenarios import Scenario, make_scenario

    if isinstance(name, Scenario):  # validated again with the new fields (model_copy(update=) would not)
        sc = make_scenario(**{**name.model_dump(), **fields}) if fields else name
    else:
        sc = make_scenario(name=name, **fields)
    _warn_far_outside(scenario_values(sc))
    return sc


def fly(params: Params, scenario_or_name="target-seek", controller="mahjoubi2012", seed: int | None = None,
        **scenario_fields) -> Flight:
    """Fly one experiment and return its :class:`Flight`.

    ``scenario_or_name`` is a Scenario or one of hover-takeoff, pitch-tracking, target-seek,
    perturbation; further keywords are its fields (``target_m``, ``duration_s``, ``noise_pos_mm``,
    ``noise_ang_deg``, ...); ``seed`` fixes the measurement noise.  ``controller`` is a built-in
    name, ``"module:factory"`` or a controller object (docs/api.md, "Controllers").
    """
    from .scenarios import fly as fly_scenario, summarize, trajectory

    if seed is not None:
        scenario_fields["seed"] = seed
    sc = scenario(scenario_or_name, **scenario_fields)
    ctrl = get_controller(controller, params)
    s = flight_setup(params, scheme_of(ctrl))
    rec, wall = fly_scenario(s, sc, ctrl)
    summary = {**summarize(s, sc, rec, wall), "controller": _name(ctrl)}
    return Flight(trajectory(s, params, sc, rec, ctrl), summary, rec, params, sc, ctrl)


def _name(ctrl) -> str:
    from .scenarios import controller_name

    return controller_name(ctrl)


def hover(params: Params):
    """What a flight starts from: ``(plant, trim, vehicle_state)`` for :func:`wingbeat.rollout`.

    ``plant`` holds the vehicle's parameters (a pytree), its actuator limits and steps; ``trim`` is the
    hover command (``Command``: k_rot [N m/rad] and psi_0 [rad] of each wing, beta [rad]); the vehicle
    hovers trimmed at the origin facing +x.
    """
    from .flight import hover_command, initial_vehicle, plant

    s = flight_setup(params)
    return plant(s), hover_command(s), initial_vehicle(s, (0.0, 0.0, 0.0))


def flight_wind(params: Params, scenario_or_name="target-seek", **scenario_fields):
    """The wind field of an experiment (``wingbeat.WindField``, seeded by its seed) for
    ``rollout(..., wind=...)``; None in still air."""
    from .scenarios import wind

    return wind(flight_setup(params), scenario(scenario_or_name, **scenario_fields))


def damping(params: Params):
    """Stroke-averaged derivatives of the wings' wrench in the body's velocity and rates at hover
    (``wingbeat.stability.Derivatives``; with ``aero.body_relative`` on, the flapping counter-force)."""
    from .stability import derivatives

    return derivatives(flight_setup(params))


def stroke_stability(params: Params) -> dict:
    """Floquet modes of the hovering orbit (the stroke-to-stroke map of the full model, open loop) beside
    the stroke-averaged model's eigenvalues: the report of ``wingbeat stability`` (``wingbeat.floquet.analyse``).

    ``report["modes"]``: one dict per mode, least stable first, with ``growth_rate_per_s`` (log|mu| / T),
    ``frequency_rad_s`` (angle(mu) / T), ``multiplier`` and ``description``; ``report["comparison"]``: each
    averaged mode beside the full one it predicts, and whether the prediction ``holds``."""
    from .floquet import analyse

    return analyse(params, flight_setup(params))


def stroke_jacobians(params: Params):
    """The stroke-to-stroke map linearised at the hovering orbit (``wingbeat.floquet.StrokeMap``):
    x_{n+1} - x = A (x_n - x) + B (u_n - u) over the states ``wingbeat.floquet.STATE`` and the five TI
    inputs (k_L, k_R, psi0_L, psi0_R, beta), each command held for a stroke."""
    from .floquet import linearise

    return linearise(flight_setup(params))


def inputs(params: Params, scenario_or_name="target-seek", **scenario_fields):
    """Per-tick inputs (targets, pitch references, noise) and the impulse of an experiment, for rollout."""
    from .scenarios import flight_inputs, impulse

    sc = scenario(scenario_or_name, **scenario_fields)
    s = flight_setup(params)
    return flight_inputs(s, sc), impulse(sc)

