"""Passive wing-pitch dynamics and its periodic steady state (Section 4.1, Eqs 22 and 27-31).

For a stroke phi = phi_0 cos(omega t) (+ beta, Eq 37), or the split-cycle waveform of
:func:`split_phase` that contains it, and a joint (k_rot, psi_0) the pitch obeys

    J_psi psi'' + b_psi psi' + k_rot (psi - psi_0) - z_CoP F_N(psi, psi', phi') = 0      (Eq 29)

integrated with fixed-step classical RK4 inside ``lax.scan``; the cycle integrals of lift and
thrust ride along as extra states, so cycle averages are as accurate as the pitch itself.  The
periodic steady state is reached by running whole stroke cycles until one cycle changes the state
(psi, psi'/omega) by less than ``numerics.periodic_tol`` (a ``lax.while_loop``, so it batches with
``vmap``).  :func:`cycle_average` wraps the same iteration in ``lax.custom_root`` so that forward
and reverse-mode derivatives come from the implicit function theorem.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .aero import DICKINSON_CN_SLOPE, AddedMass, AeroForm, WingForces, added_mass_forces, wing_forces
from ..cache import use_compilation_cache
from ..params import Params
from .planform import Planform, blade_element_constants

# Every program the package compiles evaluates a wing (a cycle average, a flight: physics/vehicle.py imports
# this module), so JAX's persistent compilation cache is switched on here, whatever the entry point.
use_compilation_cache()


class WingModel(NamedTuple):
    """Dimensional constants of one wing and its stroke (a pytree: every field may be traced)."""

    K_trs: float      # 0.0442 rho R_W^4 [kg m]: F_N,trs = K_trs C_N phi'^2 (Eq 23)
    K_rot: float      # 0.0595 rho R_W^4 [kg m]: F_N,rot = K_rot alpha' phi' (Eq 25)
    z_cop: float      # z_CoP [m] (Eq 27)
    J: float          # J_psi [kg m^2]
    b: float          # b_psi [N m s]
    C_N_max: float
    C_T_max: float
    C_T_cutoff: float  # [rad]
    phi_0: float      # stroke amplitude [rad]
    omega: float      # stroke angular frequency [rad/s]
    split: float = 0.5  # split cycle: the downstroke's fraction of the period (0.5: the sinusoid of Eq 22)
    form: AeroForm | None = None  # aero.model and aero.added_mass; None: the paper's form (Eqs 18-20, no added mass)


WING_PARAMETERS = ("environment.rho", "wing.R_W", "wing.J_psi", "wing.b_psi", "wing.cop_chord_fraction",
                   "aero.C_N_max", "aero.C_T_max", "aero.C_T_cutoff_deg", "aero.C_rot", "stroke.phi_0_deg",
                   "stroke.frequency_hz", "stroke.split_cycle")  # the float parameters a WingModel is made of


def wing_model(params: Params, values: dict | None = None, switchable: bool = False) -> WingModel:
    """Blade-element integration of the configured planform, scaled by rho and R_W^4 (Eqs 23-27).

    ``values`` replaces parameters of :data:`WING_PARAMETERS` by dotted name; they may be JAX values
    (traced), so that derivatives reach them, and are not validated.  ``switchable`` gives the paper's
    form too as an :class:`~wingbeat.physics.aero.AeroForm` (weight 0, no added mass), the structure
    every other form has: one compiled program for all (it agrees with the paper's own to rounding).
    """
    values = values or {}

    def get(dotted: str):
        section, name = dotted.split(".")
        return values[dotted] if dotted in values else getattr(getattr(params, section), name)

    deg = math.pi / 180
    planform = Planform.from_wing(params.wing)
    dickinson = params.aero.model == "dickinson1999"
    c_rot = params.aero.rotational_coefficient if dickinson else get("aero.C_rot")
    const = blade_element_constants(planform, c_rot, get("wing.cop_chord_fraction"))
    scale = get("environment.rho") * get("wing.R_W")**4
    form = None
    if switchable or dickinson or params.aero.added_mass:
        rho_r4, r = scale, get("wing.R_W")  # the span integrals of added_mass_forces, c and r divided by R_W
        added_mass = (AddedMass(force=math.pi / 4 * rho_r4 * planform.moment(2, 1),
                                force_pitch=math.pi / 8 * rho_r4 * planform.moment(3, 0),
                                moment=math.pi / 8 * rho_r4 * r * planform.moment(3, 1),
                                inertia=9 * math.pi / 128 * rho_r4 * r * planform.moment(4, 0))
                      if params.aero.added_mass else AddedMass(0.0, 0.0, 0.0, 0.0))
        form = AeroForm(1.0 if dickinson else 0.0, added_mass)
    return WingModel(
        K_trs=const.translational * scale,
        K_rot=const.rotational * scale,
        z_cop=const.z_cop * get("wing.R_W"),
        J=get("wing.J_psi"),
        b=get("wing.b_psi"),
        C_N_max=get("aero.C_N_max"),
        C_T_max=get("aero.C_T_max"),
        C_T_cutoff=get("aero.C_T_cutoff_deg") * deg,
        phi_0=get("stroke.phi_0_deg") * deg,
        omega=2 * math.pi * get("stroke.frequency_hz"),
        split=get("stroke.split_cycle"),
        form=form,
    )


RK4_STABLE_STEP = 2.5  # |h lambda| kept below this; RK4's stability region reaches 2.785 on the real axis


def stable_steps(model: WingModel, k_max: float, requested: int) -> int:
    """Steps per cycle for fixed-step RK4: at least ``requested`` and stable for every k_rot <= k_max.

    A light wing makes Eq 29 stiff.  Its linearisation about psi = 0 at peak stroke rate has the
    eigenvalues of [[0, 1], [-(k + k_aero) / J, -(b + b_aero) / J]], with k_aero = z_CoP K_trs C_N
    phi'^2 and b_aero = z_CoP K_rot |phi'|.  |lambda| is largest at one end of the stiffness range
    (overdamped: k = 0, lambda -> -(b + b_aero) / J; underdamped: k = k_max), so both ends are
    checked.  The count is rounded up to a multiple of 4 so that 100 Hz control ticks fall on steps.
    Dickinson's coefficients take their C_N's steepest slope for C_N,max; added mass adds its pitch
    inertia to J and its moment's term in phi' psi' to the damping.
    """
    rate = model.phi_0 * model.omega * 0.5 / min(model.split, 1.0 - model.split)  # the faster half-stroke's peak
    form = model.form
    slope = model.C_N_max if form is None else (1 - form.dickinson) * model.C_N_max + form.dickinson * DICKINSON_CN_SLOPE
    k_aero = model.z_cop * model.K_trs * slope * rate**2
    b_tot = model.b + model.z_cop * model.K_rot * rate
    J = model.J
    if form is not None:
        J, b_tot = J + form.added_mass.inertia, b_tot + form.added_mass.moment * rate
    lam = max(np.abs(np.linalg.eigvals(np.array([[0.0, 1.0], [-(k + k_aero) / J, -b_tot / J]]))).max()
              for k in (0.0, k_max))
    needed = math.ceil(2 * math.pi / model.omega * lam / RK4_STABLE_STEP)
    return max(requested, 4 * math.ceil(needed / 4))


def split_phase(theta, split):
    """The split-cycle waveform's phase: phi = amplitude cos(theta_w) (docs/conventions.md, "Stroke waveforms").

    Within each period of theta = omega t the downstroke (the half-stroke the cycle starts with: phi
    falling from +amplitude, the wing sweeping backwards; theta_w from 0 to pi) takes the fraction
    ``split`` and the upstroke (theta_w from pi to 2 pi) the rest, each half a cosine (Doman,
    Oppenheimer & Sigthorsson 2010): phi is continuous and phi' is zero at both reversals.  Returns
    theta_w, d theta_w / d theta and d theta_w / d split.

    theta_w is written theta + (warped - r), r being theta modulo 2 pi, so that split = 0.5 gives
    theta_w = theta and rate 1 exactly: the sinusoid of Eq 22 to the last bit.
    """
    two_pi = 2 * jnp.pi
    r = theta - two_pi * jnp.floor(theta / two_pi)
    up = 1.0 - split
    down = r < two_pi * split
    rate = jnp.where(down, 0.5 / split, 0.5 / up)
    warped = jnp.where(down, r * rate, jnp.pi + (r - two_pi * split) * rate)
    d_split = jnp.where(down, -r / (2 * split * split), (r - two_pi) / (2 * up * up))
    return theta + (warped - r), rate, d_split


def stroke(model: WingModel, t, beta=0.0):
    """Stroke angle and rate: phi = phi_0 cos(theta_w) + beta (Eqs 22, 37), theta_w = omega t when split = 0.5."""
    theta, rate, _ = split_phase(model.omega * t, model.split)
    return model.phi_0 * jnp.cos(theta) + beta, -model.phi_0 * (model.omega * rate) * jnp.sin(theta)


def stroke_acceleration(model: WingModel, t):
    """phi'' of :func:`stroke` (the shape held): -phi_0 (omega d theta_w / d theta)^2 cos(theta_w)."""
    theta, rate, _ = split_phase(model.omega * t, model.split)
    return -model.phi_0 * (model.omega * rate) ** 2 * jnp.cos(theta)


def pitch_acceleration(model: WingModel, k_rot, psi_0, psi, psi_dot, f_normal):
    """psi'' from Eq 29: (z_CoP F_N - b psi' - k_rot (psi - psi_0)) / J."""
    return (model.z_cop * f_normal - model.b * psi_dot - k_rot * (psi - psi_0)) / model.J


def pitch_response(model: WingModel, k_rot, psi_0, psi, sin_psi, cos_psi, psi_dot, phi_dot, phi_ddot, f: WingForces):
    """psi'' (Eq 29) and the wing's forces ``f`` (:func:`wing_forces`), added mass included when on.

    The added-mass moment is linear in psi'' (:func:`wingbeat.physics.aero.added_mass_forces`): M =
    M_0 - I_a psi'', so Eq 29 with it is (J_psi + I_a) psi'' = z_CoP F_N - b psi' - k (psi - psi_0) + M_0;
    the added-mass normal force then joins F_N, F_L and F_T (it acts at the wing's CoP, Eqs 34-35)."""
    if model.form is None:
        return pitch_acceleration(model, k_rot, psi_0, psi, psi_dot, f.normal), f
    am = model.form.added_mass
    moment_0 = added_mass_forces(am, sin_psi, cos_psi, psi_dot, 0.0, phi_dot, phi_ddot)[1]
    psi_ddot = (model.z_cop * f.normal - model.b * psi_dot - k_rot * (psi - psi_0) + moment_0) / (model.J + am.inertia)
    f_am = added_mass_forces(am, sin_psi, cos_psi, psi_dot, psi_ddot, phi_dot, phi_ddot)[0]
    return psi_ddot, WingForces(f.normal + f_am, f.tangential, f.lift + f_am * sin_psi, f.thrust + f_am * cos_psi)


def _derivative(model, k_rot, psi_0, y, phi_dot):
    """d/dt of (psi, psi', int F_L, int F_T), and the forces themselves.  ``phi_dot``: phi', or
    (phi', phi'') with added mass (:func:`stroke_rates`)."""
    psi, psi_dot = y[0], y[1]
    if model.form is None:
        f = wing_forces(model, psi, psi_dot, phi_dot)
        return jnp.stack([psi_dot, pitch_acceleration(model, k_rot, psi_0, psi, psi_dot, f.normal),
                          f.lift, f.thrust]), f
    phi_dot, phi_ddot = phi_dot[0], phi_dot[1]
    sin_psi, cos_psi = jnp.sin(psi), jnp.cos(psi)
    psi_ddot, f = pitch_response(model, k_rot, psi_0, psi, sin_psi, cos_psi, psi_dot, phi_dot, phi_ddot,
                                 wing_forces(model, psi, psi_dot, phi_dot))
    return jnp.stack([psi_dot, psi_ddot, f.lift, f.thrust]), f


def stroke_rates(model: WingModel, steps: int):
    """phi' at the 2 N + 1 RK4 stage times of one cycle (identical every cycle); with added mass
    (phi', phi'') there, shape (2 N + 1, 2)."""
    t = jnp.linspace(0.0, 2 * jnp.pi / model.omega, 2 * steps + 1)
    if model.form is None:
        return stroke(model, t)[1]
    return jnp.stack([stroke(model, t)[1], stroke_acceleration(model, t)], axis=-1)


def rk4_cycle(model: WingModel, k_rot, psi_0, y0, phi_dot, record: bool = False):
    """One stroke cycle from state (psi, psi') at phase 0 with fixed-step classical RK4.

    Returns the end state, the cycle means of lift and thrust, the extreme pitch angles and, when
    ``record``, the per-step time series (psi, psi', WingForces) at the start of each step.
    """
    steps = (phi_dot.shape[0] - 1) // 2
    h = 2 * jnp.pi / model.omega / steps
    stages = (phi_dot[0:-1:2], phi_dot[1::2], phi_dot[2::2])

    def step(carry, pd):
        y, lo, hi = carry
        p0, ph, p1 = pd
        k1, f = _derivative(model, k_rot, psi_0, y, p0)
        k2, _ = _derivative(model, k_rot, psi_0, y + 0.5 * h * k1, ph)
        k3, _ = _derivative(model, k_rot, psi_0, y + 0.5 * h * k2, ph)
        k4, _ = _derivative(model, k_rot, psi_0, y + h * k3, p1)
        y_next = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        carry = (y_next, jnp.minimum(lo, y[0]), jnp.maximum(hi, y[0]))
        return carry, ((y[0], y[1], f) if record else None)

    y_init = jnp.concatenate([jnp.asarray(y0, dtype=float), jnp.zeros(2)])
    (y_end, lo, hi), history = lax.scan(step, (y_init, y_init[0], y_init[0]), stages, unroll=2)
    period = 2 * jnp.pi / model.omega
    return y_end[:2], y_end[2] / period, y_end[3] / period, lo, hi, history


class PeriodicState(NamedTuple):
    """Cycle averages over the periodic steady state of one wing (forces in newtons, angles in rad)."""

    mean_lift: jnp.ndarray
    mean_thrust: jnp.ndarray
    psi_min: jnp.ndarray
    psi_max: jnp.ndarray
    state: jnp.ndarray     # (psi, psi') at phase 0 of the periodic cycle
    cycle_start: jnp.ndarray  # (psi, psi') at the start of the last cycle run (the last finite one on divergence)
    residual: jnp.ndarray  # max |change of (psi, psi'/omega)| over the last cycle [rad]
    cycles: jnp.ndarray    # cycles run


def _residual(model, a, b):
    return jnp.maximum(jnp.abs(b[0] - a[0]), jnp.abs(b[1] - a[1]) / model.omega)


def periodic_state(model: WingModel, k_rot, psi_0, steps: int = 200, max_cycles: int = 60,
                   tol: float = 1e-9, psi_init=None) -> PeriodicState:
    """Run stroke cycles from (psi_init or psi_0, 0) until the cycle map is stationary (Eqs 29-31)."""
    phi_dot = stroke_rates(model, steps)
    start = jnp.stack([jnp.asarray(psi_0 if psi_init is None else psi_init, dtype=float), jnp.zeros(())])

    def run(y):
        return rk4_cycle(model, k_rot, psi_0, y, phi_dot)[:5]

    def cond(c):
        n, y, res = c[0], c[1], c[2]
        return (n < max_cycles) & ~(res <= tol) & jnp.all(jnp.isfinite(y))  # stop at a divergence

    def body(c):
        n, y = c[0], c[1]
        out = run(y)
        return n + 1, out[0], _residual(model, y, out[0]), out, y

    first = run(start)
    init = (jnp.ones((), dtype=int), first[0], _residual(model, start, first[0]), first, start)
    n, y, res, (_, lift, thrust, lo, hi), y_prev = lax.while_loop(cond, body, init)
    # y ends the measured cycle; within `res` it is also where that periodic cycle starts.
    return PeriodicState(lift, thrust, lo, hi, y, y_prev, res, n)


def periodic_state_batch(model: WingModel, k_rot, psi_0, steps: int = 200, max_cycles: int = 60,
                         tol: float = 1e-9) -> PeriodicState:
    """:func:`periodic_state` over arrays of k_rot and psi_0 (broadcast together), batched with vmap."""
    k_rot, psi_0 = jnp.broadcast_arrays(jnp.asarray(k_rot, float), jnp.asarray(psi_0, float))
    fn = jax.vmap(lambda k, p: periodic_state(model, k, p, steps, max_cycles, tol))
    out = fn(k_rot.ravel(), psi_0.ravel())
    return jax.tree_util.tree_map(lambda a: a.reshape(k_rot.shape + a.shape[1:]), out)


periodic_state_jit = jax.jit(periodic_state, static_argnames=("steps", "max_cycles"))
periodic_state_batch_jit = jax.jit(periodic_state_batch, static_argnames=("steps", "max_cycles"))


class CycleAverage(NamedTuple):
    """One wing's periodic stroke cycle: means of lift and thrust [N], extreme pitch [rad], start state."""

    lift: jnp.ndarray
    thrust: jnp.ndarray
    psi_min: jnp.ndarray
    psi_max: jnp.ndarray
    state: jnp.ndarray   # (psi [rad], psi' [rad/s]) at phase 0 of the periodic cycle


def cycle_average(model: WingModel, k_rot, psi_0, steps: int = 200, max_cycles: int = 60,
                  tol: float = 1e-9) -> CycleAverage:
    """Means over the periodic cycle (Eqs 29-31), differentiable in both modes.

    The periodic state y* = F(y*) of the stroke-cycle map F is found by the same cycle iteration as
    :func:`periodic_state`, inside ``lax.custom_root``: its derivatives come from the implicit
    function theorem, dy* = (I - dF/dy)^-1 dF/dtheta (a 2 x 2 solve), not from differentiating the
    iteration, so ``grad`` and ``jacrev`` work and cost one cycle, whatever the cycles run.  The
    means are then those of one more cycle from y*, differentiated directly.
    """
    phi_dot = stroke_rates(model, steps)

    def residual(y):
        return rk4_cycle(model, k_rot, psi_0, y, phi_dot)[0] - y

    def iterate(f, y0):  # y <- F(y) = y + f(y) until one cycle moves it by less than tol
        def cond(c):
            n, y, res = c
            return (n < max_cycles) & ~(res <= tol) & jnp.all(jnp.isfinite(y))

        def body(c):
            n, y, _ = c
            step = f(y)
            return n + 1, y + step, jnp.maximum(jnp.abs(step[0]), jnp.abs(step[1]) / model.omega)

        return lax.while_loop(cond, body, (jnp.zeros((), int), y0, jnp.asarray(jnp.inf)))[1]

    def tangent_solve(g, y):
        return jnp.linalg.solve(jax.jacobian(g)(y), y)

    start = jnp.stack([jnp.asarray(psi_0, dtype=float), jnp.zeros(())])
    state = lax.custom_root(residual, lax.stop_gradient(start), iterate, tangent_solve)
    _, lift, thrust, lo, hi, _ = rk4_cycle(model, k_rot, psi_0, state, phi_dot)
    return CycleAverage(lift, thrust, lo, hi, state)


def cycle_history(model: WingModel, k_rot, psi_0, state, steps: int = 200):
    """Time series over one cycle starting from ``state`` (normally ``PeriodicState.state``)."""
    *_, (psi, psi_dot, forces) = rk4_cycle(model, k_rot, psi_0, state, stroke_rates(model, steps), record=True)
    t = jnp.arange(steps) * (2 * jnp.pi / model.omega / steps)
    phi, _ = stroke(model, t)
    return t, phi, psi, psi_dot, forces


cycle_history_jit = jax.jit(cycle_history, static_argnames=("steps",))


__all__ = ["WingForces", "WingModel", "wing_model", "split_phase", "stroke", "stroke_acceleration", "pitch_acceleration", "pitch_response", "rk4_cycle",
           "PeriodicState", "periodic_state", "periodic_state_batch", "CycleAverage", "cycle_average", "cycle_history"]
