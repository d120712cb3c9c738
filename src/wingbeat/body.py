"""Rigid-body dynamics of the two-winged vehicle (Section 5, Eqs 32-33 and 36).

State: world position p, body-frame velocity v, attitude quaternion q (body -> world, scalar
first) and body-frame rates omega.  World frame: z up.  Attitude is reported as Tait-Bryan ZXY
angles, R = Rz(yaw) Rx(roll) Ry(pitch) (docs/conventions.md).  The wings' forces and moments
enter as body-frame vectors; their geometry (Eqs 34-35) is the flight model's business.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from .params import Params


class BodyState(NamedTuple):
    position: jnp.ndarray  # world frame [m]
    velocity: jnp.ndarray  # body frame [m/s]
    attitude: jnp.ndarray  # unit quaternion (w, x, y, z), body -> world
    rates: jnp.ndarray     # body frame [rad/s]


class BodyModel(NamedTuple):
    mass: float
    inertia: jnp.ndarray  # diagonal of J_body (Eq 36)
    b_omega: float
    b_v: float
    g: float


def body_model(params: Params) -> BodyModel:
    b = params.body
    return BodyModel(b.m_body, jnp.array([b.J_xx, b.J_yy, b.J_zz]), b.b_omega, b.b_v, params.environment.g)


def rotation_matrix(q):
    """Body -> world rotation of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return jnp.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler_zxy(q):
    """(roll, pitch, yaw) with R = Rz(yaw) Rx(roll) Ry(pitch): the paper's Tait-Bryan ZXY angles."""
    r = rotation_matrix(q)
    roll = jnp.arcsin(jnp.clip(r[2, 1], -1.0, 1.0))
    pitch = jnp.arctan2(-r[2, 0], r[2, 2])
    yaw = jnp.arctan2(-r[0, 1], r[1, 1])
    return roll, pitch, yaw


def quaternion_zxy(roll, pitch, yaw):
    """Inverse of :func:`euler_zxy`."""
    def axis(angle, i):
        half = 0.5 * angle
        v = [0.0, 0.0, 0.0]
        v[i] = jnp.sin(half)
        return jnp.array([jnp.cos(half), *v])

    return _multiply(_multiply(axis(yaw, 2), axis(roll, 0)), axis(pitch, 1))


def _multiply(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return jnp.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                      w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                      w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                      w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def body_derivative(model: BodyModel, s: BodyState, force, torque) -> BodyState:
    """Newton-Euler in the body frame with wing force/torque (body frame) added.

    Eq 32: m (v' + omega x v) = F - m G - b_v |v| v, G = gravity (0, 0, g) seen in the body frame.
    Eq 33: J omega' + omega x J omega = tau - b_omega omega.
    """
    rot = rotation_matrix(s.attitude)
    gravity_body = rot.T @ jnp.array([0.0, 0.0, model.g])
    drag = -model.b_v * jnp.linalg.norm(s.velocity) * s.velocity
    v_dot = (force + drag) / model.mass - gravity_body - jnp.cross(s.rates, s.velocity)
    j_omega = model.inertia * s.rates
    omega_dot = (torque - jnp.cross(s.rates, j_omega) - model.b_omega * s.rates) / model.inertia
    q_dot = 0.5 * _multiply(s.attitude, jnp.concatenate([jnp.zeros(1), s.rates]))
    return BodyState(rot @ s.velocity, v_dot, q_dot, omega_dot)
