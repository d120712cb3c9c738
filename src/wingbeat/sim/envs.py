"""Reinforcement learning: a functional JAX environment and its Gymnasium wrappers.

:class:`FlightEnv` is pure: ``reset(key) -> (state, obs)`` and ``step(state, action) -> (state,
obs, reward, terminated, truncated)``, both ``jit``-, ``vmap``-able, built on the plant's own
control tick (:func:`wingbeat.sim.plant.tick`), so an environment step is exactly one 100 Hz tick of
the flights.  :class:`GymEnv` and :class:`GymVectorEnv` wrap it for Gymnasium; after ``import
wingbeat`` (or through Gymnasium's plugin entry point) ``gymnasium.make("wingbeat/Hover-v0")``
and ``gymnasium.make("wingbeat/TargetSeek-v0")`` work.

Actions: five numbers in [-1, 1], (k_rot left, k_rot right, psi_0 left, psi_0 right, beta).  0 is
the hover trim; -1 and +1 are the actuator limits on either side of it, linearly in between
(k_rot in [k_min, k_max], |psi_0| <= psi0_max, |beta| <= beta_max).

Observations (15 numbers): over the last stroke (``window`` ticks) the mean measured position error
target - position [m] (3), the mean measured angles roll, pitch, yaw [rad] (3), their rates of
change from the stroke before [m/s, rad/s] (3 + 3), and the target [m] (3).  Measurements carry
the configured noise.

Reward per step: ``1 - (|target - position| / 0.1 m)^2 - 0.01 |action|^2`` (true position: the
reward is the task's, not the sensors').  An episode terminates when the vehicle crashes (tilts
past ``controller.crash_tilt_deg`` or diverges) or leaves the box of half-width ``box_m`` around
the start, and is truncated at ``duration_s``.

Hover-v0 starts at the origin with the target there, from the hover trim kicked by a velocity
within ``start_speed_mps`` (0.2 m/s) per axis and a roll and pitch within ``start_tilt_deg`` (2 deg),
drawn from the reset seed, so that doing nothing (action 0) drifts away; TargetSeek-v0 starts
trimmed and draws the target uniformly in a cube of half-width ``target_range_m`` (1 m) around the
start.
Gymnasium's own FuncEnv wrappers are not used: their vector reset re-compiles for every number of
finished environments and their single step makes four device calls; here a step is one call.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ..control.protocol import samples_per_cycle
from ..errors import InputError
from ..params import load_params
from ..physics.body import euler_zxy, quaternion_zxy
from ..physics.vehicle import Command, VehicleState
from .plant import CRASH_NONE, FlightState, Plant, measure, tick
from .trim import hover

OBS_SIZE, ACT_SIZE = 15, 5
POSITION_SCALE = 0.1  # m: the reward's length scale


class Direct(NamedTuple):
    """A pass-through controller: its state is the command to apply (the agent's, set each step)."""

    def init(self, trim, start):
        return trim

    def step(self, state, measurement, reference):
        return state, state


class EnvState(NamedTuple):
    plant: Plant           # carried as data: XLA runs a plant baked in as constants about 4 times slower
    flight: FlightState
    tick: jnp.ndarray      # ticks run
    target: jnp.ndarray    # (3,) world [m]
    history: jnp.ndarray   # (2 window, 6) last measured positions and angles, oldest first
    key: jnp.ndarray       # PRNG key for the measurement noise
    done: jnp.ndarray      # the episode has ended (the vector env resets it on the next step)


class FlightEnv:
    """The functional environment (pure ``reset`` / ``step``); see the module docstring."""

    def __init__(self, params, task: str = "hover", duration_s: float = 3.0, noise_pos_mm: float = 0.0,
                 noise_ang_deg: float = 0.0, box_m: float = 2.0, target_range_m: float = 1.0,
                 start_speed_mps: float | None = None, start_tilt_deg: float | None = None):
        if task not in ("hover", "target-seek"):
            raise InputError(f"task: must be 'hover' or 'target-seek' (got {task!r})")
        for name, value in (("duration_s", duration_s), ("box_m", box_m), ("target_range_m", target_range_m)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name}: must be a finite number > 0 (got {value})")
        hover_task = task == "hover"
        start_speed_mps = (0.2 if hover_task else 0.0) if start_speed_mps is None else start_speed_mps
        start_tilt_deg = (2.0 if hover_task else 0.0) if start_tilt_deg is None else start_tilt_deg
        for name, value in (("noise_pos_mm", noise_pos_mm), ("noise_ang_deg", noise_ang_deg),
                            ("start_speed_mps", start_speed_mps), ("start_tilt_deg", start_tilt_deg)):
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name}: must be a finite number >= 0 (got {value})")
        self.plant, self.trim, self.vehicle = hover(params)
        self.task, self.box_m, self.target_range_m = task, box_m, target_range_m
        self.window = samples_per_cycle(params)
        self.max_ticks = round(duration_s / self.plant.dt)
        self.noise_scale = jnp.array([noise_pos_mm * 1e-3] * 3 + [math.radians(noise_ang_deg)] * 3)
        self.start_speed, self.start_tilt = start_speed_mps, math.radians(start_tilt_deg)
        lim = self.plant.limits
        self.low = Command(jnp.full(2, lim.k_min), jnp.full(2, -lim.psi0_max), jnp.asarray(-lim.beta_max))
        self.high = Command(jnp.full(2, lim.k_max), jnp.full(2, lim.psi0_max), jnp.asarray(lim.beta_max))

    def command(self, action) -> Command:
        """[-1, 1]^5 -> Command: 0 is the trim, -1 / +1 the limits below / above it."""
        a = jnp.clip(jnp.asarray(action, float), -1.0, 1.0)
        parts = Command(a[:2], a[2:4], a[4])
        return jax.tree_util.tree_map(lambda x, lo, trim, hi: trim + jnp.where(x < 0, trim - lo, hi - trim) * x,
                                      parts, self.low, self.trim, self.high)

    def _measure(self, flight: FlightState, key, index):
        m = measure(flight.vehicle, jax.random.normal(key, (6,)) * self.noise_scale, index * self.plant.dt)
        return jnp.concatenate([m.position, m.angles])

    def _observe(self, s: EnvState):
        w, T = self.window, self.window * self.plant.dt
        past, now = s.history[:w].mean(axis=0), s.history[w:].mean(axis=0)
        rates = (now - past) / T
        rates = rates.at[3:].set(jnp.angle(jnp.exp(1j * (now[3:] - past[3:]))) / T)  # yaw wraps
        return jnp.concatenate([s.target - now[:3], now[3:], rates, s.target])

    def _start(self, key) -> VehicleState:
        """The trimmed hover, kicked: a velocity and tilt drawn uniformly within the start ranges."""
        speed_key, tilt_key = jax.random.split(key)
        body = self.vehicle.body
        kick = jax.random.uniform(speed_key, (3,), minval=-1.0, maxval=1.0) * self.start_speed
        tilt = jax.random.uniform(tilt_key, (2,), minval=-1.0, maxval=1.0) * self.start_tilt
        roll, pitch, yaw = euler_zxy(body.attitude)
        attitude = quaternion_zxy(roll + tilt[0], pitch + tilt[1], yaw)
        return self.vehicle._replace(body=body._replace(velocity=body.velocity + kick, attitude=attitude))

    def reset(self, key) -> tuple[EnvState, jnp.ndarray]:
        target_key, start_key, noise_key, key = jax.random.split(key, 4)
        if self.task == "hover":
            target = jnp.zeros(3)
        else:
            target = jax.random.uniform(target_key, (3,), minval=-self.target_range_m, maxval=self.target_range_m)
        flight = FlightState(self._start(start_key), self.trim, jnp.asarray(CRASH_NONE))
        first = self._measure(flight, noise_key, 0)
        history = jnp.tile(first, (2 * self.window, 1))
        s = EnvState(self.plant, flight, jnp.zeros((), int), target, history, key, jnp.asarray(False))
        return s, self._observe(s)

    def step(self, s: EnvState, action):
        noise_key, key = jax.random.split(s.key)
        flight = s.flight._replace(controller=self.command(action))
        zero = jnp.zeros(6)
        flight, _ = tick(s.plant, Direct(), flight, s.tick.astype(float), s.target, jnp.zeros(()), zero)
        index = s.tick + 1
        history = jnp.concatenate([s.history[1:], self._measure(flight, noise_key, index)[None]])
        position = flight.vehicle.body.position
        error = jnp.linalg.norm(s.target - position)
        outside = jnp.any(jnp.abs(position) > self.box_m)
        terminated = (flight.crash != CRASH_NONE) | outside
        truncated = (index >= self.max_ticks) & ~terminated
        a = jnp.clip(jnp.asarray(action, float), -1.0, 1.0)
        reward = 1.0 - (error / POSITION_SCALE) ** 2 - 0.01 * jnp.sum(a**2)
        new = EnvState(s.plant, flight, index, s.target, history, key, terminated | truncated)
        return new, self._observe(new), reward, terminated, truncated

    def vector_step(self, s: EnvState, action):
        """:meth:`step` over a batch, resetting (on this call, ignoring its action) each one done before.

        The resets are computed only on the ticks where some environment needs one; the step is
        outside the branch, so that the program holds one copy of the control tick (half the compile)."""
        stepped = jax.vmap(self.step)(s, action)

        def with_resets(stepped):
            def one(si, stepped_i):
                fresh_state, fresh_obs = self.reset(si.key)
                fresh = (fresh_state, fresh_obs, jnp.zeros(()), jnp.asarray(False), jnp.asarray(False))
                return jax.tree_util.tree_map(lambda a, b: jnp.where(si.done, a, b), fresh, stepped_i)

            return jax.vmap(one)(s, stepped)

        return jax.lax.cond(jnp.any(s.done), with_resets, lambda stepped: stepped, stepped)


