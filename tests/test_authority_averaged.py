"""The stroke-averaged vehicle (wingbeat.averaged): its wrench map, its hover and its speed of agreement."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import averaged as av
from wingbeat.api import flight_setup
from wingbeat.authority import trim_inputs
from wingbeat.flight import hover_command
from wingbeat.scenario_config import make_scenario


def test_map_interpolation_error_is_small(params):
    """Bilinear in (1/k_rot, psi_0) on 33 x 25 nodes: at the cell centres, where it is worst, every
    wrench component within 1e-3 of the weight (forces) or weight x R_0 (moments), at any beta."""
    err = av.map_error(params)
    assert max(err.values()) < 1e-3
    assert min(err.values()) > 0  # it is an interpolation, not the exact map


def test_map_matches_exact_wrench_and_hovers_at_the_trim(params):
    s = flight_setup(params)
    m = av.wrench_map(params)
    u = trim_inputs(s.trim)
    hover = np.asarray(av.mean_wrench(m, u[:2], u[2:4], u[4]))
    assert np.allclose(hover, [0, 0, params.weight, 0, 0, 0], atol=1e-12)
    # off the nodes and off the trim, both wings differently: the map against the exact harmonics
    v = np.array([3.3e-3, 6.1e-3, np.radians(-7.3), np.radians(4.1), np.radians(-3.0)])
    exact = av.exact_mean_wrench(params, v)
    approx = np.asarray(av.mean_wrench(m, v[:2], v[2:4], v[4]))
    assert np.abs(approx - exact).max() < 1e-3 * params.weight
    assert abs(approx[3]) > 1e-2 * params.weight * params.body.R_0  # a real roll moment, not a zero


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Hold:
    """Commands a fixed input; no state."""

    command: object

    def init(self, trim, start):
        return jnp.zeros(())

    def step(self, state, measurement, reference):
        return state, self.command


def test_averaged_vehicle_hovers_trimmed_and_rolls_with_differential_stiffness(params):
    """At the trim it stays at rest; stiffening the left wing (less lift on +y) rolls it left side down."""
    s = flight_setup(params)
    trim = hover_command(s)
    sc = make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=0.5)
    rec = av.fly_averaged(params, sc, Hold(trim))
    assert np.abs(rec.position).max() < 1e-9 and np.abs(rec.angles).max() < 1e-9
    stiff_left = trim._replace(k_rot=np.array([trim.k_rot[0] * 1.2, trim.k_rot[1]]))
    rec = av.fly_averaged(params, sc, Hold(stiff_left))
    assert rec.angles[-1, 0] < -np.radians(0.5)  # roll > 0 lifts the left side


def test_batched_averaged_flights_match_single_ones(params):
    from wingbeat.scenarios import paper_controller

    s = flight_setup(params)
    scenarios = [make_scenario(name="target-seek", duration_s=2.0, noise_pos_mm=2, noise_ang_deg=1, seed=i)
                 for i in range(3)]
    batch = av.fly_averaged(params, scenarios, paper_controller(s))
    one = av.fly_averaged(params, scenarios[2], paper_controller(s))
    assert np.allclose(batch.position[2], one.position, atol=1e-12)
    assert not np.allclose(batch.position[0], batch.position[1])  # the seeds differ
