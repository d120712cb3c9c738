"""Each sub-controller of Section 6 on its own: saturation, switching and signs."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.control.mahjoubi2012 import (Measurement, Reference, controller_model, hybrid, initial_state, pitch_control,
                                              roll_attenuation, step)

deg = math.radians


@pytest.fixture()
def model(params):
    return controller_model(params)


def test_pitch_pi_saturates_the_stroke_bias(model):
    _, beta = pitch_control(model, 0.0, deg(10), 0.0)  # nose 10 deg down: stroke forwards
    assert float(beta) == pytest.approx(deg(15))
    _, beta = pitch_control(model, 0.0, deg(-10), 0.0)
    assert float(beta) == pytest.approx(-deg(15))
    _, beta = pitch_control(model, 0.0, deg(0.1), 0.0)  # linear range: beta = -(Kp e + Ki int e)
    assert float(beta) == pytest.approx(10 * deg(0.1) + 0.1 * deg(0.1) * model.dt, rel=1e-9)


def test_hybrid_switches_between_speed_and_position_control(model):
    args = (model.V_V, model.vz_Kp, model.z_Kp, model.z_Ki, model.z_Kd)
    # far away: speed control towards V reduced inside slow_radius
    hold, _, u = hybrid(model, 1.0, 0.0, False, 0.0, *args)
    assert not bool(hold) and float(u) == pytest.approx(25 * 1.0)
    hold, _, u = hybrid(model, 0.05, 0.2, False, 0.0, *args)
    assert not bool(hold) and float(u) == pytest.approx(25 * (0.5 - 0.2))
    # close and slow: PID on position
    hold, integral, u = hybrid(model, 0.005, 0.05, False, 0.0, *args)
    assert bool(hold) and float(integral) == pytest.approx(0.005 * model.dt)
    assert float(u) == pytest.approx(100 * 0.005 - 5 * 0.05 + 1 * 0.005 * model.dt)
    # close but fast: stays in speed control
    hold, _, _ = hybrid(model, 0.005, 0.2, False, 0.0, *args)
    assert not bool(hold)
    # holding, small disturbance: keeps holding; pushed past release_error: back to speed control
    assert bool(hybrid(model, 0.05, 0.5, True, 0.0, *args)[0])
    assert not bool(hybrid(model, 0.2, 0.0, True, 0.0, *args)[0])


def test_roll_attenuation_hits_the_lower_wing(model):
    gamma, att = roll_attenuation(model, deg(0.3))  # right side down
    assert float(gamma) == pytest.approx(1 - 100 * deg(0.3))
    np.testing.assert_allclose(att, [1.0, float(gamma)])
    gamma, att = roll_attenuation(model, -deg(2.0))
    assert float(gamma) == 0.0  # clipped: exact
    np.testing.assert_allclose(att, [0.0, 1.0])


def _state(model):
    return initial_state(model, jnp.zeros(3), 0.0, model.k_nominal, 0.0, 4)


def _step(model, target, yaw_deg=0.0, roll_deg=0.0, climb=0.0):
    """One update from a controller that has seen the vehicle at rest (or climbing at ``climb`` m/s)."""
    m = Measurement(jnp.zeros(3), jnp.array([deg(roll_deg), 0.0, deg(yaw_deg)]))
    past = jnp.tile(jnp.concatenate([jnp.zeros(3), m.angles]), (4, 1))
    past = past.at[:, 2].set(-climb * model.dt * jnp.arange(4, 0, -1))
    s = _state(model)._replace(past=past, roll=jnp.asarray(deg(roll_deg)))  # it has seen this roll a while
    return step(model, s, m, Reference(jnp.asarray(target, float), jnp.zeros(())))


def test_steering_uses_opposite_set_points_towards_the_target(model):
    _, cmd, diag = _step(model, [1.0, 1.0, 0.0])  # 45 deg to the left
    assert bool(diag.steering)
    np.testing.assert_allclose(np.degrees(cmd.psi_0), [15.0, -15.0])  # saturated, right wing pushes
    _, cmd, diag = _step(model, [1.0, -1.0, 0.0])  # to the right: mirrored
    np.testing.assert_allclose(np.degrees(cmd.psi_0), [-15.0, 15.0])


def test_target_ahead_uses_same_sign_forward_thrust(model):
    _, cmd, diag = _step(model, [1.0, 0.01, 0.0])
    assert not bool(diag.steering)
    # both wings: the same operations on the same numbers (no roll, no attenuation): equal to the bit
    assert float(cmd.psi_0[0]) == float(cmd.psi_0[1]) and float(cmd.psi_0[0]) == pytest.approx(-deg(15))
    _, cmd, diag = _step(model, [-1.0, 0.01, 0.0])  # dead astern (within 2 deg): backs onto it
    assert not bool(diag.steering) and float(cmd.psi_0[0]) == pytest.approx(deg(15))


def test_target_behind_and_aside_is_turned_to(model):
    _, cmd, diag = _step(model, [-1.0, 1.0, 0.0])  # 135 deg to the left: turn left to face it
    assert bool(diag.steering) and float(diag.deviation) == pytest.approx(deg(135))
    np.testing.assert_allclose(np.degrees(cmd.psi_0), [15.0, -15.0])
    _, cmd, diag = _step(model, [1.0, 0.0, 0.0], yaw_deg=-150.0)  # heading away to the right: turn left, past 180
    assert bool(diag.steering) and float(diag.deviation) == pytest.approx(deg(150))


def test_lift_controller_limits_stiffness(model):
    _, cmd, _ = _step(model, [0.0, 0.0, 5.0])  # climb hard: softest joint
    assert float(cmd.k_rot[0]) == pytest.approx(model.k_min)
    _, cmd, _ = _step(model, [0.0, 0.0, -5.0])  # sink at V_V: stiffer, within the limits
    assert float(cmd.k_rot[0]) == pytest.approx(model.k_nominal + model.k_unit * model.vz_Kp * model.V_V)
    _, cmd, _ = _step(model, [0.0, 0.0, -5.0], climb=1.0)  # climbing while it should sink: stiffest
    assert float(cmd.k_rot[0]) == pytest.approx(model.k_max)


def test_roll_filter_smooths_what_eq_38_sees(model):
    m = Measurement(jnp.zeros(3), jnp.array([deg(1.0), 0.0, 0.0]))
    s = _state(model)._replace(past=jnp.tile(jnp.concatenate([jnp.zeros(3), m.angles]), (4, 1)))
    s, _, diag = step(model, s, m, Reference(jnp.zeros(3), jnp.zeros(())))
    alpha = model.dt / (model.roll_filter + model.dt)
    assert float(s.roll) == pytest.approx(alpha * deg(1.0))  # one tick of a first-order low-pass
    assert float(diag.gamma) == pytest.approx(1 - 100 * alpha * deg(1.0))


def test_roll_attenuation_applies_while_flying(model):
    _, cmd, diag = _step(model, [1.0, 0.01, 0.0], roll_deg=0.2)
    assert float(diag.gamma) == pytest.approx(1 - 100 * deg(0.2))
    assert float(cmd.psi_0[1]) == pytest.approx(float(cmd.psi_0[0]) * float(diag.gamma))
