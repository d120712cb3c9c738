"""Rigid-body dynamics of the two-winged vehicle (Section 5, Eqs 32-33 and 36).

State: world position p, body-frame velocity v, attitude quaternion q (body -> world, scalar
first) and body-frame rates omega.  World frame: z up.  Attitude is reported as Tait-Bryan ZXY
angles, R = Rz(yaw) Rx(roll) Ry(pitch) (docs/conventions.md).  The wings' forces and moments
enter as body-frame vectors; their geometry (Eqs 34-35) is the flight model's business.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from ..params import Params


class BodyState(NamedTuple):
    position: jnp.ndarray  # world frame [m]
    velocity: jnp.ndarray  # body frame [m/s]
    attitude: jnp.ndarray  # unit quaternion (w, x, y, z), body -> world
    rates: jnp.ndarray     # body frame [rad/s]


class BodyModel(NamedTuple):
    mass: float
    inertia: tuple  # diagonal of J_body (Eq 36) [kg m^2]
    b_omega: float
    b_v: float
    g: float


def body_model(params: Params) -> BodyModel:
    b = params.body
    return BodyModel(b.m_body, b.inertia_diagonal, b.b_omega, b.b_v, params.environment.g)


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


def world_to_body(q, w):
    """R^T w: a world-frame vector (tuple) seen in the body frame of the unit quaternion q."""
    qw, x, y, z = q
    return ((1 - 2 * (y * y + z * z)) * w[0] + 2 * (x * y + qw * z) * w[1] + 2 * (x * z - qw * y) * w[2],
            2 * (x * y - qw * z) * w[0] + (1 - 2 * (x * x + z * z)) * w[1] + 2 * (y * z + qw * x) * w[2],
            2 * (x * z + qw * y) * w[0] + 2 * (y * z - qw * x) * w[1] + (1 - 2 * (x * x + y * y)) * w[2])


def newton_euler(model: BodyModel, v, q, om, force, torque, wind=None):
    """Eqs 32-33 component by component: (p', v', q', omega') as tuples, from tuples of scalars.

    Eq 32: m (v' + omega x v) = F - m G - b_v |v_a| v_a, G = gravity (0, 0, g) seen in the body frame
    and v_a = v - w the velocity through the air (``wind`` w, body frame; still air when None).
    Eq 33: J omega' + omega x J omega = tau - b_omega omega (J diagonal, Eq 36).
    Written out so that a batch of flights runs as a few fused elementwise loops.
    """
    w, x, y, z = q
    vx, vy, vz = v
    p, r_, s_ = om
    jx, jy, jz = model.inertia
    gx, gy, gz = model.g * 2 * (x * z - w * y), model.g * 2 * (y * z + w * x), model.g * (1 - 2 * (x * x + y * y))
    ax, ay, az = v if wind is None else (vx - wind[0], vy - wind[1], vz - wind[2])
    speed2 = ax * ax + ay * ay + az * az  # |v_a| below, with derivative 0 (not sqrt's NaN) at rest: the trim's jacfwd
    drag = model.b_v * jnp.where(speed2 > 0, jnp.sqrt(jnp.where(speed2 > 0, speed2, 1.0)), 0.0) / model.mass
    v_dot = (force[0] / model.mass - drag * ax - gx - (r_ * vz - s_ * vy),
             force[1] / model.mass - drag * ay - gy - (s_ * vx - p * vz),
             force[2] / model.mass - drag * az - gz - (p * vy - r_ * vx))
    om_dot = ((torque[0] - (jz - jy) * r_ * s_ - model.b_omega * p) / jx,
              (torque[1] - (jx - jz) * s_ * p - model.b_omega * r_) / jy,
              (torque[2] - (jy - jx) * p * r_ - model.b_omega * s_) / jz)
    q_dot = (0.5 * (-x * p - y * r_ - z * s_), 0.5 * (w * p + y * s_ - z * r_),
             0.5 * (w * r_ - x * s_ + z * p), 0.5 * (w * s_ + x * r_ - y * p))
    p_dot = ((1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - w * z) * vy + 2 * (x * z + w * y) * vz,
             2 * (x * y + w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - w * x) * vz,
             2 * (x * z - w * y) * vx + 2 * (y * z + w * x) * vy + (1 - 2 * (x * x + y * y)) * vz)
    return p_dot, v_dot, q_dot, om_dot


def body_derivative(model: BodyModel, s: BodyState, force, torque) -> BodyState:
    """:func:`newton_euler` on array-valued states: d/dt of a BodyState under body-frame force and torque."""
    out = newton_euler(model, tuple(s.velocity), tuple(s.attitude), tuple(s.rates), tuple(force), tuple(torque))
    return BodyState(*(jnp.stack(part) for part in out))
