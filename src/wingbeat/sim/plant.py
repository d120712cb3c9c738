"""The open plant: the vehicle, its sensors and its actuator limits, driven by any controller.

:func:`rollout` is the one simulation loop.  Every control tick (``plant.dt``, 100 Hz in the
paper) it measures the vehicle, asks the controller for a command, *enforces the actuator limits*
on that command, and integrates the vehicle over the tick with the command held
(``vehicle.multirate_step``: wing pitch by RK4 at the short step, the body by RK4 at the long one,
the first-order actuator lags of Fig 12 solved exactly).  The flights of :mod:`wingbeat.sim.scenarios`,
the studies, the Gymnasium environments and the gradients all run on it.

A controller is any pytree with two methods (docs/api.md, "Controllers"):

- ``init(trim: Command, start) -> state``: the controller's state after hovering at ``start``
  (world position [m], level, facing +x) holding the hover ``trim``;
- ``step(state, measurement: Measurement, reference: Reference) -> (state, Command)``, called once
  per tick; the command is held until the next tick.

and optionally ``diagnostics(state) -> dict[str, array]``, recorded every tick.  Its fields (gains)
are leaves, so ``jax.grad`` and ``jax.vmap`` reach them through ``rollout``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from ..physics.body import euler_zxy, rotation_matrix
from ..control.protocol import Measurement, Reference
from ..errors import InputError
from ..physics.vehicle import Command, VehicleModel, VehicleState, flatten, multirate_step, unflatten
from ..physics.wind import WindField, gust, turbulence

CRASH_NONE, CRASH_TILT, CRASH_DIVERGED = 0, 1, 2

# rollout scans chunks of this many ticks, each chunk a scan of ticks.  XLA:CPU runs a loop body
# whose buffers are all small (its threshold: 512 bytes; here a chunk's records, 8 ticks of up to 8
# float64 per field) as a plain sequence of kernels, and any other across its thread pool, which for
# a flight's many tiny kernels costs more than it gains.  Measured on 2 cores, 30 interleaved runs:
# a 6 s flight's median 76 -> 57 ms, every number the same.  (A long sensor latency's history or wider
# records go over the threshold: such flights run as fast as before, no faster.)
TICKS_PER_CHUNK = 8


class Limits(NamedTuple):
    """What the actuators can do; the plant clips every command into these (Sections 6.1-6.3)."""

    k_min: float     # joint stiffness [N m/rad]
    k_max: float
    psi0_max: float  # |set point| [rad]
    beta_max: float  # |stroke bias| [rad]
    amplitude_min: float = 0.0        # split-cycle stroke amplitude [rad]
    amplitude_max: float = math.pi / 2
    split_min: float = 0.2            # split cycle [1]
    split_max: float = 0.8


class Inputs(NamedTuple):
    """Per control tick (leading axis): what the controller is asked and the noise it sees."""

    target: jnp.ndarray     # (n, 3) [m]
    pitch_ref: jnp.ndarray  # (n,) [rad]
    noise: jnp.ndarray      # (n, 6): position [m], then (roll, pitch, yaw) [rad]


class Impulse(NamedTuple):
    """An external force and torque (body frame) held from ``start`` for ``duration`` (Section 7.5)."""

    start: jnp.ndarray
    duration: jnp.ndarray
    force: jnp.ndarray   # (3,) [N]
    torque: jnp.ndarray  # (3,) [N m]


def no_impulse() -> Impulse:
    """No push, as arrays of JAX's current float (float32 in a float32 flight: sim/precision.py)."""
    return Impulse(jnp.zeros(()), jnp.zeros(()), jnp.zeros(3), jnp.zeros(3))


