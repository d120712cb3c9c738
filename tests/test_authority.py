"""Control authority: the cycle-mean wrench Jacobian over the five TI inputs (wingbeat.analysis.authority)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.analysis import authority as au
from wingbeat.api import flight_setup
from wingbeat.physics.vehicle import LEFT, RIGHT

from tolerances import FORMULA


@pytest.fixture(scope="module")
def setup(params):
    return flight_setup(params)


@pytest.fixture(scope="module")
def result(params, setup):
    return au.authority(params, setup)


def test_jacobian_matches_central_differences(setup, result):
    """jacfwd through the implicit periodic state against central differences of tightly converged
    periodic states, each row to 1e-4 of its largest entry."""
    fd = au.finite_difference_jacobian(setup.vehicle, result.trim, au.wing_steps(setup))
    scale = np.abs(result.jacobian).max(axis=1, keepdims=True)
    assert np.all(scale > 0)
    assert np.abs(fd - result.jacobian).max() / scale.max() < 1e-4
    assert np.all(np.abs(fd - result.jacobian) <= 1e-4 * scale)


def test_symmetric_trim_structure(result):
    """Both wings alike: the lateral wrench (F_y, M_x, M_z) is odd in the left/right difference, so
    zero at trim and moved only by differential inputs; beta acts on F_x and M_y only."""
    j = result.jacobian
    # round-off residues (measured exactly 0 and 2.5e-18 of the largest entry): 1e-12 N is 2.5e-11 of the
    # weight, 4500 ulps of the largest entry for the Jacobian
    assert np.allclose(result.wrench[[1, 3, 5]], 0.0, atol=1e-12)
    assert np.allclose(j[[1, 3, 5]][:, :2].sum(axis=1), 0.0, atol=FORMULA * np.abs(j).max())
    assert np.allclose(j[[0, 2, 4]][:, 0], j[[0, 2, 4]][:, 1])
    assert np.allclose(j[[1, 2, 3, 5], 4], 0.0, atol=1e-9 * np.abs(j[:, 4]).max())
    # differential stiffness is the roll channel, differential set point the yaw channel
    assert abs(j[3, 0]) > 10 * abs(j[3, 2]) * result.input_scale[2] / result.input_scale[0]


def test_lateral_force_is_the_uncommandable_direction(result):
    """Rank 5 of 6: the wrench TI cannot command near hover is (mostly) the lateral force."""
    assert result.singular_values[-1] > 0.05
    assert abs(result.uncommandable[1]) > 0.9
    axes = au.controllable_axes(result)
    assert [n for n, a in axes.items() if not a["direct"]] == ["F_y"]


def test_beta_harmonics_exact_and_right_wing_mirrors(setup):
    """The degree-2 harmonics reproduce the wrench at any beta, and the right wing mirrors the left."""
    vm, steps = setup.vehicle, au.wing_steps(setup)
    k, psi0 = 5e-3, np.radians(7.0)
    left = np.asarray(au.wing_harmonics(vm, LEFT, k, psi0, steps))
    right = np.asarray(au.wing_harmonics(vm, RIGHT, k, psi0, steps))
    # the same operations on mirrored numbers (measured equal to the bit); atol for the harmonics that are 0
    # (the largest is 1.6e-2)
    assert np.allclose(right, left * au.MIRROR[:, None], rtol=FORMULA, atol=1e-15)
    from wingbeat.physics.wing import cycle_average, cycle_history

    state = cycle_average(vm.wing, k, psi0, steps=steps).state
    _, phi, psi, _, f = cycle_history(vm.wing, k, psi0, state, steps=steps)
    for beta in (0.123, -0.26):
        direct = np.asarray(au._mean_wrench(vm, LEFT, phi + beta, psi, f.lift, f.thrust))
        # two programs, one formula: measured 8e-18 apart on wrenches of 1.6e-2 (5e-16 of them)
        assert np.allclose(left @ au.harmonic_basis(beta), direct, rtol=1e-10, atol=1e-14)


def test_cli_bad_preset_is_one_line(capsys):
    from wingbeat.cli import main

    assert main(["authority", "--preset", "no-such-preset"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wingbeat: error:") and "preset" in err[0]
