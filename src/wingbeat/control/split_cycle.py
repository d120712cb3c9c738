"""The split-cycle (SC) baseline: passive joints, each wing's stroke shaped (``--controller split-cycle``).

The paper's conclusion compares tunable impedance with "ad hoc" split-cycle control (Doman,
Oppenheimer & Sigthorsson 2010).  This is that scheme on the same vehicle and aerodynamics: the
joints are passive and fixed (``split_cycle.k_rot``, set point 0), as on flexure-hinged vehicles,
and each wing has its own stroke actuator giving it the split-cycle waveform of
``wing.split_phase``.  Its five inputs mirror TI's, in this order everywhere:

    u = (amplitude left, amplitude right, split left, split right, beta)

with altitude through the common amplitude, roll through the differential amplitude, yaw through
the differential split, forward thrust through the common split (a faster downstroke, split < 0.5,
thrusts forwards) and pitch through beta.

The controller is the full-authority cascade of :mod:`wingbeat.control.full_authority` (the same position,
roll-to-steer and attitude loops, observer and gains), so that the two schemes differ only in what
they actuate: its allocation inverts the Jacobian of the stroke-averaged wrench (F_x, F_z, M_x, M_y,
M_z) with respect to u at the SC hover trim, clipped to the actuator box (the integrators hold
while clipped).  The Jacobian comes from ``jax.jacfwd`` through each wing's periodic state, as
:mod:`wingbeat.analysis.authority` does for TI; it is linear where the TI allocation inverts the averaged
map exactly (docs/reproduction.md, "TI against SC").
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import cache
from ..analysis.authority import harmonic_basis, wing_harmonics, wing_steps
from ..params import Params
from ..physics.vehicle import LEFT, RIGHT, Command, VehicleModel
from ..sim.scenario_config import make_scenario
from ..sim.scenarios import fly_batch
from ..sim.trim import flight_setup
from .full_authority import (CHANNELS, FullAuthority, FullAuthorityGains, directions, grid_search, hover_roll,
                             roll_scores, seek_scores)
from .protocol import samples_per_cycle

INPUTS = ("amplitude_left", "amplitude_right", "split_left", "split_right", "beta")
INPUT_UNITS = ("rad", "rad", "1", "1", "rad")


def with_stroke(vm: VehicleModel, amplitude, split) -> VehicleModel:
    """The vehicle with its wing model on one split-cycle stroke (traceable)."""
    return vm._replace(wing=vm.wing._replace(phi_0=amplitude, split=split))


def wrench(vm: VehicleModel, k_rot, u, steps: int, max_cycles: int = 60, tol: float = 1e-9):
    """Both wings' cycle-mean body wrench (6,) of the SC vehicle at inputs u (module docstring)."""
    left = wing_harmonics(with_stroke(vm, u[0], u[2]), LEFT, k_rot, 0.0, steps, max_cycles, tol)
    right = wing_harmonics(with_stroke(vm, u[1], u[3]), RIGHT, k_rot, 0.0, steps, max_cycles, tol)
    return (left + right) @ harmonic_basis(u[4])


def trim_inputs(trim) -> np.ndarray:
    """The five SC inputs of a split-cycle setup's hover trim (``flight.Trim``)."""
    return np.array([trim.amplitude, trim.amplitude, trim.split, trim.split, trim.beta])


def jacobian(params: Params, setup=None) -> tuple[np.ndarray, np.ndarray]:
    """The trim inputs u0 (5,) and d(F_x, F_z, M_x, M_y, M_z) / du there (5, 5); cached on disk."""
    s = flight_setup(params, "split-cycle") if setup is None else setup
    u0 = trim_inputs(s.trim)
    name = cache.key("split-cycle-jacobian", params.model_key(), u0.tolist(), wing_steps(s))
    stored = cache.load("authority", name)
    if stored is not None:
        return u0, np.asarray(stored, float)
    n = params.numerics

    def channels(u):
        return wrench(s.vehicle, params.split_cycle.k_rot, u, wing_steps(s), n.max_cycles, n.periodic_tol)[np.array(CHANNELS)]

    jac = np.asarray(jax.jit(jax.jacfwd(channels))(jnp.asarray(u0)))
    cache.store("authority", name, jac.tolist())
    return u0, jac


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class SplitCycle(FullAuthority):
    """The full-authority cascade on the SC actuators: only the allocation differs (module docstring)."""

    k_rot: float = 0.0               # the passive joints' stiffness [N m/rad]
    u_trim: jnp.ndarray = None       # (5,) inputs at the hover trim
    hover: jnp.ndarray = None        # (5,) (F_x, F_z, M_x, M_y, M_z) there: the weight carried
    jac_inverse: jnp.ndarray = None  # (5, 5) inverse of the wrench Jacobian at the trim
    jac: jnp.ndarray = None

    name = "split-cycle"
    scheme = "split-cycle"  # flown on flight.setup(params, scheme="split-cycle")

    def inputs(self, trim: Command):
        return jnp.concatenate([jnp.asarray(trim.amplitude, float), jnp.asarray(trim.split, float),
                                jnp.asarray(trim.beta, float)[None]])

    def allocate(self, u, wanted):
        target = self.u_trim + self.jac_inverse @ (wanted - self.hover)
        clipped = jnp.clip(target, self.lower, self.upper)
        return clipped, jnp.any(jnp.abs(clipped - target) > 1e-12)

    def channels(self, u):
        return self.hover + self.jac @ (u - self.u_trim)

    def command(self, u) -> Command:
        return Command(jnp.full(2, self.k_rot), jnp.zeros(2), u[4], u[:2], u[2:4])