# float64 (numpy: importing the package starts no JAX backend, so XLA's flags can still be set after it);
# a flight given no impulse (None) makes its own, in its precision
NO_IMPULSE = Impulse(np.zeros(()), np.zeros(()), np.zeros(3), np.zeros(3))


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Plant:
    """The vehicle's parameters (a pytree: differentiable), its limits and its integrator steps."""

    vehicle: VehicleModel
    limits: Limits
    dt: float               # control period [s]
    crash_cos_tilt: float   # cos of the tilt beyond which a flight has crashed
    steps_per_tick: int = dataclasses.field(metadata={"static": True})  # body steps per control tick
    substeps: int = dataclasses.field(metadata={"static": True})        # wing steps per body step
    # sensors (docs/conventions.md, "Moving air"): the controller sees the state (latency_ticks +
    # latency_fraction) ticks old, sampled every hold_ticks ticks and held in between
    latency_ticks: int = dataclasses.field(default=0, metadata={"static": True})
    hold_ticks: int = dataclasses.field(default=1, metadata={"static": True})
    latency_fraction: float = dataclasses.field(default=0.0, metadata={"static": True})
    # the body's vectors and both wings' pitch integrated as arrays (vehicle.multirate_step): a single
    # flight runs about 1.8 times faster, a vmapped batch slower; the same to rounding (a vehicle whose
    # roll grows from round-off, like wingbeat-physical's, then crashes at other times)
    paired_wings: bool = dataclasses.field(default=False, metadata={"static": True})
    # the wing substeps unrolled in the compiled program rather than a lax.scan: it compiles 1.5-2 times
    # longer and, since the scan keeps only what it must (vehicle.multirate_step), runs slower on 2 cores
    # (one 6 s flight 60 ms against 42 ms scanned, body-relative wings 139 against 79 ms; 1024 envs 36k
    # against 53k steps/s), except for small batches of the paper's wings (64 envs: 27k against 23k)
    unrolled_substeps: bool = dataclasses.field(default=False, metadata={"static": True})

    def with_sensors(self, latency_s: float = 0.0, sample_rate_hz: float | None = None) -> Plant:
        """This plant with a measurement latency [s] (0 to 1) and a sensor sample rate (None: every tick)."""
        from .scenario_config import sensor_ticks

        whole, fraction, hold = sensor_ticks(latency_s, sample_rate_hz, self.dt)
        return dataclasses.replace(self, latency_ticks=whole, hold_ticks=hold, latency_fraction=fraction)

    @property
    def has_sensor_state(self) -> bool:
        return self.latency_ticks > 0 or self.latency_fraction != 0.0 or self.hold_ticks > 1


class SensorState(NamedTuple):
    """What delayed and held measurements need: the last true readings and the held one."""

    history: jnp.ndarray  # (latency_ticks + 2, 6): true (position, angles) at this tick, the one before, ...
    held: jnp.ndarray     # (6,) the reading the controller is shown between samples


class FlightState(NamedTuple):
    """Everything a flight carries from one tick to the next."""

    vehicle: VehicleState
    controller: Any
    crash: jnp.ndarray  # CRASH_* code, sticky
    sensor: SensorState | None = None  # set by rollout when the plant's sensors delay or hold


class Record(NamedTuple):
    """One sample per control tick, taken when the command is issued (leading axis: ticks)."""

    position: jnp.ndarray   # world [m]
    velocity: jnp.ndarray   # world [m/s]
    angles: jnp.ndarray     # roll, pitch, yaw [rad]
    rates: jnp.ndarray      # body frame [rad/s]
    beta: jnp.ndarray       # as applied (after the actuator lag) [rad]
    k_rot: jnp.ndarray      # (2,) as applied [N m/rad]
    psi_0: jnp.ndarray      # (2,) as applied [rad]
    command_k_rot: jnp.ndarray  # as commanded, after the plant's limits
    command_psi_0: jnp.ndarray
    command_beta: jnp.ndarray
    measured_position: jnp.ndarray
    measured_angles: jnp.ndarray
    wind: jnp.ndarray       # world frame, at the CoM [m/s]
    crash: jnp.ndarray      # CRASH_* code, sticky
    diagnostics: dict       # the controller's ``diagnostics(state)``, if it has one
    psi: jnp.ndarray | None = None        # (2,) wing pitch [rad] and its rate [rad/s]: what stroke power
    psi_dot: jnp.ndarray | None = None    # needs (wingbeat.analysis.power)
    amplitude: jnp.ndarray | None = None  # (2,) split-cycle stroke amplitude and split as applied (None:
    split: jnp.ndarray | None = None      # the shared sinusoid), and as commanded
    command_amplitude: jnp.ndarray | None = None
    command_split: jnp.ndarray | None = None

    def at(self, i) -> Record:
        """One flight of a batched record (or one tick of a single one)."""
        return jax.tree_util.tree_map(lambda a: a[i], self)

    def numpy(self) -> Record:
        import numpy as np

        return jax.tree_util.tree_map(np.asarray, self)


