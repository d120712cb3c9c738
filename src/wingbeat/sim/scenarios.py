"""The flight experiments of Section 7 as data: scenarios, their inputs, summaries and datasets.

A scenario fixes what happens when (targets, pitch references, an impulse) and what the
controller's sensors add (white noise with a seed).  ``fly`` runs one; ``fly_batch`` runs many
that differ only in noise seed, noise levels or impulse, batched with vmap.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from .. import __version__, cache
from ..control.mahjoubi2012 import Mahjoubi2012
from ..errors import InputError
from ..params import Params
from ..physics.wind import low_altitude, wind_field
from .devices import batch_sharding
from .plant import CRASH_TILT, Impulse, Inputs, Record, advance, flight_state, rollout, with_sensors
from .precision import precision_scope, to_precision
from .scenario_config import SCENARIOS, Scenario, make_scenario  # noqa: F401  (re-exported)
from .trim import Setup, hover_command, initial_vehicle, plant, step_sizes

if TYPE_CHECKING:
    import xarray as xr

ARRIVAL_RADIUS = 0.05     # m, arrival_time_s
ALTITUDE_TOLERANCE = 0.01  # m, altitude_settled_s
REORIENT_TOLERANCE = 2.0  # deg, reorient_time_s
SETTLE_AFTER_STEP = 0.3   # s, pitch_rms_error_deg ignores this much after each reference step


def ticks(setup: Setup, scenario: Scenario) -> int:
    """Control ticks recorded: t = 0, dt, ..., duration (the last one ends the flight)."""
    return round(scenario.duration_s / setup.controller.dt) + 1


def times(setup: Setup, scenario: Scenario) -> np.ndarray:
    return np.arange(ticks(setup, scenario)) * setup.controller.dt


def references(setup: Setup, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Target position (n, 3) and pitch reference (n,) at each tick: the start until the event."""
    t = times(setup, scenario)
    target = np.zeros((len(t), 3))
    if scenario.name in ("hover-takeoff", "target-seek"):
        target[t >= scenario.event_time_s - 1e-12] = scenario.target_m
    else:
        target[:] = scenario.target_m
    pitch = np.zeros(len(t))
    for start, value in sorted(scenario.pitch_steps):
        pitch[t >= start - 1e-12] = math.radians(value)
    return target, pitch


def noise(setup: Setup, scenario: Scenario) -> np.ndarray:
    """What the sensors add, (n, 6): position [m] then angles [rad]; white noise (a pure function of
    the seed) plus the constant bias."""
    rng = np.random.default_rng(scenario.seed)
    draw = rng.standard_normal((ticks(setup, scenario), 6))
    bias = np.concatenate([np.asarray(scenario.bias_pos_mm) * 1e-3, np.radians(scenario.bias_ang_deg)])
    return draw * np.array([scenario.noise_pos_mm * 1e-3] * 3 + [math.radians(scenario.noise_ang_deg)] * 3) + bias


def wind(setup: Setup, scenario: Scenario):
    """The scenario's wind field (:mod:`wingbeat.physics.wind`), seeded by its seed; None in still air."""
    if not scenario.has_wind:
        return None

    sigma, scale = scenario.turbulence_m_s, scenario.turbulence_scale_m
    if scenario.turbulence_altitude_m is not None:
        sigma, scale = low_altitude(scenario.turbulence_altitude_m, scenario.turbulence_wind_6m_m_s)
    return wind_field(scenario.wind_m_s, scenario.gust_m_s, scenario.gust_start_s, scenario.gust_length_s,
                      sigma, scale, scenario.turbulence_speed_m_s,
                      duration=scenario.duration_s, dt=setup.controller.dt, seed=scenario.seed,
                      heading_deg=scenario.turbulence_heading_deg, model=scenario.turbulence_model)


def flight_plant(setup: Setup, scenario: Scenario, paired_wings: bool = False):
    """The plant with the scenario's sensor latency and sample rate; ``paired_wings`` for a single
    flight, which then runs about 1.8 times faster (``Plant.paired_wings``)."""
    p = plant(setup).with_sensors(scenario.latency_s, scenario.sensor_rate_hz)
    return dataclasses.replace(p, paired_wings=True) if paired_wings else p


