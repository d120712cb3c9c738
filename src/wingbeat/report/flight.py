"""One flight and its files (trajectory.nc, figure.png, summary.json): what ``wingbeat fly`` writes
and Section 7 of the report shows; ``wingbeat.fly`` and ``wingbeat.Flight`` (docs/api.md).

Light to import (``wingbeat.fly`` resolves without JAX, as docs/api.md promises): the flight's
modules load on the first flight, the figure's on the first plot.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

from ..params import Params


@dataclasses.dataclass
class Flight:
    """One flight: its trajectory (the contents of trajectory.nc) and summary."""

    trajectory: Any     # wingbeat.sim.scenarios.Trajectory: the arrays of trajectory.nc, one sample per control tick
    summary: dict       # the numbers of summary.json
    record: Any         # the raw per-tick arrays (wingbeat.sim.plant.Record, numpy)
    params: Params
    scenario: Any       # wingbeat.sim.scenarios.Scenario
    controller: Any

    @functools.cached_property
    def dataset(self):
        """The trajectory as an xarray Dataset, as trajectory.nc reads back (built on first use)."""
        return self.trajectory.dataset()

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """The eight-panel figure of the paper's Figs 13-17: written to ``path`` (PNG), or returned."""
        from ..figures.plots import flight_figure

        return flight_figure(self.trajectory, None if path is None else Path(path), title)

    def animate(self, path: str | Path, slow: float = 1.0) -> Path:
        """A GIF of the flight in 3-D (body, wings at stroke and pitch, path, target); ``slow`` > 1 slows it."""
        from ..figures.animate import animate

        return animate(self.dataset, Path(path), slow=slow)

    def save(self, folder: str | Path) -> Path:
        """Write trajectory.nc, figure.png and summary.json into ``folder``, as ``wingbeat fly`` does."""
        from ..results import write_json, write_netcdf

        folder = Path(folder)
        write_netcdf(self.trajectory, folder / "trajectory.nc")
        self.plot(folder / "figure.png")
        write_json(self.summary, folder / "summary.json")
        return folder


def scenario(name="target-seek", **fields):
    """A validated flight experiment (``wingbeat.sim.scenarios.Scenario``): see its fields for units."""
    from ..ranges import scenario_values, warn_far_outside
    from ..sim.scenarios import Scenario, make_scenario

    if isinstance(name, Scenario):  # validated again with the new fields (model_copy(update=) would not)
        sc = make_scenario(**{**name.model_dump(), **fields}) if fields else name
    else:
        sc = make_scenario(name=name, **fields)
    warn_far_outside(scenario_values(sc))
    return sc


def fly(params: Params, scenario_or_name="target-seek", controller="mahjoubi2012", seed: int | None = None,
        **scenario_fields) -> Flight:
    """Fly one experiment and return its :class:`Flight`.

    ``scenario_or_name`` is a Scenario or one of hover-takeoff, pitch-tracking, target-seek,
    perturbation; further keywords are its fields (``target_m``, ``duration_s``, ``noise_pos_mm``,
    ``noise_ang_deg``, ...); ``seed`` fixes the measurement noise.  ``controller`` is a built-in
    name, ``"module:factory"`` or a controller object (docs/api.md, "Controllers").
    """
    from ..control.protocol import scheme_of
    from ..control.registry import get_controller
    from ..sim.scenarios import fly as fly_scenario, summarize, trajectory
    from ..sim.trim import flight_setup

    if seed is not None:
        scenario_fields["seed"] = seed
    sc = scenario(scenario_or_name, **scenario_fields)
    ctrl = get_controller(controller, params)
    s = flight_setup(params, scheme_of(ctrl))
    rec, wall = fly_scenario(s, sc, ctrl)
    summary = {**summarize(s, sc, rec, wall), "controller": _name(ctrl)}
    return Flight(trajectory(s, params, sc, rec, ctrl), summary, rec, params, sc, ctrl)


def _name(ctrl) -> str:
    from ..sim.scenarios import controller_name

    return controller_name(ctrl)