def clip_command(limits: Limits, cmd: Command) -> Command:
    """The actuator limits: k_rot in [k_min, k_max], |psi_0| <= psi0_max, |beta| <= beta_max, and a
    stroke shape's amplitude and split within theirs."""
    shaped = cmd.amplitude is not None
    return Command(jnp.clip(cmd.k_rot, limits.k_min, limits.k_max),
                   jnp.clip(cmd.psi_0, -limits.psi0_max, limits.psi0_max),
                   jnp.clip(cmd.beta, -limits.beta_max, limits.beta_max),
                   jnp.clip(cmd.amplitude, limits.amplitude_min, limits.amplitude_max) if shaped else None,
                   jnp.clip(cmd.split, limits.split_min, limits.split_max) if shaped else None)


def _controller_step(controller, state, m: Measurement, ref: Reference) -> tuple[Any, Command]:
    """``controller.step``, its output checked: mistakes in a plug-in become one InputError."""
    try:
        out = controller.step(state, m, ref)
    except jax.errors.JAXTypeError as exc:  # a Python if/float()/int() on a traced value, most often
        raise InputError(f"controller: step must be written in jax.numpy, with no Python branching on "
                         f"measured values (use jnp.where); JAX says: {type(exc).__name__}") from None
    new, cmd = _checked_command(out)
    if jax.tree_util.tree_structure(new) != jax.tree_util.tree_structure(state):
        raise InputError("controller: step must return its state with the same structure as init made it "
                         f"(init: {jax.tree_util.tree_structure(state)}, step: {jax.tree_util.tree_structure(new)})")
    shapes = [(jnp.shape(a), jnp.shape(b)) for a, b in zip(jax.tree_util.tree_leaves(new), jax.tree_util.tree_leaves(state))]
    if any(a != b for a, b in shapes):
        raise InputError(f"controller: step changed the shape of its state (init, step: {[(b, a) for a, b in shapes if a != b][0]})")
    # the same dtypes as the state came in with, so that the scan's carry keeps its type
    new = jax.tree_util.tree_map(lambda a, b: jnp.asarray(a, jnp.result_type(b)), new, state)
    return new, cmd


def _checked_command(out) -> tuple[Any, Command]:
    """A controller's step output as (state, Command), or one InputError saying what is wrong."""
    if not (isinstance(out, tuple) and len(out) == 2):
        raise InputError("controller: step must return (state, command), "
                         f"got {type(out).__name__} of length {len(out) if isinstance(out, tuple) else '?'}")
    state, cmd = out
    try:
        k_rot, psi_0, beta, *shape = cmd
        amplitude, split = shape if shape else (None, None)
    except (TypeError, ValueError):
        raise InputError("controller: the command must be Command(k_rot, psi_0, beta[, amplitude, split])") from None
    shapes = tuple(jnp.shape(x) for x in (k_rot, psi_0, beta))
    if shapes != ((2,), (2,), ()):
        raise InputError(f"controller: the command needs k_rot (2,), psi_0 (2,) and beta () "
                         f"(left, right wing; rad), got shapes {shapes}")
    if (amplitude is None) != (split is None) or (amplitude is not None and (jnp.shape(amplitude), jnp.shape(split)) != ((2,), (2,))):
        raise InputError("controller: a stroke command needs both amplitude (2,) [rad] and split (2,) (left, right wing)")
    as_float = lambda x: None if x is None else jnp.asarray(x, float)  # noqa: E731
    return state, Command(*map(as_float, (k_rot, psi_0, beta, amplitude, split)))


def truth(state: VehicleState):
    """The true reading (6,): world position [m] and ZXY angles [rad]."""
    return jnp.concatenate([state.body.position, jnp.stack(euler_zxy(state.body.attitude))])


def measure(state: VehicleState, noise, time) -> Measurement:
    """What an ideal sensor shows the controller: position and ZXY angles, each with its noise sample added."""
    reading = truth(state) + noise
    return Measurement(reading[:3], reading[3:], time)


def sensor_start(plant: Plant, state: VehicleState) -> SensorState:
    """Sensors that have seen the vehicle as it is since forever (a flight starts in steady hover)."""
    now = truth(state)
    return SensorState(jnp.tile(now, (plant.latency_ticks + 2, 1)), now)


def sense(plant: Plant, sensor: SensorState, state: VehicleState, noise, index) -> tuple[SensorState, Measurement]:
    """Latency, sample and hold: the reading (latency_ticks + latency_fraction) ticks old, linear
    between ticks, with this tick's noise (and bias) added, taken every hold_ticks ticks and held."""
    history = jnp.concatenate([truth(state)[None], sensor.history[:-1]])
    m, f = plant.latency_ticks, plant.latency_fraction
    delayed = history[m] if f == 0.0 else (1.0 - f) * history[m] + f * history[m + 1]
    sample = jnp.mod(index, plant.hold_ticks) == 0
    held = jnp.where(sample, delayed + noise, sensor.held)
    return SensorState(history, held), Measurement(held[:3], held[3:], index * plant.dt)


