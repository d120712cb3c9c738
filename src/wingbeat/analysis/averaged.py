"""A stroke-averaged vehicle: the 6-DOF body driven by the wings' periodic mean wrench (fast, smooth).

The flapping model resolves every stroke (hundreds of stiff wing steps per 40 ms cycle).  Here the
body (Eqs 32-33, ``body.newton_euler``) feels instead each wing's cycle-mean force and moment
(Eqs 34-35) at its periodic pitch state (Eq 29) for the joint setting it has *now*, with the
actuator lags of Fig 12 solved exactly as in the full model.  The wing wrench comes from
:class:`WrenchMap`: the left wing's degree-2 harmonics in beta (``authority.wing_harmonics``,
exact in beta) tabulated over (k_rot, psi_0) and interpolated bilinearly (uniform in 1/k_rot,
where the lift curves most, and in psi_0); the right wing mirrors the left.  One constant wrench,
``offset``, is added so that the averaged vehicle hovers at the full model's trim: it is what the
25 Hz shaking of the body rectifies into the world-frame means (3.5 % of the weight in lift for
mahjoubi2012), which a still body cannot see.

It runs the plug-in controllers of :mod:`wingbeat.sim.plant` unchanged (Command, Measurement,
Reference, Inputs, Record), batched with ``vmap`` and differentiable.  Not to be trusted where
the stroke-averaging assumption fails: body rates or actuator lags comparable with the stroke
frequency, stroke-synchronous control, the in-stroke position ripple (about a millimetre), and
states far from hover, where the rectification offset differs from its hover value (see
docs/reproduction.md, "Control authority and the averaged model").
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from ..control.protocol import Reference
from ..params import Params
from ..physics.body import BodyModel, BodyState, euler_zxy, newton_euler, rotation_matrix
from ..physics.vehicle import Command, VehicleState
from ..sim.plant import (CRASH_NONE, NO_IMPULSE, FlightState, Impulse, Inputs, Limits, Record, _controller_step,
                         _crash_code, clip_command, flight_state, measure)
from ..sim.scenarios import flight_inputs, impulse, paper_controller
from ..sim.trim import flight_setup, plant, hover_command
from .authority import (MIRROR, WRENCH, harmonic_basis, scales, trim_inputs, wing_steps, wing_table,
                        wrench as exact_wrench)

MAP_SHAPE = (33, 25)  # (k_rot, psi_0) nodes: bilinear error at the cell centres below 4e-4 of the weight


class WrenchMap(NamedTuple):
    """The left wing's cycle-mean wrench harmonics on a grid uniform in 1/k_rot and in psi_0."""

    inv_k: jnp.ndarray    # (nk,) 1/k_rot at the nodes, increasing [rad/(N m)]
    psi_0: jnp.ndarray    # (np,) [rad], increasing
    table: jnp.ndarray    # (nk, np, 6, 5): coefficients of authority.harmonic_basis(beta) at the nodes
    offset: jnp.ndarray   # (6,) body-frame wrench added to both wings' total (the hover rectification)


def _cell(nodes, x):
    """Index of the cell of uniform ``nodes`` holding x (clipped into the grid) and the fraction across it."""
    n = nodes.shape[0]
    pos = jnp.clip((x - nodes[0]) / (nodes[1] - nodes[0]), 0.0, n - 1.0)
    i = jnp.minimum(jnp.floor(pos), n - 2).astype(int)
    return i, pos - i


def wing_coefficients(m: WrenchMap, k_rot, psi_0):
    """Bilinear interpolation of the left wing's harmonics (6, 5) at one joint setting."""
    i, a = _cell(m.inv_k, 1.0 / k_rot)
    j, b = _cell(m.psi_0, psi_0)
    t = m.table
    return (1 - a) * ((1 - b) * t[i, j] + b * t[i, j + 1]) + a * ((1 - b) * t[i + 1, j] + b * t[i + 1, j + 1])


