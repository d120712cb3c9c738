"""Identify the wing's passive pitch damping (and inertia) from the paper's Section 4 numbers.

Table 1's J_psi = 1.5e-4 "N.m.s^2" cannot be what the authors simulated (the wing would barely
pitch; docs/reproduction.md).  Treating the passive pitch parameters as unknown, this fits them
by least squares (scipy ``least_squares``, forward-mode JAX Jacobians) so that the periodic steady
state reproduces the printed results at k* = 1.4e-3 N m/rad: mean lift 0.7252 (psi_0 = 0), 0.6366
and thrust +0.3098 (psi_0 = -15 deg), and dL/dk_rot = 0 (k* is the lift optimum).  Forces are per
wing in body weights.  The fit prefers ever lighter wings (the quasi-static limit), so J_psi is
normally held at a physical value and only b_psi is fitted.
"""

from __future__ import annotations

import math
from functools import lru_cache, partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

from .. import cache
from ..params import Params
from ..physics.wing import periodic_state, stable_steps, wing_model

K_STAR = 1.4e-3
TARGETS = {"lift_0": 0.7252, "lift_15": 0.6366, "thrust_15": 0.3098}
CONDITIONS = ("lift(0)", "lift(-15)", "thrust(-15)", "k* (dL/dlog k = 0)")  # the rows of Calibration.residuals
# Search box.  Fixed-step RK4 must be stable in all of it, so one static step count serves the
# whole fit: the box's stiffest corner (lightest, most damped wing) sets it.
J_BOUNDS = (1e-10, 1e-6)
B_BOUNDS = (1e-8, 1.2e-5)


class Calibration(NamedTuple):
    J_psi: float
    b_psi: float
    residuals: np.ndarray  # relative misfits of all four conditions (CONDITIONS), fitted or not
    cost: float


def _conditions(params: Params, J_min: float):
    base = wing_model(params)
    steps = stable_steps(base._replace(J=J_min, b=B_BOUNDS[1]), K_STAR, params.numerics.steps_per_cycle)
    n = params.numerics
    return _compiled(base._replace(J=0.0, b=0.0), params.weight, steps, n.max_cycles, n.periodic_tol)


def _residuals(base, weight, log_jb, *, steps: int, cycles: int, tol: float):
    """The relative misfits of the four conditions (CONDITIONS) at log(J_psi), log(b_psi) = ``log_jb``."""
    psi15 = math.radians(-15.0)

    def state(model, k, psi_0):
        return periodic_state(model, k, psi_0, steps, cycles, tol)

    model = base._replace(J=jnp.exp(log_jb[0]), b=jnp.exp(log_jb[1]))
    at0 = state(model, K_STAR, 0.0)
    at15 = state(model, K_STAR, psi15)
    slope = jax.jacfwd(lambda k: state(model, k, 0.0).mean_lift)(K_STAR)
    return jnp.stack([
        at0.mean_lift / weight / TARGETS["lift_0"] - 1,
        at15.mean_lift / weight / TARGETS["lift_15"] - 1,
        at15.mean_thrust / weight / TARGETS["thrust_15"] - 1,
        slope * K_STAR / at0.mean_lift,  # relative lift change per relative k change: 0 at the optimum
    ])


def _residuals_jacobian(base, weight, log_jb, **numerics):
    return jax.jacfwd(lambda x: _residuals(base, weight, x, **numerics))(log_jb)


@lru_cache(maxsize=8)
def _compiled(base, weight: float, steps: int, cycles: int, tol: float):
    """The residuals and their Jacobian as functions of log(J_psi), log(b_psi), compiled once per model
    (traced once, ever: the model is an argument, :func:`wingbeat.cache.exported_call`)."""
    numerics = {"steps": steps, "cycles": cycles, "tol": tol}

    def compiled(name, fn):
        fn = partial(fn, **numerics)
        jitted = jax.jit(fn)
        return lambda log_jb: cache.exported_call(f"{name}-{steps}-{cycles}-{tol!r}", fn, jitted,
                                                  (base, weight, jnp.asarray(log_jb)))

    return compiled("calibration-residuals", _residuals), compiled("calibration-jacobian", _residuals_jacobian)


def calibrate_section4(params: Params, fit_J: bool = False, b0: float = 5e-6,
                       use: tuple[int, ...] = (0, 1, 2, 3)) -> Calibration:
    """Least-squares b_psi (and J_psi if ``fit_J``) for the Section 4 numbers, the rest as given.

    ``use`` picks the conditions fitted (indices into CONDITIONS): leaving one out predicts it.
    """
    J0 = params.wing.J_psi
    if not fit_J and not J_BOUNDS[0] <= J0 <= J_BOUNDS[1]:
        raise ValueError(f"wing.J_psi = {J0:g} is outside the calibration range {J_BOUNDS}")
    fun, jac = _conditions(params, J_BOUNDS[0] if fit_J else J0)
    free = slice(0, 2) if fit_J else slice(1, 2)
    x0 = np.log([min(max(J0, J_BOUNDS[0]), J_BOUNDS[1]), b0])
    lo, hi = np.log([J_BOUNDS[0], B_BOUNDS[0]]), np.log([J_BOUNDS[1], B_BOUNDS[1]])

    def full(x):
        y = x0.copy()
        y[free] = x
        return y

    rows = list(use)
    sol = least_squares(lambda x: np.asarray(fun(full(x)))[rows], x0[free],
                        jac=lambda x: np.asarray(jac(full(x)))[rows][:, free],
                        bounds=(lo[free], hi[free]), xtol=1e-10, ftol=1e-12)
    J, b = np.exp(full(sol.x))
    return Calibration(float(J), float(b), np.asarray(fun(full(sol.x))), float(sol.cost))