def impulse(scenario: Scenario) -> Impulse:
    on = scenario.has_impulse
    return Impulse(np.asarray(scenario.event_time_s if on else 0.0), np.asarray(scenario.impulse_duration_s if on else 0.0),
                   np.asarray(scenario.impulse_force_N if on else (0.0,) * 3),
                   np.asarray(scenario.impulse_torque_Nm if on else (0.0,) * 3))


def flight_inputs(setup: Setup, scenario: Scenario) -> Inputs:
    target, pitch = references(setup, scenario)
    return Inputs(target, pitch, noise(setup, scenario))


def paper_controller(setup: Setup) -> Mahjoubi2012:
    """The paper's controller with the constants this setup was made with."""
    return Mahjoubi2012(setup.controller, setup.window)


def _fly(plant_, controller, vehicle, trim, inputs, impulse_, wind_=None):
    """A flight from the trimmed hover at the origin: the controller's initial state is compiled in."""
    return rollout(plant_, controller, flight_state(controller, vehicle, trim, jnp.zeros(3)), inputs, impulse_,
                   wind=wind_)


_fly_batch = jax.vmap(_fly, in_axes=(None, None, None, None, 0, 0, 0))
_compiled = {  # (batched, controller is a constant): the compiled flight
    (False, False): jax.jit(_fly), (True, False): jax.jit(_fly_batch),
    (False, True): jax.jit(_fly, static_argnums=1), (True, True): jax.jit(_fly_batch, static_argnums=1)}


def _compiled_flight(controller, batched: bool):
    """A controller that is a pytree of numbers (its gains) is traced: new gains, no new compilation.
    Any other object (a plain class) is compiled in as a constant."""
    return _compiled[(batched, _constant(controller))]


def _constant(controller) -> bool:
    """Whether the controller is compiled in as a constant (a plain object), not traced (a pytree of numbers)."""
    leaves = jax.tree_util.tree_leaves(controller)
    return not all(isinstance(x, (int, float, np.ndarray, np.generic, jax.Array)) for x in leaves)


def _start(setup: Setup):
    return initial_vehicle(setup, (0.0, 0.0, 0.0)), hover_command(setup)


# fly and fly_batch fly SEGMENT_TICKS control ticks per call of one compiled segment (plant.advance), each
# starting where the last ended: one program serves every flight length of a vehicle and controller, and
# the numbers are those of one long rollout.  Up to SEGMENT_TICKS - 1 extra ticks are flown at the end
# and dropped.  Measured on 2 cores: a 3 s flight after a 6 s one compiles nothing (3 s before), a warm
# 6 s flight 42 ms against 37 ms as one program (19 calls); the suite 843 -> 795 s (a same-hour pair).
SEGMENT_TICKS = 32
WIND_ROWS = 512  # a wind series is padded to a multiple of this many samples (held at its end), for the same reason


def _begin(plant_, controller, vehicle, trim):
    """The flight at tick 0: hovering at the origin, its sensors (if any) having seen it there for ever."""
    return with_sensors(plant_, flight_state(controller, vehicle, trim, jnp.zeros(3)))


def _segment(plant_, controller, flight, first_tick, inputs, impulse_, wind_=None):
    return advance(plant_, controller, flight, first_tick, inputs, impulse_, wind=wind_)


_segment_batch = jax.vmap(_segment, in_axes=(None, None, 0, None, 0, 0, 0))
_segments = {(False, False): jax.jit(_segment), (True, False): jax.jit(_segment_batch),
             (False, True): jax.jit(_segment, static_argnums=1), (True, True): jax.jit(_segment_batch, static_argnums=1)}
_begins = {False: jax.jit(_begin), True: jax.jit(_begin, static_argnums=1)}


def _padded_wind(wind_):
    """The wind with its turbulence series held at its last sample up to a multiple of WIND_ROWS: the
    same wind over the flight (the series outlasts it), and one shape for many flight lengths."""
    if wind_ is None:
        return None
    rows = wind_.turbulence.shape[-2]
    extra = -rows % WIND_ROWS
    last = np.take(wind_.turbulence, [-1], axis=-2)
    return wind_._replace(turbulence=np.concatenate([wind_.turbulence, np.repeat(last, extra, axis=-2)], axis=-2))


