"""The stroke-averaged vehicle (wingbeat.analysis.averaged): its wrench map, its hover and its speed of agreement."""

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.analysis import averaged as av
from wingbeat.api import flight_setup
from wingbeat.analysis.authority import trim_inputs
from wingbeat.sim.trim import hover_command
from wingbeat.sim.scenario_config import make_scenario

from hold import Hold
from tolerances import FLIGHT_M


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
    # measured exactly the weight (3.9e-2 N): 1e-12 N is 2.5e-11 of it, 1e5 ulps
    assert np.allclose(hover, [0, 0, params.weight, 0, 0, 0], atol=1e-12)
    # off the nodes and off the trim, both wings differently: the map against the exact harmonics
    v = np.array([3.3e-3, 6.1e-3, np.radians(-7.3), np.radians(4.1), np.radians(-3.0)])
    exact = av.exact_mean_wrench(params, v)
    approx = np.asarray(av.mean_wrench(m, v[:2], v[2:4], v[4]))
    assert np.abs(approx - exact).max() < 1e-3 * params.weight
    assert abs(approx[3]) > 1e-2 * params.weight * params.body.R_0  # a real roll moment, not a zero


def test_averaged_vehicle_hovers_trimmed_and_rolls_with_differential_stiffness(params):
    """At the trim it stays at rest; stiffening the left wing (less lift on +y) rolls it left side down."""
    s = flight_setup(params)
    trim = hover_command(s)
    sc = make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=0.5)
    rec = av.fly_averaged(params, sc, Hold(trim))
    assert np.abs(rec.position).max() < 1e-9 and np.abs(rec.angles).max() < 1e-9  # measured exactly 0
    stiff_left = trim._replace(k_rot=np.array([trim.k_rot[0] * 1.2, trim.k_rot[1]]))
    rec = av.fly_averaged(params, sc, Hold(stiff_left))
    assert rec.angles[-1, 0] < -np.radians(0.5)  # roll > 0 lifts the left side


def test_batched_averaged_flights_match_single_ones(params):
    from wingbeat.sim.scenarios import paper_controller

    s = flight_setup(params)
    scenarios = [make_scenario(name="target-seek", duration_s=2.0, noise_pos_mm=2, noise_ang_deg=1, seed=i)
                 for i in range(3)]
    batch = av.fly_averaged(params, scenarios, paper_controller(s))
    one = av.fly_averaged(params, scenarios[2], paper_controller(s))
    assert np.allclose(batch.position[2], one.position, rtol=0, atol=FLIGHT_M)  # two programs: measured 1.1e-16 m
    assert not np.allclose(batch.position[0], batch.position[1])  # the seeds differ


def test_carried_wrench_is_rk4_with_every_stage_looked_up(params):
    """The rollout looks the wrench up twice per step and carries the end's to the next tick: the same
    flight as a plain RK4 that looks it up at every stage from the lagged actuators (Fig 12's lags)."""
    from wingbeat.physics.body import newton_euler

    s = flight_setup(params)
    trim = hover_command(s)
    cmd = trim._replace(k_rot=np.array([trim.k_rot[0] * 1.1, trim.k_rot[1] * 0.95]), beta=np.asarray(0.05))
    sc = make_scenario(name="target-seek", target_m=(0.0, 0.0, 0.0), duration_s=0.1)
    rec = av.fly_averaged(params, sc, Hold(cmd))
    plant = av.averaged_plant(params, s)
    h = plant.dt
    b = av.hover_state(s).body
    body = [np.asarray(x, float) for x in (b.position, b.velocity, b.attitude, b.rates)]
    act = [np.asarray(x, float) for x in (trim.k_rot, trim.psi_0, trim.beta)]
    targets, rates = (cmd.k_rot, cmd.psi_0, cmd.beta), (plant.k_rate, plant.psi0_rate, plant.beta_rate)

    @jax.jit
    def derivative(y, a):
        w = av.mean_wrench(plant.map, *a)
        return [jnp.stack(d) for d in newton_euler(plant.body, tuple(y[1]), tuple(y[2]), tuple(y[3]),
                                                   [w[i] for i in range(3)], [w[i] for i in range(3, 6)])]

    def f(y, sigma):
        return [np.asarray(d) for d in derivative(y, [t + (x - t) * np.exp(-r * sigma) for x, t, r in zip(act, targets, rates)])]

    for k in range(len(rec.crash) - 1):
        assert np.abs(rec.position[k] - body[0]).max() < FLIGHT_M  # two programs: measured 1e-18 m
        k1 = f(body, 0.0)
        k2 = f([y + 0.5 * h * d for y, d in zip(body, k1)], 0.5 * h)
        k3 = f([y + 0.5 * h * d for y, d in zip(body, k2)], 0.5 * h)
        k4 = f([y + h * d for y, d in zip(body, k3)], h)
        body = [y + h / 6 * (a + 2 * b_ + 2 * c + d) for y, a, b_, c, d in zip(body, k1, k2, k3, k4)]
        body[2] = body[2] / np.linalg.norm(body[2])
        act = [t + (x - t) * np.exp(-r * h) for x, t, r in zip(act, targets, rates)]
    assert np.abs(rec.position[-1] - body[0]).max() < FLIGHT_M and np.abs(rec.position[-1]).max() > 1e-5  # it moved
