"""What the RL environment observes (wingbeat.envs): rates with the state's sign, noise in its units,
and the observation as the agent gets it: each component over its documented scale, clipped."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.physics.body import euler_zxy
from wingbeat.sim.envs import FlightEnv


@pytest.fixture(scope="module")
def env(params):
    return FlightEnv(params, "target-seek", noise_pos_mm=3.0, noise_ang_deg=2.0)


def test_observed_rates_have_the_sign_of_the_motion(env):
    """Measurements that move at a known velocity and angular rate over the last two strokes: the
    observation is (target - mean position, mean angles, their rates, target), the rates those."""
    state, _ = env.reset(jax.random.PRNGKey(5))
    w, dt = env.window, env.plant.dt
    velocity, spin = np.array([0.21, -0.34, 0.12]), np.array([-0.8, 0.5, 1.3])
    start = np.array([0.05, -0.02, 0.3, 0.1, -0.05, 0.2])
    ticks = np.arange(2 * w)[:, None] * dt
    history = start + ticks * np.r_[velocity, spin]
    obs = np.asarray(env._features(state._replace(history=jnp.asarray(history))))
    target = np.asarray(state.target)
    assert np.all(np.abs(target) > 0)
    now = history[w:].mean(axis=0)
    np.testing.assert_allclose(obs[0:3], target - now[:3], rtol=1e-12)
    np.testing.assert_allclose(obs[3:6], now[3:], rtol=1e-12)
    np.testing.assert_allclose(obs[6:9], velocity, rtol=1e-9)
    np.testing.assert_allclose(obs[9:12], spin, rtol=1e-9)
    np.testing.assert_allclose(obs[12:15], target, rtol=1e-15)


def test_measurement_noise_has_the_configured_size_in_si_units(env):
    """noise_pos_mm = 3 and noise_ang_deg = 2 (standard deviations) are 3e-3 m and 2 pi / 180 rad on
    the measured position and angles.  2e4 draws: the standard deviations to 3 % (scatter 0.5 %)."""
    state, _ = env.reset(jax.random.PRNGKey(1))
    flight = state.flight
    body = flight.vehicle.body
    truth = np.r_[np.asarray(body.position), np.asarray(jnp.stack(euler_zxy(body.attitude)))]
    keys = jax.random.split(jax.random.PRNGKey(2), 20000)
    seen = np.asarray(jax.jit(jax.vmap(lambda k: env._sense(state.sensor, flight, k, 0)[1]))(keys))
    std = (seen - truth).std(axis=0)
    np.testing.assert_allclose(std[:3], 3e-3, rtol=0.03)
    np.testing.assert_allclose(std[3:], math.radians(2.0), rtol=0.03)


def test_the_agent_sees_the_features_over_their_documented_scales_clipped(env):
    """docs/api.md: position error / 0.2 m, angles / 0.2 rad, rates / 0.5 m/s and 0.5 rad/s, target / 1 m,
    each clipped to +-10 (a 3 m error is 15 scales: clipped)."""
    from wingbeat.sim.envs import OBS_BOUND, OBS_SCALE

    state, _ = env.reset(jax.random.PRNGKey(5))
    far = state._replace(target=jnp.array([3.0, 0.1, -0.05]))
    features, obs = np.asarray(env._features(far)), np.asarray(env._observe(far))
    np.testing.assert_allclose(obs[1:], features[1:] / OBS_SCALE[1:], rtol=1e-12)
    assert obs[0] == OBS_BOUND and features[0] / OBS_SCALE[0] > OBS_BOUND


def test_the_reward_terms_are_their_documented_forms(params):
    """effort = 1 - |a|^2 / 5: 0 at a corner of the action box, 0.75 at half of it; distance =
    1 / (1 + (d / 0.1 m)^2), by hand from the state the step returns.  One term each, so the reward is it."""
    from wingbeat.sim.envs import POSITION_SCALE

    assert POSITION_SCALE == 0.1  # the documented scale (docs/api.md, the reward table)
    for terms, action, expected in (({"effort": 1.0}, np.ones(5), lambda s: 0.0),
                                    ({"effort": 1.0}, np.full(5, -0.5), lambda s: 0.75),
                                    ({"distance": 1.0}, np.zeros(5), lambda s: 1.0 / (1.0 + (np.linalg.norm(
                                        np.asarray(s.target) - np.asarray(s.flight.vehicle.body.position)) / 0.1) ** 2))):
        env = FlightEnv(params, "target-seek", reward=terms)
        state, _ = env.reset(jax.random.PRNGKey(3))
        new, _, reward, terminated, _ = env.jit(env.step)(state, jnp.asarray(action))
        assert not terminated
        assert float(reward) == pytest.approx(expected(new), rel=1e-12, abs=1e-15), terms