def mean_wrench(m: WrenchMap, k_rot, psi_0, beta):
    """Both wings' cycle-mean body wrench (6,) plus the offset: inputs (k_L, k_R), (psi0_L, psi0_R), beta."""
    coeffs = wing_coefficients(m, k_rot[0], psi_0[0]) + MIRROR[:, None] * wing_coefficients(m, k_rot[1], psi_0[1])
    return coeffs @ harmonic_basis(beta) + m.offset


def wrench_map(params: Params, shape=MAP_SHAPE) -> WrenchMap:
    """Tabulate the map over the actuator box and set the offset that trims it at the full model's hover
    (computed once per process and parameters, about a second)."""
    return _wrench_map(params.model_dump_json(), tuple(shape))


@lru_cache(maxsize=4)
def _wrench_map(params_json: str, shape) -> WrenchMap:
    params = Params.model_validate_json(params_json)
    setup = flight_setup(params)
    c, n = params.controller, params.numerics
    inv_k = np.linspace(1 / c.k_max, 1 / c.k_min, shape[0])
    psi = np.radians(np.linspace(-c.psi0_max_deg, c.psi0_max_deg, shape[1]))
    table = wing_table(setup.vehicle, 1 / inv_k, psi, wing_steps(setup), n.max_cycles, n.periodic_tol)
    m = WrenchMap(jnp.asarray(inv_k), jnp.asarray(psi), jnp.asarray(table), jnp.zeros(6))
    u = trim_inputs(setup.trim)
    hover = np.array([0.0, 0.0, params.weight, 0.0, 0.0, 0.0])
    offset = hover - np.asarray(mean_wrench(m, u[:2], u[2:4], u[4]))
    return m._replace(offset=jnp.asarray(offset))


def map_error(params: Params, shape=MAP_SHAPE) -> dict:
    """Interpolation error of the map at the centres of its cells, against the exact harmonics.

    Largest |error| of each wrench component over the cells, for the wrench of one wing at beta = 0
    and at +-beta_max, in units of the weight (forces) and weight x R_0 (moments)."""
    s = flight_setup(params)
    m = wrench_map(params, shape)
    n = params.numerics
    k_mid = 1 / (0.5 * (m.inv_k[1:] + m.inv_k[:-1]))
    psi_mid = 0.5 * (m.psi_0[1:] + m.psi_0[:-1])
    exact = wing_table(s.vehicle, np.asarray(k_mid), np.asarray(psi_mid), wing_steps(s), n.max_cycles, n.periodic_tol)
    kk, pp = np.meshgrid(np.asarray(k_mid), np.asarray(psi_mid), indexing="ij")
    approx = np.asarray(jax.vmap(lambda k, p: wing_coefficients(m, k, p))(kk.ravel(), pp.ravel())).reshape(exact.shape)
    beta_max = np.radians(params.controller.beta_max_deg)
    h = harmonic_basis(np.array([-beta_max, 0.0, beta_max]))  # (3, 5)
    err = np.abs(np.einsum("ijwh,bh->ijbw", approx - exact, h)).max(axis=(0, 1, 2)) / scales(params)[1]
    return dict(zip(WRENCH, err.tolist()))


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class AveragedPlant:
    """The averaged vehicle, its actuator limits and lags, and its step (a pytree: differentiable)."""

    body: BodyModel
    map: WrenchMap
    limits: Limits
    beta_rate: float   # actuator-lag crossovers of Fig 12 [rad/s]
    k_rate: float
    psi0_rate: float
    dt: float              # control period [s]
    crash_cos_tilt: float
    steps_per_tick: int = dataclasses.field(metadata={"static": True})  # RK4 steps of the body per tick