# --------------------------------------------------------------------------- Gymnasium


def _spaces():
    bound = 1e6  # finite, far beyond anything a flight inside its box shows
    return (spaces.Box(-bound, bound, (OBS_SIZE,), np.float64), spaces.Box(-1.0, 1.0, (ACT_SIZE,), np.float32))


def _seed_key(seed):
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    return jax.random.PRNGKey(seed)


def _flight_env(params, task, kw) -> FlightEnv:
    return FlightEnv(params if params is not None else load_params(), task, **kw)


class GymEnv(gym.Env):
    """One wingbeat flight as a Gymnasium environment: one step is one 100 Hz control tick."""

    metadata = {"render_modes": []}

    def __init__(self, params=None, task: str = "hover", **kw: Any):
        self.env = _flight_env(params, task, kw)
        # one flight, not vmapped: the paired layout steps it about twice as fast (Plant.paired_wings)
        self.env.plant = dataclasses.replace(self.env.plant, paired_wings=True)
        self.observation_space, self.action_space = _spaces()
        self._reset = jax.jit(self.env.reset)
        self._step = jax.jit(self.env.step)
        self._key = _seed_key(None)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._key = jax.random.PRNGKey(seed)
        self._key, key = jax.random.split(self._key)
        self.state, obs = self._reset(key)
        return np.asarray(obs), {"target": np.asarray(self.state.target)}

    def step(self, action):
        self.state, obs, reward, terminated, truncated = self._step(self.state, np.asarray(action, float))
        return (np.asarray(obs), float(reward), bool(terminated), bool(truncated),
                {"position": np.asarray(self.state.flight.vehicle.body.position)})


class GymVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` flights stepped together by one vmapped, compiled call (next-step autoreset)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, params=None, task: str = "hover", **kw: Any):
        self.env = _flight_env(params, task, kw)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._reset = jax.jit(jax.vmap(self.env.reset))
        self._step = jax.jit(self.env.vector_step)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.state, obs = self._reset(jax.random.split(_seed_key(seed), self.num_envs))
        return np.asarray(obs), {}

    def step(self, actions):
        self.state, obs, reward, terminated, truncated = self._step(self.state, np.asarray(actions, float))
        return np.asarray(obs), np.asarray(reward), np.asarray(terminated), np.asarray(truncated), {}


def hover_env(**kw) -> GymEnv:
    return GymEnv(task="hover", **kw)


def target_seek_env(**kw) -> GymEnv:
    kw.setdefault("duration_s", 6.0)
    return GymEnv(task="target-seek", **kw)


def hover_vector_env(num_envs: int, **kw) -> GymVectorEnv:
    return GymVectorEnv(num_envs, task="hover", **kw)


def target_seek_vector_env(num_envs: int, **kw) -> GymVectorEnv:
    kw.setdefault("duration_s", 6.0)
    return GymVectorEnv(num_envs, task="target-seek", **kw)