def _crash_code(plant: Plant, state: VehicleState):
    finite = jnp.all(jnp.stack([jnp.all(jnp.isfinite(leaf)) for leaf in jax.tree_util.tree_leaves(state)]))
    up = rotation_matrix(state.body.attitude)[2, 2]  # cos of the tilt of the body z axis
    return jnp.where(~finite, CRASH_DIVERGED, jnp.where(up < plant.crash_cos_tilt, CRASH_TILT, CRASH_NONE))


def tick_wind(wind: WindField, t0, dt, position):
    """The wind field over one tick, as ``field(t, position)`` for the integrator.

    Steady wind and gust exactly; the turbulence at the tick's start position (the vehicle moves
    centimetres in a tick, the turbulence's scale is metres) and linear in time between the tick's
    ends, as its series is between samples: two lookups per tick rather than three per body step."""
    start, end = turbulence(wind, t0, position), turbulence(wind, t0 + dt, position)

    def field(t, _position):
        w = wind.steady + gust(wind, t) + start + (t - t0) / dt * (end - start)
        return (w[0], w[1], w[2])

    return field


def tick(plant: Plant, controller, flight: FlightState, index, target, pitch_ref, noise,
         impulse: Impulse | None = None, checkpoint: bool = False, wind: WindField | None = None
         ) -> tuple[FlightState, Record]:
    """One control tick: measure, command, clip, integrate.  After a crash the state is frozen.

    ``checkpoint`` keeps only each body step's state for reverse mode (see :func:`rollout`);
    ``wind`` is a world-frame wind field (:mod:`wingbeat.physics.wind`), None for still air."""
    impulse = no_impulse() if impulse is None else impulse
    h = plant.dt / plant.steps_per_tick
    state, crash = flight.vehicle, flight.crash
    sensor = flight.sensor
    if sensor is None:
        m = measure(state, noise, index * plant.dt)
    else:
        sensor, m = sense(plant, sensor, state, noise, index)
    ctrl, cmd = _controller_step(controller, flight.controller, m, Reference(target, pitch_ref))
    if cmd.amplitude is not None and state.amplitude is None:
        raise InputError("controller: it commands the stroke shape (amplitude, split), but the vehicle has the shared "
                         "sinusoid: start it from a split-cycle trim (wingbeat.flight_setup(params, 'split-cycle'))")
    cmd = clip_command(plant.limits, cmd)
    t = index * plant.dt + jnp.arange(plant.steps_per_tick) * h
    overlap = jnp.clip(jnp.minimum(t + h, impulse.start + impulse.duration)
                       - jnp.maximum(t, impulse.start), 0.0, h) / h  # exact impulse per step

    field = None if wind is None else tick_wind(wind, index * plant.dt, plant.dt, state.body.position)

    def substep(st, xs):
        ti, push = xs
        return multirate_step(plant.vehicle, ti, st, h, plant.substeps, cmd, tuple(push * impulse.force),
                              tuple(push * impulse.torque), scan_substeps=checkpoint or not plant.unrolled_substeps, wind=field,
                              paired=plant.paired_wings), None

    new, _ = lax.scan(jax.checkpoint(substep) if checkpoint else substep, flatten(state, plant.paired_wings),
                      (t, overlap))
    new = unflatten(new)
    b = state.body
    diagnostics = controller.diagnostics(ctrl) if hasattr(controller, "diagnostics") else {}
    rec = Record(b.position, rotation_matrix(b.attitude) @ b.velocity, jnp.stack(euler_zxy(b.attitude)), b.rates,
                 state.beta, state.k_rot, state.psi_0, cmd.k_rot, cmd.psi_0, cmd.beta, m.position, m.angles,
                 jnp.zeros(3) if field is None else jnp.stack(field(t[0], tuple(b.position))), crash, diagnostics,
                 state.psi, state.psi_dot, state.amplitude, state.split, cmd.amplitude, cmd.split)
    crash = jnp.where(crash == CRASH_NONE, _crash_code(plant, new), crash)
    new = jax.tree_util.tree_map(lambda a, b_: jnp.where(crash == CRASH_NONE, a, b_), new, state)
    return FlightState(new, ctrl, crash, sensor), rec


def flight_state(controller, vehicle: VehicleState, trim: Command, position) -> FlightState:
    """A flight hovering at ``position``: the vehicle state and the controller's own initial state."""
    return FlightState(vehicle, controller.init(trim, jnp.asarray(position, float)), jnp.asarray(CRASH_NONE))


