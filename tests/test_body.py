"""Rigid-body dynamics, Eqs 32-33: gravity, drag, Euler-angle kinematics, conservation."""

import math

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.physics.body import BodyState, body_derivative, body_model, euler_zxy, quaternion_zxy, rotation_matrix
from wingbeat.params import load_params, with_overrides

from tolerances import FORMULA


def integrate(model, state, force, torque, t_end, steps):
    """Classical RK4 on the body alone (the tests' reference integrator)."""
    h = t_end / steps

    def f(s):
        return body_derivative(model, s, force, torque)

    def add(s, d, a):
        return jax.tree_util.tree_map(lambda x, y: x + a * y, s, d)

    def step(s, _):
        k1 = f(s)
        k2 = f(add(s, k1, h / 2))
        k3 = f(add(s, k2, h / 2))
        k4 = f(add(s, k3, h))
        s = jax.tree_util.tree_map(lambda x, a, b, c, d: x + h / 6 * (a + 2 * b + 2 * c + d), s, k1, k2, k3, k4)
        return s._replace(attitude=s.attitude / jnp.linalg.norm(s.attitude)), None

    return jax.lax.scan(step, state, None, length=steps)[0]


def rest(attitude=(1.0, 0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0)):
    return BodyState(jnp.zeros(3), jnp.zeros(3), jnp.array(attitude), jnp.array(rates))


def test_free_fall_without_drag_is_parabolic():
    model = body_model(with_overrides(load_params(), body={"b_v": 0.0}))
    tilted = quaternion_zxy(0.3, -0.5, 1.0)  # attitude must not matter
    s = integrate(model, rest(tilted), jnp.zeros(3), jnp.zeros(3), 0.5, 50)
    # RK4 is exact on a parabola: rounding only (x, y: residues of 1e-17 m; z: within np.allclose's rtol)
    assert np.allclose(s.position, [0, 0, -0.5 * 9.81 * 0.25], atol=1e-12)


def test_free_fall_with_quadratic_drag_reaches_terminal_velocity():
    """Eq 32 with b_v: v(t) = -v_t tanh(g t / v_t), v_t = sqrt(m g / b_v)."""
    p = load_params()
    model = body_model(p)
    t = 1.0
    s = integrate(model, rest(), jnp.zeros(3), jnp.zeros(3), t, 2000)
    v_t = math.sqrt(p.body.m_body * 9.81 / p.body.b_v)
    assert math.isclose(float(s.velocity[2]), -v_t * math.tanh(9.81 * t / v_t), rel_tol=1e-8)


def test_wing_lift_equal_to_weight_hovers():
    p = load_params()
    model = body_model(p)
    s = integrate(model, rest(), jnp.array([0.0, 0.0, p.weight]), jnp.zeros(3), 1.0, 100)
    # measured exactly 0; on another CPU weight / m - g may be an ulp of g (2e-15 m/s^2): FORMULA still
    # catches a hover force off by 1e-13 of the weight
    assert np.allclose(s.position, 0.0, atol=FORMULA) and np.allclose(s.velocity, 0.0, atol=FORMULA)


def test_euler_zxy_round_trip_and_matrix_order():
    for roll, pitch, yaw in ((0.1, -0.2, 0.3), (-1.2, 2.5, -3.0), (0.0, 0.0, 1.5)):
        q = quaternion_zxy(roll, pitch, yaw)
        assert np.allclose(euler_zxy(q), (roll, pitch, yaw), atol=FORMULA)  # a few transcendentals: ~1e-15 rad
        c, s = math.cos, math.sin
        rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
        rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
        ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
        assert np.allclose(rotation_matrix(q), rz @ rx @ ry, atol=FORMULA)


def test_torque_free_rotation_conserves_momentum_and_energy():
    model = body_model(with_overrides(load_params(), body={"b_omega": 0.0}))
    s0 = rest(rates=(2.0, 0.3, -1.0))
    s = integrate(model, s0, jnp.zeros(3), jnp.zeros(3), 1.0, 4000)

    def world_momentum(st):
        return rotation_matrix(st.attitude) @ (jnp.asarray(model.inertia) * st.rates)

    assert np.allclose(world_momentum(s), world_momentum(s0), rtol=1e-8, atol=1e-12)
    energy = [float(jnp.sum(jnp.asarray(model.inertia) * st.rates**2)) for st in (s0, s)]
    assert math.isclose(*energy, rel_tol=1e-8)


def test_rotational_damping_decays_rates():
    """Eq 33 about a principal axis: omega(t) = omega_0 exp(-b_omega t / J)."""
    p = load_params()
    model = body_model(p)
    s = integrate(model, rest(rates=(0.0, 0.0, 1.0)), jnp.zeros(3), jnp.zeros(3), 0.01, 400)
    assert math.isclose(float(s.rates[2]), math.exp(-p.body.b_omega * 0.01 / p.body.J_zz), rel_tol=1e-7)


def test_newton_euler_matches_a_hand_calculation_with_every_component_non_zero():
    """Eqs 32-33 term by term: moving, tilted, rotating, pushed and twisted, so no term can vanish."""
    p = with_overrides(load_params(), body={"J_xx": 1e-5, "J_yy": 2e-5, "J_zz": 2.5e-5})  # every gyroscopic term
    model = body_model(p)
    q = np.array([0.9, 0.2, -0.3, 0.25])
    q /= np.linalg.norm(q)
    v, om = np.array([0.4, -0.3, 0.2]), np.array([1.5, 2.0, -0.7])
    force, torque = np.array([0.01, -0.02, 0.05]), np.array([2e-4, -1e-4, 3e-4])
    d = body_derivative(model, BodyState(jnp.array([0.1, -0.2, 0.3]), jnp.asarray(v), jnp.asarray(q), jnp.asarray(om)),
                        jnp.asarray(force), jnp.asarray(torque))
    R = np.asarray(rotation_matrix(q))
    m, J = p.body.m_body, np.array([p.body.J_xx, p.body.J_yy, p.body.J_zz])
    gravity = R.T @ np.array([0.0, 0.0, -9.81])  # world gravity seen in the body frame
    v_dot = force / m + gravity - p.body.b_v * np.linalg.norm(v) * v / m - np.cross(om, v)  # Eq 32
    om_dot = (torque - np.cross(om, J * om) - p.body.b_omega * om) / J  # Eq 33
    w, x, y, z = q
    q_dot = 0.5 * np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]]) @ np.r_[0.0, om]
    np.testing.assert_allclose(d.position, R @ v, rtol=FORMULA)  # measured 2e-16 apart: FORMULA is 5000 times that
    np.testing.assert_allclose(d.velocity, v_dot, rtol=FORMULA)
    np.testing.assert_allclose(d.rates, om_dot, rtol=FORMULA)
    np.testing.assert_allclose(d.attitude, q_dot, rtol=FORMULA)
    assert np.all(np.abs(np.cross(om, v)) > 0.02 * np.abs(v_dot))  # omega x v is felt in every component
