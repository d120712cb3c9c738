"""A study's flights (wingbeat.study.flight_table, _scenario): a seed of its own per flight, headings from +x."""

import math

import numpy as np
import pytest

from wingbeat.studies import study
from wingbeat.studies.study import make_config


def _seeds_are_distinct(table):
    seeds = table["flight_seed"]
    assert len(set(seeds.tolist())) == len(seeds)


@pytest.mark.parametrize("kind, grid", [
    ("noise", dict(noise_pos_mm=(0.0, 1.0, 2.5), noise_ang_deg=(0.0, 0.5, 1.0))),
    ("wind", dict(wind_m_s=(0.0, 0.4, 1.0), direction_deg=(0.0, 90.0, 225.0))),
])
def test_every_flight_of_a_grid_has_its_own_seed_and_other_cells_change_none(kind, grid):
    """No two flights share a seed (two cells with the same seed fly the same noise or turbulence),
    in every cell of both axes and every run; and a cell's seeds do not depend on which other levels
    the study has (seeds from the cell's values, not its place)."""
    table = study.flight_table(make_config(kind=kind, scenario="hover-takeoff", runs=3, seed=11, **grid))
    _seeds_are_distinct(table)
    first, second = (name for name in grid)
    cell = lambda t, a, b: t["flight_seed"][(t[first] == a) & (t[second] == b)].tolist()  # noqa: E731
    alone = study.flight_table(make_config(kind=kind, scenario="hover-takeoff", runs=3, seed=11,
                                           **{first: (grid[first][1],), second: (grid[second][2],)}))
    assert cell(table, grid[first][1], grid[second][2]) == alone["flight_seed"].tolist()
    other = study.flight_table(make_config(kind=kind, scenario="hover-takeoff", runs=3, seed=12, **grid))
    assert not set(other["flight_seed"].tolist()) & set(table["flight_seed"].tolist())  # the study's seed counts


def test_perturbation_flights_have_their_own_seeds():
    _seeds_are_distinct(study.flight_table(make_config(kind="perturbation", scenario="perturbation", runs=20, seed=3,
                                                       impulse_force_N=(0.0, 0.1), impulse_torque_Nm=(0.0, 0.01))))


@pytest.mark.parametrize("heading", [30.0, 120.0, -75.0])
def test_wind_study_headings_are_measured_from_x_towards_y(heading):
    """A gust of peak P at heading h blows along (cos h, sin h, 0); the frozen turbulence travels so."""
    level = 0.7
    gusts = make_config(kind="wind", scenario="hover-takeoff", runs=1, seed=1, wind_m_s=(level,), direction_deg=(heading,))
    sc = study._scenario(gusts, study.flight_table(gusts), 0)
    h = math.radians(heading)
    np.testing.assert_allclose(sc.gust_m_s, (level * math.cos(h), level * math.sin(h), 0.0), rtol=1e-12, atol=1e-15)
    turbulent = gusts.model_copy(update={"disturbance": "turbulence"})
    sc = study._scenario(turbulent, study.flight_table(turbulent), 0)
    assert sc.turbulence_m_s == level and not any(sc.gust_m_s)
    from wingbeat.physics.wind import wind_field

    field = wind_field(sigma=sc.turbulence_m_s, speed=sc.turbulence_speed_m_s, heading_deg=sc.turbulence_heading_deg,
                       duration=0.1)
    np.testing.assert_allclose(np.asarray(field.advection) / sc.turbulence_speed_m_s, (math.cos(h), math.sin(h), 0.0),
                               atol=1e-15)
