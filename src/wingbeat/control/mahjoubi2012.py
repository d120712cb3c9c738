"""The tunable-impedance flight controller (Section 6, Eqs 37-38, Table 3), discrete at 100 Hz.

Three sub-controllers share what the controller measures (position and ZXY angles, noisy when
asked) and turn it into actuator commands:

- pitch (Section 6.1): PI on the body pitch, output the stroke bias beta of Eq 37, saturated;
- lift (Section 6.2): a hybrid controller on altitude, output both wings' stiffness k_rot;
- thrust (Section 6.3): steering with opposite-sign set points, to face the target, while its
  bearing is between 2 and 178 deg off the nose, then a hybrid controller along the body axis with
  same-sign set points (a target dead astern is reached backwards); the set point of the side
  rolled down is attenuated by gamma (Eq 38).

A hybrid controller tracks a reference speed V (reduced linearly within ``slow_radius``) with a P
law, and switches to PID position control once the error and speed are small; it returns to
speed control when the error grows past ``release_error``.  Speeds are measured as the change of
the measured position over the last stroke cycle, which removes the wing-beat ripple.  Every
angle here is in radians, and the sign conventions are those of docs/conventions.md ("Flight").
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..params import Params
from ..physics.vehicle import Command
from .protocol import Measurement, Reference, samples_per_cycle, stroke_average


class ControllerModel(NamedTuple):
    dt: float
    pitch_Kp: float
    pitch_Ki: float
    beta_max: float
    V_V: float
    vz_Kp: float
    z_Kp: float
    z_Ki: float
    z_Kd: float
    k_unit: float
    k_nominal: float
    k_min: float
    k_max: float
    V_H: float
    steer_Kp: float    # set point per deviation angle [1]
    steer_min: float
    steer_release: float
    vh_Kp: float
    h_Kp: float
    h_Ki: float
    h_Kd: float
    psi0_unit: float
    psi0_max: float
    eta: float
    roll_filter: float
    slow_radius: float
    hold_error: float
    hold_speed: float
    release_error: float
    steer_radius: float


def controller_model(params: Params) -> ControllerModel:
    """The controller's constants in SI and radians: each field from the parameter of that name,
    or from ``<name>_deg`` converted."""
    c = params.controller
    values = {"dt": 1.0 / c.rate_hz, "roll_filter": c.roll_filter_s}
    for name in ControllerModel._fields:
        if name not in values:
            values[name] = math.radians(getattr(c, f"{name}_deg")) if hasattr(c, f"{name}_deg") else getattr(c, name)
    return ControllerModel(**values)


class ControllerState(NamedTuple):
    pitch_integral: jnp.ndarray  # int (pitch_ref - pitch) dt [rad s]
    z_hold: jnp.ndarray          # vertical controller in position mode
    z_integral: jnp.ndarray      # int (Z_ref - Z) dt [m s]
    h_hold: jnp.ndarray          # horizontal controller in position mode
    h_integral: jnp.ndarray      # int (along-axis error) dt [m s]
    steering: jnp.ndarray        # thrust controller steering
    roll: jnp.ndarray            # roll low-passed for Eq 38 [rad]
    past: jnp.ndarray            # the last stroke cycle's measurements (position, angles), oldest first, (n, 6)


class Diagnostics(NamedTuple):
    velocity: jnp.ndarray   # speed estimate [m/s], world
    deviation: jnp.ndarray  # bearing of the target from the body axis, (-180, 180] deg [rad]
    steering: jnp.ndarray   # thrust controller steering (opposite-sign set points)
    z_hold: jnp.ndarray
    h_hold: jnp.ndarray
    gamma: jnp.ndarray      # Eq 38


def initial_state(model: ControllerModel, position, beta_trim, k_trim, psi0_trim, samples: int) -> ControllerState:
    """A controller that has been hovering at ``position``: its integrators hold the hover trim."""
    def held(value, gain):
        safe = jnp.where(gain > 0, gain, 1.0)  # traceable: gains may be differentiated
        return jnp.where(gain > 0, value / safe, 0.0).astype(float)

    position = jnp.asarray(position, float)
    return ControllerState(held(-beta_trim, model.pitch_Ki), jnp.asarray(True),
                           held(model.k_nominal - k_trim, model.k_unit * model.z_Ki), jnp.asarray(True),
                           held(-psi0_trim, model.psi0_unit * model.h_Ki), jnp.asarray(False), jnp.zeros(()),
                           jnp.tile(jnp.concatenate([position, jnp.zeros(3)]), (samples, 1)))


def hybrid(model: ControllerModel, error, speed, hold, integral, V, Kv, Kp, Ki, Kd):
    """One axis of the hybrid lift/thrust controller (Sections 6.2-6.3): new (hold, integral, output)."""
    hold = jnp.where(hold, jnp.abs(error) <= model.release_error,
                     (jnp.abs(error) < model.hold_error) & (jnp.abs(speed) < model.hold_speed))
    integral = jnp.where(hold, integral + error * model.dt, integral)
    v_ref = V * jnp.clip(error / model.slow_radius, -1.0, 1.0)
    output = jnp.where(hold, Kp * error - Kd * speed, Kv * (v_ref - speed)) + Ki * integral
    return hold, integral, output


def pitch_control(model: ControllerModel, integral, pitch, pitch_ref):
    """PI on pitch; beta > 0 moves the stroke forwards and pitches the nose up (Section 6.1)."""
    error = pitch_ref - pitch
    integral = integral + error * model.dt
    beta = jnp.clip(-(model.pitch_Kp * error + model.pitch_Ki * integral), -model.beta_max, model.beta_max)
    return integral, beta


def roll_attenuation(model: ControllerModel, roll):
    """gamma = max(0, 1 - eta |roll|) (Eq 38), applied to the set point of the lower side."""
    gamma = jnp.maximum(0.0, 1.0 - model.eta * jnp.abs(roll))
    left_down = roll < 0  # roll > 0 lifts the left (+y) side
    return gamma, jnp.stack([jnp.where(left_down, gamma, 1.0), jnp.where(left_down, 1.0, gamma)])


def step(model: ControllerModel, s: ControllerState, m: Measurement, ref: Reference):
    """One 100 Hz control update: new state, the actuator command and diagnostics.

    The controller acts on stroke-cycle means of what it measures: sampled at four fixed phases of
    every stroke, the raw 25 Hz shaking of the body would otherwise come back as a stroke-synchronous
    command and change the forces.
    """
    past, mean = stroke_average(s.past, m)
    velocity = (m.position - s.past[0, :3]) / (s.past.shape[0] * model.dt)  # change of the mean per tick
    position, (roll, pitch, yaw) = mean[:3], mean[3:]
    roll = s.roll + model.dt / (model.roll_filter + model.dt) * (roll - s.roll)  # for Eq 38 only

    z_hold, z_integral, u_z = hybrid(model, ref.target[2] - position[2], velocity[2], s.z_hold,
                                     s.z_integral, model.V_V, model.vz_Kp, model.z_Kp, model.z_Ki, model.z_Kd)
    k_rot = jnp.clip(model.k_nominal - model.k_unit * u_z, model.k_min, model.k_max)

    error = ref.target[:2] - position[:2]
    deviation = jnp.angle(jnp.exp(1j * (jnp.arctan2(error[1], error[0]) - yaw)))  # (-pi, pi]
    far = jnp.hypot(error[0], error[1]) > model.steer_radius
    # turn to face the target, unless it lies within steer_min of dead astern: then fly backwards
    astern = jnp.abs(deviation) >= jnp.pi - model.steer_min
    steering = far & ~astern & (jnp.abs(deviation) > jnp.where(s.steering, model.steer_release, model.steer_min))
    axis = jnp.stack([jnp.cos(yaw), jnp.sin(yaw)])
    h_hold, h_integral, u_h = hybrid(model, error @ axis, velocity[:2] @ axis, s.h_hold, s.h_integral,
                                     model.V_H, model.vh_Kp, model.h_Kp, model.h_Ki, model.h_Kd)
    h_hold = jnp.where(steering, s.h_hold, h_hold)
    h_integral = jnp.where(steering, s.h_integral, h_integral)
    # psi_0 < 0 thrusts forwards (Fig 10b), and the right wing pushing harder than the left yaws
    # the vehicle to the left: a target to the left (deviation > 0) needs psi_0 = (+d, -d).
    steer = jnp.clip(model.steer_Kp * deviation, -model.psi0_max, model.psi0_max)
    psi_0 = jnp.where(steering, jnp.stack([steer, -steer]),
                      jnp.clip(-model.psi0_unit * u_h, -model.psi0_max, model.psi0_max) * jnp.ones(2))
    pitch_integral, beta = pitch_control(model, s.pitch_integral, pitch, ref.pitch)
    gamma, attenuation = roll_attenuation(model, roll)
    psi_0 = psi_0 * attenuation

    state = ControllerState(pitch_integral, z_hold, z_integral, h_hold, h_integral, steering, roll, past)
    command = Command(k_rot * jnp.ones(2), psi_0, beta)
    return state, command, Diagnostics(velocity, deviation, steering, z_hold, h_hold, gamma)


# --------------------------------------------------------------------------- the plug-in


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Mahjoubi2012:
    """The paper's controller (Section 6) as a plug-in: ``init``/``step`` over :func:`step`.

    ``model`` holds every gain and constant (a pytree of floats, so gains can be differentiated
    and vmapped); ``window`` is the number of control samples the measurements are averaged over.
    """

    model: ControllerModel
    window: int = dataclasses.field(metadata={"static": True})

    name = "mahjoubi2012"
    DIAGNOSTICS = {  # name: (units, long name), as written to trajectory.nc
        "estimated_velocity": ("m/s", "controller's speed estimate"),
        "deviation_deg": ("deg", "target bearing from the body axis, as measured"),
        "steering": ("1", "thrust controller steering"),
        "vertical_hold": ("1", "lift controller in position mode"),
        "horizontal_hold": ("1", "horizontal controller in position mode"),
        "gamma": ("1", "roll attenuation factor (Eq 38)"),
    }

    def init(self, trim: Command, start):
        """Hovering at ``start`` with the integrators holding the trim (both wings alike)."""
        core = initial_state(self.model, start, trim.beta, trim.k_rot[0], trim.psi_0[0], self.window)
        zero = jnp.zeros(())
        return core, Diagnostics(jnp.zeros(3), zero, core.steering, core.z_hold, core.h_hold, jnp.ones(()))

    def step(self, state, measurement: Measurement, reference: Reference):
        core, _ = state
        core, command, diag = step(self.model, core, measurement, reference)
        return (core, diag), command

    def diagnostics(self, state) -> dict:
        _, d = state
        return {"estimated_velocity": d.velocity, "deviation_deg": jnp.degrees(d.deviation), "steering": d.steering,
                "vertical_hold": d.z_hold, "horizontal_hold": d.h_hold, "gamma": d.gamma}


def mahjoubi2012(params: Params) -> Mahjoubi2012:
    """The paper's controller with the gains and constants of ``params.controller``."""
    return Mahjoubi2012(controller_model(params), samples_per_cycle(params) * params.controller.average_cycles)