def averaged_plant(params: Params, setup=None, steps_per_tick: int = 1) -> AveragedPlant:
    """The averaged counterpart of ``flight.plant(setup)``: same body, limits, lags and control period."""
    s = flight_setup(params) if setup is None else setup
    full = plant(s)
    vm = s.vehicle
    return AveragedPlant(vm.body, wrench_map(params), full.limits, vm.beta_rate, vm.k_rate, vm.psi0_rate,
                         full.dt, full.crash_cos_tilt, steps_per_tick)


def hover_state(setup, start=(0.0, 0.0, 0.0)) -> VehicleState:
    """At rest and level at ``start``, facing +x, the actuators at the hover trim (no wing pitch state)."""
    t = setup.trim
    body = BodyState(jnp.asarray(start, float), jnp.zeros(3), jnp.array([1.0, 0.0, 0.0, 0.0]), jnp.zeros(3))
    two = jnp.ones(2)
    return VehicleState(body, jnp.zeros(2), jnp.zeros(2), t.k_rot * two, t.psi_0 * two, jnp.asarray(t.beta))


def _step(plant: AveragedPlant, body, act, w0, cmd: Command, h, ext_force, ext_torque):
    """One RK4 step of the body under the mean wrench of the lagged actuators (exact lags).

    The wrench depends on the actuators alone, not on the body: it is looked up twice per step, half
    way (RK4's two middle stages share it) and at the end, which is the next step's start (``w0``,
    carried).  Returns the body, the actuators and the wrench at the step's end."""
    k0, p0, b0 = act

    def actuators(sigma):
        def toward(x, target, rate):
            return target + (x - target) * jnp.exp(-rate * sigma)
        return toward(k0, cmd.k_rot, plant.k_rate), toward(p0, cmd.psi_0, plant.psi0_rate), toward(b0, cmd.beta,
                                                                                                  plant.beta_rate)

    def f(b, w):
        return newton_euler(plant.body, b[1], b[2], b[3], [w[i] + ext_force[i] for i in range(3)],
                            [w[3 + i] + ext_torque[i] for i in range(3)])

    def axpy(a, x, y):
        return jax.tree_util.tree_map(lambda xi, yi: yi + a * xi, x, y)

    mid, end = actuators(0.5 * h), actuators(h)
    w1, w2 = mean_wrench(plant.map, *mid), mean_wrench(plant.map, *end)
    k1 = f(body, w0)
    k2 = f(axpy(0.5 * h, k1, body), w1)
    k3 = f(axpy(0.5 * h, k2, body), w1)
    k4 = f(axpy(h, k3, body), w2)
    new = jax.tree_util.tree_map(lambda y, a, b, c, d: y + h / 6 * (a + 2 * b + 2 * c + d), body, k1, k2, k3, k4)
    q = jnp.stack(new[2])
    return (new[0], new[1], tuple(q / jnp.linalg.norm(q)), new[3]), end, w2


