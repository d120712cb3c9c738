"""Derivatives through one wing's periodic cycle and through closed-loop flights agree with central
finite differences (forward and reverse mode)."""

import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import wingbeat

sys.path.insert(0, str(Path(__file__).parent.parent / "examples"))
from pd_controller import make_controller  # noqa: E402


def central(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.fixture(scope="module")
def wing_means():
    params = wingbeat.load_params()

    def means(k, psi0, J):
        avg = wingbeat.cycle_average(params, k, psi0, {"wing.J_psi": J})
        return jnp.stack([avg.lift, avg.thrust])

    return (jax.jit(means), jax.jit(jax.jacrev(means, argnums=(0, 1, 2))), jax.jit(jax.jacfwd(means, argnums=(0, 1, 2))),
            params.wing.J_psi)


@pytest.mark.parametrize("k_rot, psi0_deg", [(1.4e-3, 0.0), (2.5e-3, -15.0), (5e-3, 25.0)])
def test_cycle_average_gradients_match_finite_differences(wing_means, k_rot, psi0_deg):
    means, jacrev, jacfwd, J = wing_means
    rev = jacrev(k_rot, psi0_deg, J)
    fwd = jacfwd(k_rot, psi0_deg, J)
    fd = (central(lambda k: means(k, psi0_deg, J), k_rot, 1e-4 * k_rot),
          central(lambda p: means(k_rot, p, J), psi0_deg, 1e-3),
          central(lambda j: means(k_rot, psi0_deg, j), J, 1e-4 * J))
    for r, f, d in zip(rev, fwd, fd):  # absolute slack: a millionth of the column's largest entry
        scale = float(jnp.abs(d).max())
        np.testing.assert_allclose(r, f, rtol=1e-9, atol=1e-8 * scale)
        np.testing.assert_allclose(r, d, rtol=1e-5, atol=1e-6 * scale)


@pytest.fixture(scope="module")
def flight_loss():
    """Final position error plus effort of a 1 s PD-controlled target seek, as a function of two gains
    and of the vehicle's mass and roll damping."""
    p = wingbeat.load_params()
    plant, trim, vehicle = wingbeat.hover(p)
    pd = make_controller(p)
    inputs, impulse = wingbeat.inputs(p, "target-seek", duration_s=1.0, event_time_s=0.2, target_m=(0.3, 0.2, 0.3))

    def loss(x):
        ctrl = pd._replace(k_per_m=x[0], psi_per_m=x[1])
        body = plant.vehicle.body._replace(mass=x[2], b_omega=x[3])
        pl = type(plant)(plant.vehicle._replace(body=body), plant.limits, plant.dt, plant.crash_cos_tilt,
                         plant.steps_per_tick, plant.substeps)
        rec = wingbeat.rollout(pl, ctrl, wingbeat.flight_state(ctrl, vehicle, trim, jnp.zeros(3)), inputs, impulse,
                               checkpoint=True)
        error = rec.position[-1] - inputs.target[-1]
        effort = jnp.mean((rec.command_k_rot - trim.k_rot) ** 2) * 1e4 + jnp.mean(rec.command_psi_0**2)
        return error @ error + effort

    x0 = jnp.array([pd.k_per_m, pd.psi_per_m, p.body.m_body, p.body.b_omega])
    return jax.jit(loss), jax.jit(jax.grad(loss)), x0


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.25])
def test_gradient_through_a_closed_loop_flight_matches_finite_differences(flight_loss, scale):
    loss, grad, x0 = flight_loss
    x = x0 * jnp.array([scale, 2 - scale, 1.0, scale])
    g = np.asarray(grad(x))
    for i in range(len(x)):
        h = 1e-5 * float(x[i])
        step = jnp.zeros_like(x).at[i].set(h)
        fd = float((loss(x + step) - loss(x - step)) / (2 * h))
        assert g[i] == pytest.approx(fd, rel=2e-4, abs=1e-9 * abs(fd) + 1e-12), f"component {i}"
