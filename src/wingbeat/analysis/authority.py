"""Control authority of tunable impedance: the stroke-averaged body wrench against the five inputs.

The inputs, in this order everywhere (docs/conventions.md, "Control inputs"), are
u = (k_rot left, k_rot right, psi_0 left, psi_0 right, beta).  The wrench is the cycle mean of both
wings' force (Eq 34) and moment about the CoM (Eq 35) in the body frame, w = (F_x, F_y, F_z, M_x,
M_y, M_z), each wing at its own periodic pitch state (Eq 29) with the body held still.

Each wing's pitch sees only phi' (Eq 29), which beta does not change (Eq 37), so the periodic state
depends only on that wing's (k_rot, psi_0).  The wrench is a trigonometric polynomial of degree
<= 2 in beta: every term of Eqs 34-35 holds at most two factors sin/cos(phi), phi = phi_0 cos(wt) +
beta.  Five equally spaced samples of beta therefore give its harmonics exactly (a 5-point DFT),
and :class:`Harmonics` evaluates the wrench at any beta.  The periodic state comes from
``wing.cycle_average`` (``lax.custom_root``), so ``jax.jacfwd`` differentiates through it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..figures.plots import _save
from ..params import Params
from ..physics.vehicle import LEFT, RIGHT, VehicleModel, wing_wrench
from ..physics.wing import cycle_average, cycle_history
from ..sim.trim import flight_setup

INPUTS = ("k_rot_left", "k_rot_right", "psi_0_left", "psi_0_right", "beta")
INPUT_UNITS = ("N m/rad", "N m/rad", "rad", "rad", "rad")
WRENCH = ("F_x", "F_y", "F_z", "M_x", "M_y", "M_z")
WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")
MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # right wing's wrench = MIRROR * left's, same joint
BETA_SAMPLES = 2 * np.pi * np.arange(5) / 5             # exact for a trig polynomial of degree 2
# the 5-point DFT from wrench samples at BETA_SAMPLES to the coefficients of harmonic_basis
DFT = np.stack([np.ones(5), np.cos(BETA_SAMPLES), np.sin(BETA_SAMPLES), np.cos(2 * BETA_SAMPLES),
                np.sin(2 * BETA_SAMPLES)], -1) * np.array([1.0, 2, 2, 2, 2]) / 5


def harmonic_basis(beta):
    """(1, cos b, sin b, cos 2b, sin 2b): the wrench is linear in these (module docstring)."""
    xp = np if isinstance(beta, (float, np.ndarray)) else jnp
    return xp.stack([xp.ones_like(beta), xp.cos(beta), xp.sin(beta), xp.cos(2 * beta), xp.sin(2 * beta)], -1)


def _mean_wrench(vm: VehicleModel, side, phi, psi, lift, thrust):
    f, m = wing_wrench(vm, side, jnp.sin(phi), jnp.cos(phi), jnp.sin(psi), jnp.cos(psi), lift, thrust)
    return jnp.stack([jnp.mean(a) for a in (*f, *m)])


def wing_harmonics(vm: VehicleModel, side, k_rot, psi_0, steps: int, max_cycles: int = 60, tol: float = 1e-9):
    """One wing's cycle-mean wrench as coefficients (6, 5) of :func:`harmonic_basis` (Eqs 29, 34-35, 37).

    The periodic pitch state by ``wing.cycle_average`` (implicitly differentiated), then one
    recorded cycle; the cycle mean of samples at the start of each RK4 step of a periodic
    integrand is the trapezoidal rule, spectrally accurate."""
    state = cycle_average(vm.wing, k_rot, psi_0, steps=steps, max_cycles=max_cycles, tol=tol).state
    _, phi, psi, _, f = cycle_history(vm.wing, k_rot, psi_0, state, steps=steps)
    samples = jnp.stack([_mean_wrench(vm, side, phi + b, psi, f.lift, f.thrust) for b in BETA_SAMPLES], -1)
    return samples @ DFT


def wrench(vm: VehicleModel, u, steps: int, max_cycles: int = 60, tol: float = 1e-9):
    """Both wings' cycle-mean body wrench (6,) at inputs ``u`` = (k_L, k_R, psi0_L, psi0_R, beta)."""
    h = harmonic_basis(u[4])
    left = wing_harmonics(vm, LEFT, u[0], u[2], steps, max_cycles, tol)
    right = wing_harmonics(vm, RIGHT, u[1], u[3], steps, max_cycles, tol)
    return (left + right) @ h


class Authority(NamedTuple):
    """The linearised authority at the hover trim (SI units; ``scaled``: see :func:`authority`)."""

    trim: np.ndarray          # u at the hover trim (5,)
    wrench: np.ndarray        # cycle-mean wrench there (6,)
    jacobian: np.ndarray      # d wrench / d u (6, 5)
    input_scale: np.ndarray   # half range of each input over the actuator box (5,)
    wrench_scale: np.ndarray  # weight for forces, weight x R_0 for moments (6,)
    scaled: np.ndarray        # jacobian * input_scale / wrench_scale: the body-weight change per full input
    singular_values: np.ndarray
    input_directions: np.ndarray   # rows: right singular vectors (scaled inputs)
    wrench_directions: np.ndarray  # columns: left singular vectors (scaled wrench)
    uncommandable: np.ndarray      # the scaled-wrench direction no input combination reaches (6,)


