"""Reinforcement learning: a functional JAX environment and its Gymnasium wrappers.

:class:`FlightEnv` is pure: ``reset(key) -> (state, obs)`` and ``step(state, action) -> (state,
obs, reward, terminated, truncated)``, both ``jit``-, ``vmap``-able, built on the plant's own
control tick (:func:`wingbeat.sim.plant.tick`), so an environment step is exactly one 100 Hz tick of
the flights.  :class:`GymEnv` and :class:`GymVectorEnv` wrap it for Gymnasium; after ``import
wingbeat`` (or through Gymnasium's plugin entry point) ``gymnasium.make("wingbeat/Hover-v0")``
and ``gymnasium.make("wingbeat/TargetSeek-v0")`` work.  :mod:`wingbeat.sim.sb3` adapts the
vector form to Stable-Baselines3.  docs/api.md ("Reinforcement learning") is the reference for
every observation, action, reward term and keyword; docs/rl.md gives measured baselines.

Actions: five numbers in [-1, 1], (k_rot left, k_rot right, psi_0 left, psi_0 right, beta).  0 is
the hover trim; -1 and +1 are the actuator limits on either side of it, linearly in between
(k_rot in [k_min, k_max], |psi_0| <= psi0_max, |beta| <= beta_max).  With ``residual=True`` the
paper's controller flies and the action adds ``residual_scale`` times the half range to its command.

Observations (15 numbers, each divided by its scale :data:`OBS_SCALE` and clipped to
+-:data:`OBS_BOUND`): over the last stroke (``window`` ticks) the mean measured position error
target - position (3), the mean measured angles roll, pitch, yaw (3), their rates of change from
the stroke before (3 + 3), and the target (3).  Measurements carry the configured noise and latency.

Reward per step: a weighted mean of terms each in [0, 1] (:data:`REWARD_TERMS`), so in [0, 1]; a
terminating step gives ``-crash_penalty`` instead.  Gymnasium's own FuncEnv wrappers are not used:
their vector reset re-compiles for every number of finished environments and their single step
makes four device calls; here a step is one call.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import warnings
from typing import Any, NamedTuple

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ..control.mahjoubi2012 import mahjoubi2012
from ..control.protocol import samples_per_cycle
from ..errors import InputError
from ..params import load_params
from ..physics.body import euler_zxy, quaternion_zxy, rotation_matrix
from ..physics.vehicle import Command, VehicleState
from ..physics.wind import WindField, wind_field
from .devices import batch_jit
from .drawing import vehicle_outline
from .plant import CRASH_DIVERGED, CRASH_NONE, FlightState, Plant, SensorState, sense, sensor_start, tick
from .precision import precision_of, precision_scope, to_precision
from .trim import hover

OBS_SIZE, ACT_SIZE = 15, 5
# what 1 means in each observation component: position error [m], angles [rad], velocity [m/s],
# angle rates [rad/s], target [m]
OBS_SCALE = (0.2,) * 3 + (0.2,) * 3 + (0.5,) * 3 + (0.5,) * 3 + (1.0,) * 3  # an array made at each use: sim/precision.py
OBS_BOUND = 10.0  # observations are clipped to +-OBS_BOUND (2 m of position error, 115 deg of tilt)
POSITION_SCALE = 0.1  # m: the distance term's length scale

# name: (scale, default weight).  Each term is 1 / (1 + (x / scale)^2) of a quantity x >= 0 (1 at
# x = 0, 1/2 at x = scale), effort is 1 - |action|^2 / 5; the reward is their weighted mean.
REWARD_TERMS = {
    "distance": (POSITION_SCALE, 0.5),  # |target - position| [m], true
    "velocity": (0.2, 0.2),             # |world velocity| [m/s], true
    "attitude": (0.2, 0.1),             # tilt of the body z axis from vertical [rad], true
    "rates": (2.0, 0.1),                # |body angular rates| [rad/s], true
    "effort": (None, 0.1),              # |action|^2 / 5, the action as given (clipped to the box)
}
# termination codes (info["crash"] in the Gymnasium wrappers names them)
END_NONE, END_TILT, END_DIVERGED, END_ALTITUDE, END_BOX = 0, 1, 2, 3, 4
END_REASONS = ("", "tilt", "diverged", "altitude", "box")
# domain randomisation: parameter -> default half range, as a fraction of its nominal value
RANDOMIZE_RANGES = {"mass": 0.1, "inertia": 0.2, "wing_length": 0.05, "b_psi": 0.2}
RENDER_SHAPE = (240, 480, 3)


class Direct(NamedTuple):
    """A pass-through controller: its state is the command to apply (the agent's, set each step)."""

    def init(self, trim, start):
        return trim

    def step(self, state, measurement, reference):
        return state, state


class Residual(NamedTuple):
    """The paper's controller plus an offset: its state is (the controller's, the offset Command)."""

    inner: Any

    def init(self, trim, start):
        zero = jax.tree_util.tree_map(jnp.zeros_like, trim)
        return self.inner.init(trim, start), zero

    def step(self, state, measurement, reference):
        inner, offset = state
        inner, cmd = self.inner.step(inner, measurement, reference)
        return (inner, offset), Command(cmd.k_rot + offset.k_rot, cmd.psi_0 + offset.psi_0, cmd.beta + offset.beta)


class EnvState(NamedTuple):
    plant: Plant           # carried as data: XLA runs a plant baked in as constants about 4 times slower
    flight: FlightState
    tick: jnp.ndarray      # ticks run
    target: jnp.ndarray    # (3,) world [m]
    history: jnp.ndarray   # (2 window, 6) last measured positions and angles, oldest first
    key: jnp.ndarray       # PRNG key for the measurement noise
    done: jnp.ndarray      # the episode has ended (the vector env resets it on the next step)
    sensor: SensorState    # what the observation's sensors hold (latency, sample and hold)
    end: jnp.ndarray       # END_* code of the step that ended the episode, END_NONE while flying
    vehicle: jnp.ndarray   # (6,) factors on mass, J_xx, J_yy, J_zz, wing length, b_psi (1: nominal)
    wind: WindField | None


def _finite(name, value, low=0.0, strict=False):
    ok = math.isfinite(value) and (value > low if strict else value >= low)
    if not ok:
        raise InputError(f"{name}: must be a finite number {'>' if strict else '>='} {low:g} (got {value})")
    return float(value)


def _vector3(name, value):
    v = np.broadcast_to(np.asarray(value, float), (3,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: must be a number or 3 finite numbers (x, y, z) [m/s] (got {value!r})")
    return v


def _weights(reward) -> dict:
    if isinstance(reward, str):
        reward = (reward,)
    pairs = reward.items() if isinstance(reward, dict) else [(name, None) for name in reward]
    weights = {}
    for name, w in pairs:
        if name not in REWARD_TERMS:
            raise InputError(f"reward: unknown term {name!r}; valid terms: {', '.join(REWARD_TERMS)}")
        w = REWARD_TERMS[name][1] if w is None else _finite(f"reward[{name!r}]", w)
        weights[name] = w
    if sum(weights.values()) <= 0:
        raise InputError("reward: needs at least one term with a weight > 0")
    total = sum(weights.values())
    return {k: v / total for k, v in weights.items()}


def _ranges(randomize) -> np.ndarray:
    """Half ranges (6,) on mass, J_xx, J_yy, J_zz, wing length, b_psi from the ``randomize`` keyword."""
    if randomize is False or randomize is None:
        chosen = {}
    elif randomize is True:
        chosen = dict(RANDOMIZE_RANGES)
    elif isinstance(randomize, dict):
        chosen = {}
        for name, value in randomize.items():
            if name not in RANDOMIZE_RANGES:
                raise InputError(f"randomize: unknown parameter {name!r}; valid: {', '.join(RANDOMIZE_RANGES)}")
            value = RANDOMIZE_RANGES[name] if value is True else value
            if not (isinstance(value, (int, float)) and 0 <= value < 0.5):
                raise InputError(f"randomize[{name!r}]: a fraction of the nominal value in [0, 0.5) (got {value!r})")
            chosen[name] = float(value)
    else:
        raise InputError(f"randomize: True, False or a dict of fractions by parameter ({', '.join(RANDOMIZE_RANGES)}); "
                         f"got {randomize!r}")
    g = chosen.get
    return np.array([g("mass", 0.0), g("inertia", 0.0), g("inertia", 0.0), g("inertia", 0.0),
                     g("wing_length", 0.0), g("b_psi", 0.0)])


class FlightEnv:
    """The functional environment (pure ``reset`` / ``step``); see the module docstring and docs/api.md."""

    def __init__(self, params=None, task: str = "hover", duration_s: float = 3.0, noise_pos_mm: float = 0.0,
                 noise_ang_deg: float = 0.0, box_m: float | None = None, target_range_m: float = 1.0,
                 start_speed_mps: float | None = None, start_tilt_deg: float | None = None,
                 start_position_m: float = 0.0, start_yaw_deg: float = 0.0, start_rate_dps: float = 0.0,
                 reward=tuple(REWARD_TERMS), crash_penalty: float = 10.0, max_tilt_deg: float = 60.0,
                 min_altitude_m: float = 0.5, residual: bool = False, residual_scale: float = 0.2,
                 randomize=False, wind_mps=0.0, gust_mps=0.0, gust_start_s: float = 0.5,
                 gust_length_s: float = 0.5, turbulence_mps: float = 0.0, turbulence_scale_m: float = 1.0,
                 latency_s: float = 0.0, sample_rate_hz: float | None = None, preset: str | None = None):
        if task not in ("hover", "target-seek"):
            raise InputError(f"task: must be 'hover' or 'target-seek' (got {task!r})")
        if preset is not None and params is not None:
            raise InputError("preset: give either params or preset, not both")
        params = params if params is not None else load_params(preset) if preset is not None else load_params()
        hover_task = task == "hover"
        box_m = (0.5 if hover_task else 2.0) if box_m is None else box_m
        for name, value in (("duration_s", duration_s), ("box_m", box_m), ("target_range_m", target_range_m),
                            ("max_tilt_deg", max_tilt_deg), ("min_altitude_m", min_altitude_m)):
            _finite(name, value, strict=True)
        start_speed_mps = (0.2 if hover_task else 0.0) if start_speed_mps is None else start_speed_mps
        start_tilt_deg = (2.0 if hover_task else 0.0) if start_tilt_deg is None else start_tilt_deg
        for name, value in (("noise_pos_mm", noise_pos_mm), ("noise_ang_deg", noise_ang_deg),
                            ("start_speed_mps", start_speed_mps), ("start_tilt_deg", start_tilt_deg),
                            ("start_position_m", start_position_m), ("start_yaw_deg", start_yaw_deg),
                            ("start_rate_dps", start_rate_dps), ("crash_penalty", crash_penalty),
                            ("residual_scale", residual_scale), ("turbulence_mps", turbulence_mps),
                            ("latency_s", latency_s)):
            _finite(name, value)
        if residual_scale > 1:
            raise InputError(f"residual_scale: a fraction of the half range in [0, 1] (got {residual_scale})")
        self.params = params
        self.plant, self.trim, self.vehicle = hover(params)
        if latency_s or sample_rate_hz is not None:
            self.plant = self.plant.with_sensors(latency_s, sample_rate_hz)
        self.task, self.box_m, self.target_range_m = task, box_m, target_range_m
        self.window = samples_per_cycle(params)
        self.max_ticks = round(duration_s / self.plant.dt)
        self.noise_scale = jnp.array([noise_pos_mm * 1e-3] * 3 + [math.radians(noise_ang_deg)] * 3)
        self.start_speed, self.start_tilt = start_speed_mps, math.radians(start_tilt_deg)
        self.start_position, self.start_yaw = start_position_m, math.radians(start_yaw_deg)
        self.start_rate = math.radians(start_rate_dps)
        self.weights = _weights(reward)
        self.crash_penalty = crash_penalty
        self.cos_max_tilt, self.min_altitude = math.cos(math.radians(max_tilt_deg)), min_altitude_m
        self.residual, self.residual_scale = bool(residual), residual_scale
        self.controller = Residual(mahjoubi2012(params)) if residual else Direct()
        self.ranges = _ranges(randomize)
        if self.ranges[4] and self.plant.vehicle.span is not None:
            raise InputError("randomize: wing_length cannot be randomised with aero.body_relative (its blade "
                             "elements are laid out for one wing length)")
        wind, gust = _vector3("wind_mps", wind_mps), _vector3("gust_mps", gust_mps)
        _finite("gust_length_s", gust_length_s)
        _finite("turbulence_scale_m", turbulence_scale_m, strict=True)
        still = not (np.any(wind) or np.any(gust) or turbulence_mps)
        self.wind = None if still else wind_field(
            wind, gust, gust_start_s, gust_length_s if np.any(gust) else 0.0, turbulence_mps, turbulence_scale_m,
            duration=duration_s, dt=self.plant.dt)
        lim = self.plant.limits
        self.low = Command(jnp.full(2, lim.k_min), jnp.full(2, -lim.psi0_max), jnp.asarray(-lim.beta_max))
        self.high = Command(jnp.full(2, lim.k_max), jnp.full(2, lim.psi0_max), jnp.asarray(lim.beta_max))
        self.precision = precision_of(params)
        for name, value in list(vars(self).items()):  # float32: its arrays too, compiled in as constants
            setattr(self, name, to_precision(value, self.precision))

    def jit(self, fn, batch: int | None = None):
        """``jax.jit(fn)`` (``fn``: e.g. ``self.step``, ``jax.vmap(self.reset)``, ``self.vector_step``, which
        is batched already), traced and run in the env's ``numerics.precision``
        (:func:`wingbeat.precision_scope`): what the Gymnasium and SB3 wrappers step with.

        ``batch``: the number of environments, the leading axis of every argument and result of ``fn``
        (as of the three above; checked when traced, as every new shape is).  With several JAX devices (on CPU:
        ``XLA_FLAGS=--xla_force_host_platform_device_count=N``) they are divided among them when it
        divides evenly, as :func:`wingbeat.fly_batch` divides its flights, each device stepping its own
        share (:func:`wingbeat.sim.devices.batch_jit`): the vector envs do this with ``num_envs``, and
        so step on every core."""
        jitted = jax.jit(fn) if batch is None else batch_jit(fn, batch)
        if self.precision == "float64":
            return jitted

        def call(*args):
            with precision_scope(self.precision):
                return jitted(*args)
        return call

    # ------------------------------------------------------------------ actions

    @staticmethod
    def _action(action):
        """The action as the env uses it: NaN -> 0 (no NaN enters the plant), clipped to the box."""
        a = jnp.asarray(action, float)
        return jnp.clip(jnp.where(jnp.isfinite(a), a, 0.0), -1.0, 1.0)

    def command(self, action) -> Command:
        """[-1, 1]^5 -> Command: 0 is the trim, -1 / +1 the limits below / above it."""
        a = self._action(action)
        parts = Command(a[:2], a[2:4], a[4])
        return jax.tree_util.tree_map(lambda x, lo, trim, hi: trim + jnp.where(x < 0, trim - lo, hi - trim) * x,
                                      parts, self.low, self.trim, self.high)

    def offset(self, action) -> Command:
        """Residual mode: the offset on the controller's command, ``residual_scale`` x the half range x action."""
        a = self._action(action) * self.residual_scale
        half = jax.tree_util.tree_map(lambda lo, hi: (hi - lo) / 2, self.low, self.high)
        return Command(half.k_rot * a[:2], half.psi_0 * a[2:4], half.beta * a[4])

    # ------------------------------------------------------------------ observations

    def _features(self, s: EnvState):
        """The observation in SI units, before scaling."""
        w, T = self.window, self.window * self.plant.dt
        past, now = s.history[:w].mean(axis=0), s.history[w:].mean(axis=0)
        rates = (now - past) / T
        rates = rates.at[3:].set(jnp.angle(jnp.exp(1j * (now[3:] - past[3:]))) / T)  # yaw wraps
        return jnp.concatenate([s.target - now[:3], now[3:], rates, s.target])

    def _observe(self, s: EnvState):
        obs = self._features(s) / jnp.asarray(OBS_SCALE)
        return jnp.clip(jnp.nan_to_num(obs, nan=0.0), -OBS_BOUND, OBS_BOUND)

    def _sense(self, sensor, flight: FlightState, key, index):
        noise = jax.random.normal(key, (6,)) * self.noise_scale
        sensor, m = sense(self.plant, sensor, flight.vehicle, noise, index)
        return sensor, jnp.concatenate([m.position, m.angles])

    # ------------------------------------------------------------------ episodes

    def _start(self, key) -> VehicleState:
        """The trimmed hover, kicked: position, velocity, tilt, yaw and rates drawn uniformly within the start ranges."""
        keys = jax.random.split(key, 5)
        u = lambda k, n: jax.random.uniform(k, (n,), minval=-1.0, maxval=1.0)  # noqa: E731
        body = self.vehicle.body
        roll, pitch, yaw = euler_zxy(body.attitude)
        tilt, turn = u(keys[1], 2) * self.start_tilt, u(keys[4], 1)[0] * self.start_yaw
        attitude = quaternion_zxy(roll + tilt[0], pitch + tilt[1], yaw + turn)
        return self.vehicle._replace(body=body._replace(
            position=body.position + u(keys[2], 3) * self.start_position,
            velocity=body.velocity + u(keys[0], 3) * self.start_speed,
            rates=body.rates + u(keys[3], 3) * self.start_rate, attitude=attitude))

    def _randomised(self, key):
        """The plant with this episode's vehicle, and its factors (6,): mass, J_xx, J_yy, J_zz, wing length, b_psi."""
        f = 1.0 + jax.random.uniform(key, (6,), minval=-1.0, maxval=1.0) * self.ranges
        vm = self.plant.vehicle
        inertia = vm.body.inertia
        inertia = type(inertia)(j * f[1 + i] for i, j in enumerate(inertia)) if isinstance(inertia, tuple) else inertia * f[1:4]
        body = vm.body._replace(mass=vm.body.mass * f[0], inertia=inertia)
        s4 = f[4] ** 4  # the blade-element coefficients go as R_W^4, the CoP's distances as R_W (Eqs 23-27)
        wing = vm.wing._replace(K_trs=vm.wing.K_trs * s4, K_rot=vm.wing.K_rot * s4, z_cop=vm.wing.z_cop * f[4],
                                b=vm.wing.b * f[5])
        vehicle = vm._replace(body=body, wing=wing, r_cop=vm.r_cop * f[4])
        return dataclasses.replace(self.plant, vehicle=vehicle), f

    def reset(self, key) -> tuple[EnvState, jnp.ndarray]:
        target_key, start_key, noise_key, vehicle_key, key = jax.random.split(key, 5)
        if self.task == "hover":
            target = jnp.zeros(3)
        else:
            target = jax.random.uniform(target_key, (3,), minval=-self.target_range_m, maxval=self.target_range_m)
        if np.any(self.ranges):
            plant, factors = self._randomised(vehicle_key)
        else:
            plant, factors = self.plant, jnp.ones(6)
        vehicle = self._start(start_key)
        controller = self.controller.init(self.trim, jnp.zeros(3))
        sensor = sensor_start(self.plant, vehicle) if self.plant.has_sensor_state else None
        flight = FlightState(vehicle, controller, jnp.asarray(CRASH_NONE), sensor)
        obs_sensor, first = self._sense(sensor_start(self.plant, vehicle), flight, noise_key, 0)
        history = jnp.tile(first, (2 * self.window, 1))
        s = EnvState(plant, flight, jnp.zeros((), int), target, history, key, jnp.asarray(False), obs_sensor,
                     jnp.asarray(END_NONE), factors, self.wind)
        return s, self._observe(s)

    def _reward(self, s: EnvState, a, end):
        b = s.flight.vehicle.body
        tilt = jnp.arccos(jnp.clip(rotation_matrix(b.attitude)[2, 2], -1.0, 1.0))
        x = {"distance": jnp.linalg.norm(s.target - b.position), "velocity": jnp.linalg.norm(b.velocity),
             "attitude": tilt, "rates": jnp.linalg.norm(jnp.asarray(b.rates))}
        terms = {name: 1.0 - jnp.sum(a**2) / ACT_SIZE if name == "effort" else 1.0 / (1.0 + (x[name] / REWARD_TERMS[name][0]) ** 2)
                 for name in self.weights}
        reward = sum(w * terms[name] for name, w in self.weights.items())
        return jnp.where(end != END_NONE, -self.crash_penalty, jnp.nan_to_num(reward, nan=0.0))

    def _end(self, flight: FlightState):
        b = flight.vehicle.body
        start = self.vehicle.body.position
        up = rotation_matrix(b.attitude)[2, 2]
        return jnp.select([flight.crash == CRASH_DIVERGED, up < self.cos_max_tilt, flight.crash != CRASH_NONE,
                           b.position[2] - start[2] < -self.min_altitude, jnp.any(jnp.abs(b.position - start) > self.box_m)],
                          [END_DIVERGED, END_TILT, END_TILT, END_ALTITUDE, END_BOX], END_NONE)

    def step(self, s: EnvState, action):
        control_key, noise_key, key = jax.random.split(s.key, 3)
        a = self._action(action)
        if self.residual:
            inner, _ = s.flight.controller
            flight = s.flight._replace(controller=(inner, self.offset(a)))
        else:
            flight = s.flight._replace(controller=self.command(a))
        noise = jax.random.normal(control_key, (6,)) * self.noise_scale  # what the built-in controller sees
        flight, _ = tick(s.plant, self.controller, flight, s.tick.astype(float), s.target, jnp.zeros(()), noise,
                         wind=s.wind)
        index = s.tick + 1
        sensor, reading = self._sense(s.sensor, flight, noise_key, index)
        history = jnp.concatenate([s.history[1:], reading[None]])
        end = self._end(flight)
        terminated = end != END_NONE
        truncated = (index >= self.max_ticks) & ~terminated
        new = EnvState(s.plant, flight, index, s.target, history, key, terminated | truncated, sensor, end,
                       s.vehicle, s.wind)
        return new, self._observe(new), self._reward(new, a, end), terminated, truncated

    def _with_resets(self, s: EnvState, stepped):
        """``stepped`` with a fresh episode in place of each environment of ``s`` that is done."""
        def one(si, stepped_i):
            fresh_state, fresh_obs = self.reset(si.key)
            fresh = (fresh_state, fresh_obs) + tuple(jnp.zeros_like(x) for x in stepped_i[2:])
            return jax.tree_util.tree_map(lambda a, b: jnp.where(si.done, a, b), fresh, stepped_i)

        return jax.lax.cond(jnp.any(s.done), lambda st: jax.vmap(one)(s, st), lambda st: st, stepped)

    def vector_step(self, s: EnvState, action):
        """:meth:`step` over a batch, resetting (on this call, ignoring its action) each one done before.

        The resets are computed only on the ticks where some environment needs one; the step is
        outside the branch, so that the program holds one copy of the control tick (half the compile)."""
        stepped = jax.vmap(self.step)(s, action)
        return self._with_resets(s, stepped)

    def autoreset_step(self, s: EnvState, action):
        """:meth:`step` over a batch with same-step autoreset (Stable-Baselines3's convention): each
        environment that ends is reset at once.  Returns (state, obs, reward, terminated, truncated,
        final_obs, end): ``obs`` is the new episode's first for those, ``final_obs`` the last of the old."""
        state, obs, reward, terminated, truncated = jax.vmap(self.step)(s, action)

        def swap(st):
            new_state, new_obs = st
            fresh_state, fresh_obs = jax.vmap(self.reset)(new_state.key)
            pick = lambda a, b: jnp.where(new_state.done.reshape((-1,) + (1,) * (a.ndim - 1)), a, b)  # noqa: E731
            return jax.tree_util.tree_map(pick, fresh_state, new_state), pick(fresh_obs, new_obs)

        new_state, new_obs = jax.lax.cond(jnp.any(state.done), swap, lambda st: st, (state, obs))
        return new_state, new_obs, reward, terminated, truncated, obs, state.end


# --------------------------------------------------------------------------- Gymnasium


def _spaces():
    return (spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_SIZE,), np.float32),
            spaces.Box(-1.0, 1.0, (ACT_SIZE,), np.float32))


def _seed_key(seed):
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    return jax.random.PRNGKey(seed)


KEYWORDS = tuple(p for p in inspect.signature(FlightEnv.__init__).parameters if p not in ("self", "task"))


def _flight_env(params, task, kw, where: str) -> FlightEnv:
    unknown = sorted(set(kw) - set(KEYWORDS))
    if unknown:
        raise InputError(f"{where}: unknown keyword {unknown[0]!r}; valid keywords: {', '.join(KEYWORDS)}")
    return FlightEnv(params, task, **kw)


def _refuse_fork(where: str) -> None:
    """One line instead of a silent deadlock: JAX's threads do not survive a fork (AsyncVectorEnv's default)."""
    frame = inspect.currentframe()
    while frame is not None:
        code = frame.f_code
        if code.co_name == "__init__" and "async_vector_env" in code.co_filename:
            context = frame.f_locals.get("context")
            import multiprocessing

            if (context or multiprocessing.get_start_method()) == "fork":
                raise InputError(f"{where}: vectorization_mode='async' forks this process, whose JAX threads then "
                                 "deadlock; use vectorization_mode='vector_entry_point' (one compiled call, fastest) or "
                                 "vector_kwargs={'context': 'spawn'}")
            return
        frame = frame.f_back


class GymEnv(gym.Env):
    """One wingbeat flight as a Gymnasium environment: one step is one 100 Hz control tick."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, params=None, task: str = "hover", render_mode: str | None = None, **kw: Any):
        where = f"gymnasium.make('wingbeat/{'Hover' if task == 'hover' else 'TargetSeek'}-v0')"
        _refuse_fork(where)
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode: must be None or 'rgb_array' (got {render_mode!r})")
        self.render_mode = render_mode
        self.env = _flight_env(params, task, kw, where)
        # one flight, not vmapped: the paired layout steps it about twice as fast (Plant.paired_wings)
        self.env.plant = dataclasses.replace(self.env.plant, paired_wings=True)
        self.observation_space, self.action_space = _spaces()
        self._reset = self.env.jit(self.env.reset)
        self._step = self.env.jit(self.env.step)
        self._key = _seed_key(None)
        self._warned = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._key = jax.random.PRNGKey(seed)
        self._key, key = jax.random.split(self._key)
        self.state, obs = self._reset(key)
        f = np.asarray(self.state.vehicle)
        vehicle = {"mass": f[0], "inertia": f[1:4], "wing_length": f[4], "b_psi": f[5]}
        return np.array(obs, np.float32), {**_info(self.state), "vehicle": vehicle}

    def step(self, action):
        a = np.asarray(action, float)
        if a.shape != (ACT_SIZE,):
            raise InputError(f"action: must have shape ({ACT_SIZE},) (k_rot left, k_rot right, psi_0 left, psi_0 right, "
                             f"beta), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"action: must be finite (got {a.tolist()})")
        self._warned = _warn_if_clipped(a, "action", self._warned)
        self.state, obs, reward, terminated, truncated = self._step(self.state, a)
        return np.array(obs, np.float32), float(reward), bool(terminated), bool(truncated), _info(self.state)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return render_frame(self.env, self.state)


class GymVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` flights stepped together by one vmapped, compiled call (next-step autoreset)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, params=None, task: str = "hover", max_episode_steps: int | None = None,
                 **kw: Any):
        self.env = _flight_env(params, task, kw, "gymnasium.make_vec")
        if max_episode_steps is not None:  # the spec's (make_vec passes it): the shorter limit truncates
            self.env.max_ticks = min(self.env.max_ticks, int(max_episode_steps))
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._reset = self.env.jit(jax.vmap(self.env.reset), batch=num_envs)
        self._step = self.env.jit(self.env.vector_step, batch=num_envs)
        self._warned = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.state, obs = self._reset(jax.random.split(_seed_key(seed), self.num_envs))
        return np.array(obs, np.float32), _info(self.state)

    def step(self, actions):
        a = check_actions(actions, self.num_envs)
        self._warned = _warn_if_clipped(a, "actions", self._warned)
        self.state, obs, reward, terminated, truncated = self._step(self.state, a)
        return np.array(obs, np.float32), np.array(reward), np.array(terminated), np.array(truncated), _info(self.state)


def _info(s: EnvState) -> dict:
    """A Gymnasium env's info: position, target [m], distance [m] and the crash's reason ("" while
    flying); for a vector env's batch of states, arrays with a row per env."""
    position, target = np.asarray(s.flight.vehicle.body.position), np.asarray(s.target)
    return {"position": position, "target": target, "distance": np.linalg.norm(target - position, axis=-1),
            "crash": np.array(END_REASONS)[np.asarray(s.end)]}


def _warn_if_clipped(a, name: str, warned: bool) -> bool:
    """One UserWarning per env for actions outside [-1, 1] (the env clips them); whether it has been given."""
    if not warned and np.any(np.abs(a) > 1.0):
        warnings.warn(f"{name}: outside [-1, 1]; clipped to the box", UserWarning, stacklevel=3)
        return True
    return warned


def check_actions(actions, num_envs: int) -> np.ndarray:
    a = np.asarray(actions, float)
    if a.shape != (num_envs, ACT_SIZE):
        raise InputError(f"actions: must have shape ({num_envs}, {ACT_SIZE}) (one row of k_rot left, k_rot right, "
                         f"psi_0 left, psi_0 right, beta per env), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"actions: must be finite (rows {np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()} are not)")
    return a


# --------------------------------------------------------------------------- rendering


def _line(img, p, q, color):
    n = int(max(abs(q[0] - p[0]), abs(q[1] - p[1]))) + 1
    r = np.rint(np.linspace(p[0], q[0], n)).astype(int)
    c = np.rint(np.linspace(p[1], q[1], n)).astype(int)
    ok = (r >= 0) & (r < img.shape[0]) & (c >= 0) & (c < img.shape[1])
    img[r[ok], c[ok]] = color


def render_frame(env: FlightEnv, s: EnvState, scale: float = 3.0) -> np.ndarray:
    """An RGB image (RENDER_SHAPE, uint8): the side view (x right, z up) and the top view (x right,
    y up) of the box around the start, the vehicle drawn ``scale`` times its size, the target a red cross."""
    h, w, _ = RENDER_SHAPE
    img = np.full(RENDER_SHAPE, 255, np.uint8)
    b = jax.tree_util.tree_map(np.asarray, s.flight.vehicle)
    wing = env.plant.vehicle.wing
    t = float(s.tick) * env.plant.dt
    phi = float(wing.phi_0) * math.cos(float(wing.omega) * t) + float(b.beta)
    body, wings = vehicle_outline(env.params.wing.R_W, env.plant.vehicle.half_width, env.plant.vehicle.H_0,
                                  b.body.position, rotation_matrix(b.body.attitude), phi, b.psi, scale)
    start, half = np.asarray(env.vehicle.body.position), env.box_m
    for panel, (i, j) in enumerate(((0, 2), (0, 1))):
        left = panel * w // 2
        px = lambda p: ((0.5 - (p[j] - start[j]) / (2 * half) * 0.95) * h,  # noqa: E731
                        left + (0.5 + (p[i] - start[i]) / (2 * half) * 0.95) * (w // 2))
        corners = [px(start + half * np.array(v)) for v in ((-1, -1, -1), (1, -1, -1), (1, 1, 1), (-1, 1, 1))]
        for a, c in zip(corners, corners[1:] + corners[:1]):
            _line(img, a, c, (160, 160, 160))
        tr, tc = px(np.asarray(s.target))
        _line(img, (tr - 5, tc - 5), (tr + 5, tc + 5), (220, 0, 0))
        _line(img, (tr - 5, tc + 5), (tr + 5, tc - 5), (220, 0, 0))
        _line(img, px(body[0]), px(body[1]), (0, 0, 0))
        for outline, color in zip(wings, ((255, 127, 14), (44, 160, 44))):
            for a, c in zip(outline[:-1], outline[1:]):
                _line(img, px(a), px(c), color)
    img[:, w // 2] = 0
    return img


# --------------------------------------------------------------------------- entry points


HOVER_STEPS, TARGET_SEEK_STEPS = 300, 600  # the specs' max_episode_steps: the default durations at 100 Hz


def hover_env(**kw) -> GymEnv:
    return GymEnv(task="hover", **kw)


def target_seek_env(**kw) -> GymEnv:
    kw.setdefault("duration_s", TARGET_SEEK_STEPS / 100)
    return GymEnv(task="target-seek", **kw)


def hover_vector_env(num_envs: int, **kw) -> GymVectorEnv:
    return GymVectorEnv(num_envs, task="hover", **kw)


def target_seek_vector_env(num_envs: int, **kw) -> GymVectorEnv:
    kw.setdefault("duration_s", TARGET_SEEK_STEPS / 100)
    return GymVectorEnv(num_envs, task="target-seek", **kw)
