"""The full-authority TI controller, flown on the full flapping model (issue 12's acceptance)."""

import numpy as np
import pytest

from wingbeat.analysis import averaged as av
from wingbeat.api import flight_setup
from wingbeat.control.registry import make_controller
from wingbeat.control.full_authority import FullAuthority, directions, hover_roll, roll_scores, seek_scores
from wingbeat.sim.scenario_config import make_scenario
from wingbeat.sim.scenarios import fly_batch


@pytest.fixture(scope="module")
def controller(params):
    ctrl = make_controller("full-authority", params)
    assert isinstance(ctrl, FullAuthority)
    return ctrl


def test_reaches_every_direction_and_settles_altitude(params, controller):
    """The 26 directions of a 3 x 3 x 3 grid at 1.2 m, requested at 1 s: within 5 cm by 6 s and within
    2 cm from 6 to 7 s; and the (1, 1, 1) seek's altitude within 1 cm for good by 3.4 s.  One batch
    of 27 flights of 7 s.  The averaged model, flown alike, ends within 2 cm of the full one."""
    targets = np.vstack([directions(1.2), [1.0, 1.0, 1.0]])
    scenarios = [make_scenario(name="target-seek", target_m=tuple(x), duration_s=7.0) for x in targets]
    rec = fly_batch(flight_setup(params), scenarios, controller=controller)
    score = seek_scores(rec, targets, 0.01)
    assert not score["crashed"].any()
    assert score["arrival_s"][:26].max() <= 6.0
    assert score["held_m"][:26].max() <= 0.02
    t = np.arange(rec.position.shape[1]) * 0.01
    altitude_off = np.abs(rec.position[26, :, 2] - 1.0) >= 0.01
    assert t[np.flatnonzero(altitude_off)[-1] + 1] <= 3.4
    averaged = av.fly_averaged(params, scenarios[:26], controller)
    assert np.linalg.norm(averaged.position[:, -1] - rec.position[:26, -1], axis=-1).max() < 0.02


def test_corrects_a_hover_roll(params, controller):
    """2 deg of roll in hover: TI rolls back with differential stiffness (the paper's controller cannot,
    docs/reproduction.md section 8), below 0.1 deg by 1 s and kept there (issue 12), never 2 cm away."""
    rec = hover_roll(params, controller, 2.0, duration_s=2.0)
    score = roll_scores(rec, 0.01)
    assert score["roll_after_1s_deg"] < 0.1
    assert score["displacement_m"] < 0.02
    assert np.ptp(rec.command_k_rot[:20, 0] - rec.command_k_rot[:20, 1]) > 1e-3  # differential stiffness did it


def test_the_observer_tracks_a_ramp_without_lag(controller):
    """The measurement is the mean of the last `window` samples, which lags a ramp x = v t by (window - 1) / 2
    samples.  Fed that mean of a constant-velocity ramp (no commanded acceleration), the observer must
    settle on x(t_now) and v exactly: a lag off by a sample would leave a bias of dt v / 2 (1.5 mm here)."""
    import jax.numpy as jnp

    from wingbeat.control.full_authority import Estimate, _observe

    dt, window = controller.dt, controller.window
    v = jnp.array([0.3, -0.2, 0.1, 0.05, -0.04, 0.03])  # m/s and rad/s: angles far from wrapping
    est = Estimate(jnp.zeros(6), jnp.zeros(6))
    ticks = 300  # 3 s: many times the observer's 1 / 30 s settling
    for k in range(1, ticks + 1):
        samples = (k - np.arange(window)) * dt  # this tick's and the window - 1 before it
        est = _observe(controller, est, v * samples.mean(), jnp.zeros(6))
    np.testing.assert_allclose(est.value, v * ticks * dt, rtol=0, atol=1e-9)
    np.testing.assert_allclose(est.rate, v, rtol=0, atol=1e-8)