def trim_inputs(trim) -> np.ndarray:
    """The five inputs of a flight setup's hover trim (``flight.Trim``)."""
    return np.array([trim.k_rot, trim.k_rot, trim.psi_0, trim.psi_0, trim.beta])


def scales(params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Input half ranges over the actuator box, and the wrench units (weight, weight x R_0)."""
    c = params.controller
    half_k = 0.5 * (c.k_max - c.k_min)
    psi0, beta = math.radians(c.psi0_max_deg), math.radians(c.beta_max_deg)
    w = params.weight
    return np.array([half_k, half_k, psi0, psi0, beta]), np.array([w] * 3 + [w * params.body.R_0] * 3)


def wing_steps(setup) -> int:
    """The wing RK4 steps per stroke of the flights (and of the hover trim)."""
    return setup.samples * setup.steps_per_tick * setup.substeps


def authority(params: Params, setup=None) -> Authority:
    """The wrench Jacobian at the hover trim (``jax.jacfwd`` through the periodic state) and its SVD.

    The SVD is of the Jacobian scaled to body weights per full actuator half range, so that the
    singular values compare unlike inputs and outputs.  The sixth, left-null direction of the
    scaled Jacobian is the wrench combination that TI cannot command at all near hover."""
    s = flight_setup(params) if setup is None else setup
    u0 = trim_inputs(s.trim)
    n = params.numerics
    def both(u):
        w = wrench(s.vehicle, u, wing_steps(s), n.max_cycles, n.periodic_tol)
        return w, w

    jac, w0 = (np.asarray(a) for a in jax.jit(jax.jacfwd(both, has_aux=True))(jnp.asarray(u0)))
    u_scale, w_scale = scales(params)
    scaled = jac * u_scale[None, :] / w_scale[:, None]
    left, sv, right = np.linalg.svd(scaled)
    return Authority(u0, w0, jac, u_scale, w_scale, scaled, sv, right, left[:, :5], left[:, 5])


def finite_difference_jacobian(vm: VehicleModel, u0, steps: int, rel_step: float = 1e-4, tol: float = 1e-13,
                               max_cycles: int = 300) -> np.ndarray:
    """Central differences of :func:`wrench` (tightly converged periodic states), steps relative to u0 or 1e-2 rad."""
    u0 = np.asarray(u0, float)
    h = np.where(np.abs(u0) > 1e-3, rel_step * np.abs(u0), rel_step * 1e-2)
    fn = jax.jit(jax.vmap(lambda u: wrench(vm, u, steps, max_cycles, tol)))
    points = np.concatenate([u0 + np.diag(h), u0 - np.diag(h)])
    w = np.asarray(fn(jnp.asarray(points)))
    return ((w[:5] - w[5:]) / (2 * h[:, None])).T


def wing_table(vm: VehicleModel, k_grid, psi0_grid, steps: int, max_cycles: int = 60, tol: float = 1e-9):
    """Left-wing harmonics (len(k), len(psi0), 6, 5) over a grid of joint settings, one vmapped call."""
    k, p = np.meshgrid(np.asarray(k_grid, float), np.asarray(psi0_grid, float), indexing="ij")
    fn = jax.jit(jax.vmap(lambda a, b: wing_harmonics(vm, LEFT, a, b, steps, max_cycles, tol)))
    return np.asarray(fn(jnp.asarray(k.ravel()), jnp.asarray(p.ravel()))).reshape(k.shape + (6, 5))


def attainable(params: Params, setup=None, n_joint: int = 9, n_beta: int = 13) -> dict:
    """The cycle-mean wrench over a grid of the whole actuator box: (points, 6) and the inputs (points, 5).

    Each wing on an n_joint x n_joint grid of (k_rot, psi_0), every pairing of the two wings, and
    n_beta stroke biases: from one table of left-wing harmonics (the right wing mirrors it)."""
    s = flight_setup(params) if setup is None else setup
    c = params.controller
    ks = np.linspace(c.k_min, c.k_max, n_joint)
    ps = np.radians(np.linspace(-c.psi0_max_deg, c.psi0_max_deg, n_joint))
    betas = np.radians(np.linspace(-c.beta_max_deg, c.beta_max_deg, n_beta))
    table = wing_table(s.vehicle, ks, ps, wing_steps(s), params.numerics.max_cycles, params.numerics.periodic_tol)
    joints = table.reshape(-1, 6, 5)                              # (j, 6, 5)
    h = np.asarray(harmonic_basis(betas))                          # (b, 5)
    per_wing = np.einsum("jwh,bh->jbw", joints, h)                 # (j, b, 6)
    total = per_wing[:, None] + per_wing[None, :] * MIRROR        # (left j, right j, b, 6)
    kk, pp = np.meshgrid(ks, ps, indexing="ij")
    ju = np.stack([kk.ravel(), pp.ravel()], -1)
    nj = len(ju)
    inputs = np.stack(np.broadcast_arrays(ju[:, None, None, 0], ju[None, :, None, 0], ju[:, None, None, 1],
                                          ju[None, :, None, 1], betas[None, None, :]), -1)
    return {"wrench": total.reshape(-1, 6), "inputs": inputs.reshape(-1, 5), "joints": nj, "betas": len(betas)}


def controllable_axes(a: Authority) -> dict:
    """Per body axis: how much of a pure change of that wrench component alone TI can command.

    ``reachable`` is the share of a unit change along e_i that the least-squares command J^+ e_i
    delivers (1 - n_i^2, n the uncommandable direction); the axis is directly controllable when it
    exceeds 1/2.  ``per_half_range`` is the pure change per unit of the largest scaled input used."""
    pinv = np.linalg.pinv(a.scaled)
    out = {}
    for i, name in enumerate(WRENCH):
        command = pinv[:, i]
        reachable = float((a.scaled @ command)[i])
        out[name] = {"reachable": reachable, "per_half_range": reachable / float(np.abs(command).max()),
                     "direct": reachable > 0.5}
    return out


def control_authority(params: Params, setup=None) -> dict:
    """The ``wingbeat authority`` result as plain numbers (JSON-ready)."""
    a = authority(params, setup)
    axes = controllable_axes(a)
    return {"inputs": list(INPUTS), "input_units": list(INPUT_UNITS), "wrench": list(WRENCH),
            "wrench_units": list(WRENCH_UNITS), "trim": a.trim.tolist(), "trim_wrench": a.wrench.tolist(),
            "jacobian": a.jacobian.tolist(), "input_scale": a.input_scale.tolist(),
            "wrench_scale": a.wrench_scale.tolist(), "scaled_jacobian": a.scaled.tolist(),
            "singular_values": a.singular_values.tolist(), "input_directions": a.input_directions.tolist(),
            "wrench_directions": a.wrench_directions.tolist(), "uncommandable": a.uncommandable.tolist(),
            "axes": axes}


PLANES = (("M_x", "M_z", "roll against yaw moment"), ("F_x", "F_z", "surge against lift"),
          ("F_y", "M_x", "lateral force against roll moment"))


def attainable_figure(params: Params, path, trim_wrench, setup=None, grid: dict | None = None):
    """The attainable cycle-mean wrench over the actuator box in three planes, with the wrench at the
    hover trim (``trim_wrench``, e.g. ``control_authority(params)["trim_wrench"]``) marked (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial import ConvexHull

    s = flight_setup(params) if setup is None else setup
    grid = attainable(params, s) if grid is None else grid
    w_scale = scales(params)[1]
    w = grid["wrench"] / w_scale
    trim = np.asarray(trim_wrench) / w_scale
    fig, axes = plt.subplots(1, len(PLANES), figsize=(13, 4.2))
    for ax, (a, b, title) in zip(axes, PLANES):
        i, j = WRENCH.index(a), WRENCH.index(b)
        pts = w[:, [i, j]]
        ax.scatter(pts[::7, 0], pts[::7, 1], s=1, alpha=0.15, color="tab:blue", rasterized=True)
        hull = ConvexHull(pts)
        loop = np.append(hull.vertices, hull.vertices[0])
        ax.plot(pts[loop, 0], pts[loop, 1], color="tab:blue")
        ax.plot(trim[i], trim[j], "k+", ms=12, mew=2, label="hover trim")
        unit = lambda n: "weight" if n.startswith("F") else "weight x R_0"  # noqa: E731
        ax.set_xlabel(f"{a} [{unit(a)}]")
        ax.set_ylabel(f"{b} [{unit(b)}]")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Attainable stroke-averaged wrench over the actuator box (body still, each wing periodic)")
    return _save(fig, path)


def text(result: dict) -> str:
    """``wingbeat authority`` as a readable table (markdown)."""
    lines = ["Scaled wrench Jacobian at the hover trim: change in body weights (forces) or weight x R_0 "
             "(moments) per actuator half range", "",
             "| | " + " | ".join(INPUTS) + " |", "|---|" + "---:|" * len(INPUTS)]
    for name, row in zip(WRENCH, result["scaled_jacobian"]):
        lines.append(f"| {name} | " + " | ".join(f"{v:+.4f}" for v in row) + " |")
    lines += ["", "singular values: " + ", ".join(f"{v:.4f}" for v in result["singular_values"]),
              "uncommandable wrench direction: " + ", ".join(
                  f"{n} {v:+.3f}" for n, v in zip(WRENCH, result["uncommandable"]) if abs(v) > 1e-3), "",
              "| axis | reachable share of a pure command | per half range | directly controllable |",
              "|---|---:|---:|---|"]
    for name, a in result["axes"].items():
        lines.append(f"| {name} | {a['reachable']:.3f} | {a['per_half_range']:.4f} | {'yes' if a['direct'] else 'no'} |")
    return "\n".join(lines)