# the full-authority defaults with the three tuned gains of `python -m wingbeat.control.split_cycle` (:func:`tune`)
GAINS = FullAuthorityGains(roll_wn=18.0, roll_zeta=1.0, lat_wn=0.8)


def split_cycle_controller(params: Params, gains: FullAuthorityGains | None = None) -> SplitCycle:
    """The SC controller for these parameters (the factory ``--controller split-cycle`` calls)."""
    c, b, sc = params.controller, params.body, params.split_cycle
    s = flight_setup(params, "split-cycle")
    u0, jac = jacobian(params, s)
    beta = math.radians(c.beta_max_deg)
    lower = np.array([*[math.radians(sc.amplitude_min_deg)] * 2, sc.split_min, sc.split_min, -beta])
    upper = np.array([*[math.radians(sc.amplitude_max_deg)] * 2, sc.split_max, sc.split_max, beta])
    hover = np.array([0.0, params.weight, 0.0, 0.0, 0.0])
    return SplitCycle(gains or GAINS, None, b.m_body, params.environment.g, b.b_v,
                      jnp.asarray(b.inertia_diagonal), b.b_omega, b.R_0, b.R_0, jnp.asarray(lower),
                      jnp.asarray(upper), 1.0 / c.rate_hz, samples_per_cycle(params) * c.average_cycles,
                      sc.k_rot, jnp.asarray(u0), jnp.asarray(hover), jnp.asarray(np.linalg.inv(jac)), jnp.asarray(jac))


TUNING_GRID = {"roll_wn": (10.0, 14.0, 18.0), "roll_zeta": (0.6, 0.8, 1.0), "lat_wn": (0.8, 1.0)}


def tune(params: Params, grid: dict | None = None, base: FullAuthorityGains | None = None,
         log=print) -> tuple[FullAuthorityGains, list]:
    """The full-authority controller's tuning (``full_authority.tune``: the same score, a grid of the
    same size over the same three gains), each point flown on the *full* model, for want of a
    split-cycle averaged model: the 26-direction target seek at 1.2 m and the 2 deg hover roll.
    Deterministic; one batched, compiled call per grid point."""
    s = flight_setup(params, "split-cycle")
    targets = directions()
    scenarios = [make_scenario(name="target-seek", target_m=tuple(x), duration_s=7.0) for x in targets]
    dt = 1.0 / params.controller.rate_hz

    def evaluate(gains):
        controller = split_cycle_controller(params, gains)
        return (seek_scores(fly_batch(s, scenarios, controller=controller), targets, dt),
                roll_scores(hover_roll(params, controller), dt))

    # the grid replaces the tuned gains of the full-authority defaults
    return grid_search(TUNING_GRID if grid is None else grid, FullAuthorityGains() if base is None else base, evaluate, log)


__all__ = ["INPUTS", "INPUT_UNITS", "SplitCycle", "split_cycle_controller", "wrench", "jacobian", "trim_inputs", "with_stroke",
           "tune", "TUNING_GRID"]


if __name__ == "__main__":  # python -m wingbeat.control.split_cycle: the tuning, reproduced
    import time

    from ..params import load_params

    begin = time.perf_counter()
    best, _ = tune(load_params())
    print(f"best: {', '.join(f'{k}={getattr(best, k)}' for k in TUNING_GRID)} ({time.perf_counter() - begin:.0f} s)")