def _flown(plant_, controller, vehicle, trim, inputs: Inputs, impulse_, wind_, batched: bool, sharding=None,
           precision: str = "float64") -> Record:
    """The flight (or batch: a leading flight axis) flown a segment at a time; its records (numpy, in
    ``precision``: :mod:`wingbeat.sim.precision`)."""
    with precision_scope(precision):
        return _flown_in_scope(*to_precision((plant_, controller, vehicle, trim, inputs, impulse_, wind_), precision),
                               batched, sharding)


def _flown_in_scope(plant_, controller, vehicle, trim, inputs: Inputs, impulse_, wind_, batched: bool, sharding) -> Record:
    constant = _constant(controller)
    segment, begin = _segments[(batched, constant)], _begins[constant]
    exported = not constant and sharding is None and type(controller).__module__.startswith("wingbeat.")
    axis = 1 if batched else 0
    n = inputs.pitch_ref.shape[axis]
    count = -(-n // SEGMENT_TICKS)
    extra = count * SEGMENT_TICKS - n
    inputs = Inputs(*(np.concatenate([a, np.repeat(np.take(a, [-1], axis=axis), extra, axis=axis)], axis=axis)
                      for a in inputs))
    wind_ = _padded_wind(wind_)
    flight = begin(plant_, controller, vehicle, trim)
    if batched:
        flight = jax.tree_util.tree_map(lambda a: np.broadcast_to(a, (inputs.pitch_ref.shape[0], *np.shape(a))), flight)
    put = (lambda x: x) if sharding is None else (lambda x: jax.device_put(x, sharding))  # noqa: E731
    flight, impulse_, wind_ = put(flight), put(impulse_), put(wind_)
    records, call = [], segment
    for k in range(count):
        window = (slice(None),) * axis + (slice(k * SEGMENT_TICKS, (k + 1) * SEGMENT_TICKS),)
        args = (plant_, controller, flight, np.asarray(k * SEGMENT_TICKS, inputs.pitch_ref.dtype), put(Inputs(*(a[window] for a in inputs))),
                impulse_, wind_)
        if k == 0 and exported:  # a later process need not trace it again
            call = cache.exported("flight-segment-batch" if batched else "flight-segment",
                                  _segment_batch if batched else _segment, segment, args)
        flight, rec = call(*args)
        records.append(rec)  # on the device: the next segment is dispatched before this one is read
    keep = (slice(None),) * axis + (slice(0, n),)
    return jax.tree_util.tree_map(lambda *a: np.concatenate([np.asarray(x) for x in a], axis=axis)[keep], *records)


def fly(setup: Setup, scenario: Scenario, controller=None) -> tuple[Record, float]:
    """One flight (compiled), by default under the paper's controller: its records (numpy) and wall time."""
    controller = paper_controller(setup) if controller is None else controller
    begin = time.perf_counter()
    rec = _flown(flight_plant(setup, scenario, paired_wings=True), controller, *_start(setup),
                 flight_inputs(setup, scenario), impulse(scenario), wind(setup, scenario), batched=False,
                 precision=setup.precision)
    return rec, time.perf_counter() - begin


def fly_batch(setup: Setup, scenarios: list[Scenario], split: bool = True, controller=None) -> Record:
    """Many flights of one length and kind in one vmapped program; records get a leading flight axis.

    With several JAX devices (on CPU: ``XLA_FLAGS=--xla_force_host_platform_device_count=N``) and
    ``split``, the flights are divided among them when their number divides evenly.  A flight's
    numbers can then differ in the last bit from an unsplit run (other vector widths).
    """
    controller = paper_controller(setup) if controller is None else controller
    n = len(scenarios)
    stack = lambda items: jax.tree_util.tree_map(lambda *a: np.stack(a), *items)  # noqa: E731
    plants = {(p.latency_ticks, p.hold_ticks, p.latency_fraction): p for p in (flight_plant(setup, sc) for sc in scenarios)}
    if len(plants) > 1:
        raise InputError("latency_s, sensor_rate_hz: the flights of one batch need the same sensor latency and rate")
    if len({ticks(setup, sc) for sc in scenarios}) > 1:
        raise InputError("duration_s: the flights of one batch need the same duration")
    winds = None
    if any(sc.has_wind for sc in scenarios):
        calm = wind_field(duration=scenarios[0].duration_s, dt=setup.controller.dt)  # beside windy flights
        winds = stack([wind(setup, sc) if sc.has_wind else calm for sc in scenarios])
    sharding = batch_sharding(n) if split else None
    return _flown(next(iter(plants.values())), controller, *_start(setup), stack([flight_inputs(setup, sc) for sc in scenarios]),
                  stack([impulse(sc) for sc in scenarios]), winds, batched=True, sharding=sharding,
                  precision=setup.precision)


# The batch width the report and the noise study fly at (fly_batches): a batch program is compiled once
# per width, so every batch of one controller and vehicle in a process, and in the processes that share
# its cache, shares one.  Measured (2 cores, 10 s flights, wingbeat-physical): each width compiles for
# 10-12 s, while 3, 24 and 64 flights run in 0.5, 1.0 and 1.9 s; 64 flights of 6 s (paper's wings) run at
# 9 ms a flight, 256 at 8.  The paper controller's flights came out the same to the bit at every width
# tried here; full-authority and split-cycle's (matrix products) within 1e-10 relative.  `make reproduce`
# cold: 474 -> 451 s (a same-hour pair), its report the same.
BATCH = 64


def fly_batches(setup: Setup, scenarios: list[Scenario], size: int = BATCH, controller=None) -> Record:
    """:func:`fly_batch` in batches of ``size`` flights (by default :data:`BATCH`; the last one padded with
    repeats of the first flights): one compiled shape for any number of flights, shared with every other
    batch of that size and kind, of any length (the noise study's chunks, for one)."""
    records = []
    for first in range(0, len(scenarios), size):
        part = scenarios[first:first + size]
        padded = [scenarios[(first + i) % len(scenarios)] if i >= len(part) else part[i] for i in range(size)]
        rec = fly_batch(setup, padded, split=False, controller=controller)
        records.append(jax.tree_util.tree_map(lambda a, k=len(part): a[:k], rec))
    return jax.tree_util.tree_map(lambda *a: np.concatenate(a), *records)


# --------------------------------------------------------------------------- summaries


def _arrival_time(t, error, radius=ARRIVAL_RADIUS):
    """First time after which ``error`` stays below ``radius``; None if it ends above it."""
    outside = np.flatnonzero(~(error < radius))
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


def _crash(t, rec: Record):
    hit = np.flatnonzero(rec.crash != 0)
    if len(hit) == 0:
        return None, None
    i = int(hit[0])
    kind = "tilted past controller.crash_tilt_deg" if rec.crash[i] == CRASH_TILT else "simulation diverged (non-finite state)"
    last = max(i - 1, 0)
    state = (f"position {np.round(rec.position[last], 4).tolist()} m, angles "
             f"{np.round(np.degrees(rec.angles[last]), 2).tolist()} deg (roll, pitch, yaw)")
    return float(t[last]), f"{kind} between t = {t[last]:.2f} and {t[i]:.2f} s; last state at {t[last]:.2f} s: {state}"


def summarize(setup: Setup, scenario: Scenario, rec: Record, wall_time: float) -> dict:
    """The numbers of one flight (summary.json)."""
    t = times(setup, scenario)
    target = np.asarray(scenario.target_m)
    error = np.linalg.norm(rec.position - target, axis=-1)
    crash_time, crash_reason = _crash(t, rec)
    out = {
        "scenario": scenario.name,
        "sim_time_s": scenario.duration_s,
        "wall_time_s": wall_time,
        "target_m": target.tolist(),
        "final_position_m": rec.position[-1].tolist(),
        "final_error_m": float(error[-1]),
        "arrival_time_s": _arrival_time(t, error),
        "max_abs_roll_deg": float(np.degrees(np.abs(rec.angles[:, 0]).max())),
        "max_abs_pitch_deg": float(np.degrees(np.abs(rec.angles[:, 1]).max())),
        "final_roll_deg": float(np.degrees(rec.angles[-1, 0])),
        "crashed": crash_reason is not None,
        "crash_reason": crash_reason,
        "crash_time_s": crash_time,
        "noise_pos_mm": scenario.noise_pos_mm,
        "noise_ang_deg": scenario.noise_ang_deg,
        "seed": scenario.seed,
        "hover_trim": _trim_summary(setup.trim),
        "precision": setup.precision,  # numerics.precision: float32 flights agree with float64 to about 0.02 mm
        **step_sizes(setup),
    }
    if scenario.name in ("hover-takeoff", "target-seek"):
        out["altitude_settled_s"] = _arrival_time(t, np.abs(rec.position[:, 2] - target[2]), ALTITUDE_TOLERANCE)
    if scenario.name == "target-seek":
        after = t >= scenario.event_time_s
        bearing = np.arctan2(target[1] - rec.position[:, 1], target[0] - rec.position[:, 0])
        off = np.degrees(np.abs(np.angle(np.exp(1j * (bearing - rec.angles[:, 2])))))
        hit = np.flatnonzero(after & (off <= REORIENT_TOLERANCE))
        out["reorient_time_s"] = float(t[hit[0]]) if len(hit) else None
    if scenario.name == "pitch-tracking":
        _, pitch_ref = references(setup, scenario)
        starts = [s for s, _ in scenario.pitch_steps]
        settled = np.ones(len(t), bool)
        for s in starts:
            settled &= ~((t >= s) & (t < s + SETTLE_AFTER_STEP))
        settled &= t >= min(starts, default=0.0)
        err = np.degrees(rec.angles[settled, 1] - pitch_ref[settled])
        out["pitch_rms_error_deg"] = float(np.sqrt(np.mean(err**2))) if err.size else None
        out["max_position_error_m"] = float(error.max())
    if scenario.name == "hover-takeoff":
        late = t >= scenario.event_time_s + 3.0
        out["late_max_altitude_error_m"] = float(np.abs(rec.position[late, 2] - target[2]).max()) if late.any() else None
        out["late_max_horizontal_drift_m"] = (float(np.linalg.norm(rec.position[late, :2], axis=-1).max())
                                              if late.any() else None)
    return out


def _trim_summary(trim) -> dict | None:
    """The hover trim the flight started from, in the units of the summary."""
    if trim is None:
        return None
    out = {"k_rot": trim.k_rot, "psi0_deg": math.degrees(trim.psi_0), "beta_deg": math.degrees(trim.beta)}
    if trim.amplitude is not None:
        out.update(amplitude_deg=math.degrees(trim.amplitude), split=trim.split)
    return out


def controller_name(controller) -> str:
    return getattr(controller, "name", type(controller).__name__)


def _diagnostic_variables(rec: Record, controller) -> dict:
    """The controller's own diagnostics, with the units and names it declares (``DIAGNOSTICS``)."""
    info = getattr(controller, "DIAGNOSTICS", {})
    extra_dims = {(): (), (2,): ("wing",), (3,): ("axis",)}
    out = {}
    for name, data in rec.diagnostics.items():
        data = np.asarray(data)
        dims = ("time", *extra_dims.get(data.shape[1:], tuple(f"{name}_{i}" for i in range(data.ndim - 1))))
        units, long_name = info.get(name, ("", name))
        out[name] = (dims, data.astype("i1") if data.dtype == bool else data, units, long_name)
    return out


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """trajectory.nc as plain arrays: what :func:`trajectory` gives before xarray is needed.

    Like an xarray Dataset, ``trajectory[name]`` is a variable's or coordinate's values and
    ``attrs`` the global attributes.  Writing it and drawing it import neither xarray nor dask
    (0.6 s at the keyboard); :meth:`dataset` builds the same Dataset that reading the file gives."""

    variables: dict  # name: (dims, values, {"units": ..., "long_name": ...})
    coords: dict     # name: (values, attributes), each its own dimension
    attrs: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.variables[name][1] if name in self.variables else self.coords[name][0]

    def __contains__(self, name: str) -> bool:
        return name in self.variables or name in self.coords

    def dataset(self) -> xr.Dataset:
        import xarray as xr

        return xr.Dataset({name: (dims, data, meta) for name, (dims, data, meta) in self.variables.items()},
                          coords={name: (name, data, meta) for name, (data, meta) in self.coords.items()},
                          attrs=dict(self.attrs))


def trajectory(setup: Setup, params: Params, scenario: Scenario, rec: Record, controller=None) -> Trajectory:
    """trajectory.nc: one sample per control tick, SI units, angles in degrees where the name says."""
    controller = paper_controller(setup) if controller is None else controller
    t = times(setup, scenario)
    target, pitch_ref = references(setup, scenario)
    deg = np.degrees
    xyz, ang, side = ("x", "y", "z"), ("roll", "pitch", "yaw"), ("left", "right")
    v = {
        "position": (("time", "axis"), rec.position, "m", "world position of the centre of mass"),
        "velocity": (("time", "axis"), rec.velocity, "m/s", "world velocity"),
        "angles_deg": (("time", "angle"), deg(rec.angles), "deg", "Tait-Bryan ZXY angles"),
        "rates": (("time", "axis"), rec.rates, "rad/s", "body-frame angular velocity"),
        "beta_deg": (("time",), deg(rec.beta), "deg", "stroke bias after its actuator lag (Eq 37)"),
        "k_rot": (("time", "wing"), rec.k_rot, "N m/rad", "joint stiffness after its actuator lag"),
        "psi0_deg": (("time", "wing"), deg(rec.psi_0), "deg", "joint set point after its actuator lag"),
        "command_beta_deg": (("time",), deg(rec.command_beta), "deg", "commanded stroke bias"),
        "command_k_rot": (("time", "wing"), rec.command_k_rot, "N m/rad", "commanded stiffness"),
        "command_psi0_deg": (("time", "wing"), deg(rec.command_psi_0), "deg", "commanded set point"),
        "target": (("time", "axis"), target, "m", "position reference"),
        "pitch_ref_deg": (("time",), deg(pitch_ref), "deg", "pitch reference"),
        "measured_position": (("time", "axis"), rec.measured_position, "m", "position as the controller saw it"),
        "measured_angles_deg": (("time", "angle"), deg(rec.measured_angles), "deg", "angles as the controller saw them"),
        "wind": (("time", "axis"), rec.wind, "m/s", "wind at the centre of mass, world frame"),
        "crash": (("time",), rec.crash.astype("i1"), "1", "0 flying, 1 tilted, 2 diverged"),
        **_diagnostic_variables(rec, controller),
    }
    if rec.psi is not None:
        v["psi_deg"] = (("time", "wing"), deg(rec.psi), "deg", "wing pitch angle at the tick (Eq 29)")
    if rec.amplitude is not None:  # the split-cycle vehicle: each wing's stroke shape
        v.update({
            "amplitude_deg": (("time", "wing"), deg(rec.amplitude), "deg", "stroke amplitude after its actuator lag"),
            "split": (("time", "wing"), rec.split, "1", "split cycle (the downstroke's fraction) after its lag"),
            "command_amplitude_deg": (("time", "wing"), deg(rec.command_amplitude), "deg", "commanded stroke amplitude"),
            "command_split": (("time", "wing"), rec.command_split, "1", "commanded split cycle"),
        })
    coords = {"time": (t, {"units": "s"}), "axis": (np.array(xyz), {}), "angle": (np.array(ang), {}),
              "wing": (np.array(side), {})}
    attrs = {"scenario": scenario.model_dump_json(), "parameters": params.model_dump_json(),
             "wingbeat_version": __version__, "samples_per_stroke": setup.samples,
             "controller": controller_name(controller), **step_sizes(setup)}
    return Trajectory({name: (dims, np.asarray(data), {"units": u, "long_name": d})
                       for name, (dims, data, u, d) in v.items()}, coords, attrs)