def rollout(plant: Plant, controller, initial: FlightState, inputs: Inputs,
            impulse: Impulse | None = None, checkpoint: bool = False, wind: WindField | None = None) -> Record:
    """Fly ``len(inputs.pitch_ref)`` control ticks from ``initial``; one Record per tick.

    The ticks run in chunks of ``TICKS_PER_CHUNK``: up to 7 more are flown, on the last inputs, and
    their records dropped.  They change no record, but the controller's ``step`` runs on them, and
    a gradient through a flight that diverges within them is not finite.

    ``wind`` is a world-frame wind field (:func:`wingbeat.physics.wind.wind_field`), None for still air; a
    plant with sensor latency or sample-and-hold (:meth:`Plant.with_sensors`) delays what the
    controller sees, starting from sensors that saw the initial state for ever.

    A pure function of arrays: ``jax.jit``, ``jax.vmap`` and ``jax.grad`` apply (with respect to the
    plant's vehicle parameters, the controller's fields, the initial state and the inputs).
    ``checkpoint`` is for reverse mode: the wing substeps run in a scan (even with ``unrolled_substeps``), and only
    the state at each body step is stored, the stages being recomputed in the backward pass.  Without
    it every intermediate of the unrolled substeps becomes a stored residual, which XLA compiles very
    slowly (minutes even for a 0.5 s flight).  The numbers agree with the unrolled ones to rounding.
    """
    n = inputs.pitch_ref.shape[0]
    padded = -(-n // TICKS_PER_CHUNK) * TICKS_PER_CHUNK  # the last chunk's extra ticks are flown, their records dropped
    inputs = Inputs(*(jnp.concatenate([a, jnp.repeat(a[-1:], padded - n, axis=0)]) for a in inputs))
    _, records = advance(plant, controller, with_sensors(plant, initial), 0.0, inputs, impulse, checkpoint, wind)
    return jax.tree_util.tree_map(lambda a: a[:n], records)


def with_sensors(plant: Plant, flight: FlightState) -> FlightState:
    """``flight`` with the sensor state its plant needs (sensors that saw its vehicle for ever), if it has none."""
    if plant.has_sensor_state and flight.sensor is None:
        return flight._replace(sensor=sensor_start(plant, flight.vehicle))
    return flight


def advance(plant: Plant, controller, flight: FlightState, first_tick, inputs: Inputs, impulse: Impulse | None = None,
            checkpoint: bool = False, wind: WindField | None = None) -> tuple[FlightState, Record]:
    """Fly on from ``flight`` at control tick ``first_tick`` (its time ``first_tick * plant.dt``) for
    ``len(inputs.pitch_ref)`` ticks, a multiple of ``TICKS_PER_CHUNK``: the state after them and one
    Record per tick.  A flight flown in pieces, each starting where the last ended, is the same flight
    as :func:`rollout`'s: a compiled piece serves every flight length (:func:`wingbeat.sim.scenarios.fly`).
    ``flight`` must carry its sensor state if the plant has one (:func:`with_sensors`)."""
    n = inputs.pitch_ref.shape[0]
    if n % TICKS_PER_CHUNK:
        raise InputError(f"inputs: advance flies whole chunks of {TICKS_PER_CHUNK} ticks, got {n}")
    if plant.has_sensor_state and flight.sensor is None:
        raise InputError("flight: this plant's sensors delay or hold; start the flight with with_sensors(plant, flight)")

    def body(state, xs):
        return tick(plant, controller, state, *xs, impulse, checkpoint, wind)

    index = first_tick + jnp.arange(n, dtype=float)  # whole numbers: the same times as one long flight's
    xs = jax.tree_util.tree_map(lambda a: a.reshape(n // TICKS_PER_CHUNK, TICKS_PER_CHUNK, *a.shape[1:]),
                                (index, inputs.target, inputs.pitch_ref, inputs.noise))
    final, records = lax.scan(lambda state, x: lax.scan(body, state, x), flight, xs)
    return final, jax.tree_util.tree_map(lambda a: a.reshape(n, *a.shape[2:]), records)


__all__ = ["Measurement", "Reference", "Limits", "Inputs", "Impulse", "NO_IMPULSE", "Plant", "FlightState",
           "Record", "SensorState", "clip_command", "measure", "sense", "tick", "flight_state", "rollout", "advance",
           "with_sensors", "CRASH_NONE", "CRASH_TILT",
           "CRASH_DIVERGED"]