def tick(plant: AveragedPlant, controller, flight: FlightState, wrench, index, target, pitch_ref, noise,
         impulse: Impulse = NO_IMPULSE) -> tuple[tuple[FlightState, jnp.ndarray], Record]:
    """One control tick of the averaged vehicle, as ``plant.tick`` does it for the full one.

    ``wrench`` is the mean wrench at the tick's start (the last tick's end); it is returned with the
    flight for the next tick."""
    h = plant.dt / plant.steps_per_tick
    state, crash = flight.vehicle, flight.crash
    m = measure(state, noise, index * plant.dt)
    ctrl, cmd = _controller_step(controller, flight.controller, m, Reference(target, pitch_ref))
    cmd = clip_command(plant.limits, cmd)
    t = index * plant.dt + jnp.arange(plant.steps_per_tick) * h
    overlap = jnp.clip(jnp.minimum(t + h, impulse.start + impulse.duration)
                       - jnp.maximum(t, impulse.start), 0.0, h) / h

    b = state.body
    body = (tuple(b.position), tuple(b.velocity), tuple(b.attitude), tuple(b.rates))
    act = (state.k_rot, state.psi_0, state.beta)
    w = wrench
    for i in range(plant.steps_per_tick):  # unrolled: steps_per_tick is small
        body, act, w = _step(plant, body, act, w, cmd, h, tuple(overlap[i] * impulse.force),
                             tuple(overlap[i] * impulse.torque))
    k_rot, psi_0, beta = act
    new = state._replace(body=BodyState(*(jnp.stack(part) for part in body)), k_rot=k_rot, psi_0=psi_0, beta=beta)
    diagnostics = controller.diagnostics(ctrl) if hasattr(controller, "diagnostics") else {}
    rec = Record(position=b.position, velocity=rotation_matrix(b.attitude) @ b.velocity,
                 angles=jnp.stack(euler_zxy(b.attitude)), rates=b.rates, beta=state.beta, k_rot=state.k_rot,
                 psi_0=state.psi_0, command_k_rot=cmd.k_rot, command_psi_0=cmd.psi_0, command_beta=cmd.beta,
                 measured_position=m.position, measured_angles=m.angles, wind=jnp.zeros(3), crash=crash,
                 diagnostics=diagnostics)  # still air: the averaged wrench has no airspeed in it
    crash = jnp.where(crash == CRASH_NONE, _crash_code(plant, new), crash)
    new, w = jax.tree_util.tree_map(lambda a, b_: jnp.where(crash == CRASH_NONE, a, b_), (new, w), (state, wrench))
    return (FlightState(new, ctrl, crash), w), rec


def rollout_averaged(plant: AveragedPlant, controller, initial: FlightState, inputs: Inputs,
                     impulse: Impulse = NO_IMPULSE) -> Record:
    """``plant.rollout`` on the averaged vehicle: one Record per tick, jit/vmap/grad as there."""
    def body(carry, xs):
        return tick(plant, controller, *carry, *xs, impulse)
    n = inputs.pitch_ref.shape[0]
    v = initial.vehicle
    start = (initial, mean_wrench(plant.map, v.k_rot, v.psi_0, v.beta))
    _, records = lax.scan(body, start, (jnp.arange(n, dtype=float), inputs.target, inputs.pitch_ref, inputs.noise))
    return records


def _fly(plant, controller, vehicle, trim, inputs, impulse):
    return rollout_averaged(plant, controller, flight_state(controller, vehicle, trim, vehicle.body.position), inputs, impulse)


_fly_jit = jax.jit(_fly)
_fly_batch_jit = jax.jit(jax.vmap(_fly, in_axes=(None, None, None, None, 0, 0)))


def fly_averaged(params: Params, scenarios, controller=None, setup=None) -> Record:
    """Section 7 experiments (a Scenario or a list of them, one length) on the averaged vehicle.

    Starts at rest at the origin, the actuators at the full model's trim; a list runs batched.
    Returns numpy Records (a leading flight axis for a list)."""
    s = flight_setup(params) if setup is None else setup
    ctrl = paper_controller(s) if controller is None else controller
    plant = averaged_plant(params, s)
    args = (plant, ctrl, hover_state(s), hover_command(s))
    if isinstance(scenarios, (list, tuple)):
        stack = lambda items: jax.tree_util.tree_map(lambda *a: np.stack(a), *items)  # noqa: E731
        return _fly_batch_jit(*args, stack([flight_inputs(s, sc) for sc in scenarios]),
                              stack([impulse(sc) for sc in scenarios])).numpy()
    return _fly_jit(*args, flight_inputs(s, scenarios), impulse(scenarios)).numpy()


def exact_mean_wrench(params: Params, u, setup=None):
    """The exact (untabulated) cycle-mean wrench at inputs u, with the map's offset: for checks."""
    s = flight_setup(params) if setup is None else setup
    return np.asarray(exact_wrench(s.vehicle, jnp.asarray(u, float), wing_steps(s))) + np.asarray(wrench_map(params).offset)
