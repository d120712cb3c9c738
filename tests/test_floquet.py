"""The stroke-to-stroke map's linearisation: its multipliers against finite differences of the map,
and its least stable mode against a flown open-loop trajectory (wingbeat-physical)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.analysis import floquet
from wingbeat.sim.trim import flight_setup
from wingbeat.sim.trim import open_loop
from wingbeat.params import load_params


@pytest.fixture(scope="module")
def physical():
    setup = flight_setup(load_params("wingbeat-physical"))
    return setup, floquet.linearise(setup)


def test_the_orbit_is_periodic_and_hovers(physical):
    _, smap = physical
    assert smap.residual < 1e-9  # Newton's residual on the dynamic states
    assert np.all(np.abs(smap.drift[:3]) < 1e-9)  # no mean drift [m/s]
    assert abs(smap.mean_pitch) < 1e-9
    assert floquet.integrator_coupling(smap) < 1e-12  # x, y, z, yaw feed nothing back


def test_multipliers_match_central_differences_of_the_map(physical):
    setup, smap = physical
    d = list(floquet.DYNAMIC)
    step = 1e-6 * (1.0 + np.abs(smap.x[d]))  # central differences: error ~ step^2, rounding ~ 1e-16 / step
    points = np.concatenate([np.tile(smap.x, (len(d), 1)) + np.eye(21)[d] * s * sign
                             for sign in (1, -1) for s in [step[:, None]]])
    values = np.asarray(jax.jit(jax.vmap(lambda x: floquet.stroke_map(setup, x, jnp.asarray(smap.u))))(points))
    fd = ((values[:len(d)] - values[len(d):]) / (2 * step[:, None]))[:, d].T
    jac = smap.A[np.ix_(d, d)]
    mu_fd, mu = (sorted(np.linalg.eigvals(a), key=lambda m: (-abs(m), m.imag)) for a in (fd, jac))
    # the body's multipliers (|mu| > 1e-6); the wings' pitch multipliers are below 1e-16, rounding
    big = [(a, b) for a, b in zip(mu, mu_fd) if abs(a) > 1e-6]
    assert len(big) == 8
    for a, b in big:
        assert abs(a - b) <= 1e-4 * abs(a), (a, b)
    assert np.abs(fd - jac).max() <= 1e-4 * np.abs(jac).max()


def test_the_least_stable_mode_grows_as_flown(physical):
    setup, smap = physical
    modes = floquet.floquet(smap)
    worst = modes[0]
    assert worst.growth_rate > 1.0 and worst.kind == "lateral"  # wingbeat-physical: unstable roll, open loop
    start = smap.x.copy()
    direction = np.real(worst.vector)
    start[list(floquet.DYNAMIC)] += 1e-6 * direction / np.abs(direction).max()
    strokes = 6
    n = setup.samples * setup.steps_per_tick  # samples per stroke: the body steps

    def flown(x):
        _, samples = open_loop(setup, floquet.vehicle_state(jnp.asarray(x)), floquet.command(jnp.asarray(smap.u)),
                               strokes + 1)
        return np.concatenate([samples.velocity, samples.angles, samples.rates], axis=1)[::n][:strokes + 1]

    deviation = (flown(start) - flown(smap.x)).T
    # the stroke-sampled deviation's own linear map in its leading two directions (a rank-2 fit)
    u, _, _ = np.linalg.svd(deviation, full_matrices=False)
    z = u[:, :2].T @ deviation
    fit = z[:, 1:] @ np.linalg.pinv(z[:, :-1])
    # the stroke period from the preset, not from the map, so that a wrong period in both cannot cancel
    period = 1.0 / load_params("wingbeat-physical").stroke.frequency_hz
    assert smap.period == pytest.approx(period, rel=1e-12)
    mu = max(np.linalg.eigvals(fit), key=abs)
    growth = np.log(abs(mu)) / period
    assert abs(growth - worst.growth_rate) <= 0.1 * worst.growth_rate, (growth, worst.growth_rate)
    # and it oscillates as flown: the fitted multiplier's angle per stroke (a complex pair: 18 rad/s, 0.46 rad a stroke)
    assert abs(worst.frequency) > 1.0
    assert abs(abs(np.angle(mu)) / period - abs(worst.frequency)) <= 0.1 * abs(worst.frequency), (mu, worst.frequency)


def test_modes_give_the_growth_rate_and_frequency_of_known_eigenvalues():
    """A constructed linear model with eigenvalues sigma +- i omega (and decaying reals): the modes'
    growth rates are sigma and the decays, the pair's frequencies +omega and -omega (omega T < pi: no aliasing)."""
    sigma, omega, period = 3.9, 18.5, 0.04
    n = len(floquet.AVERAGED_STATE)
    A = np.diag(-np.arange(5.0, 5.0 + n))
    u, v = (floquet.AVERAGED_STATE.index(name) for name in ("u", "v"))
    A[np.ix_([u, v], [u, v])] = [[sigma, omega], [-omega, sigma]]
    modes = floquet.averaged_modes(A, period)
    pair = modes[:2]
    assert [m.growth_rate for m in pair] == pytest.approx([sigma, sigma], rel=1e-12)
    assert sorted(m.frequency for m in pair) == pytest.approx([-omega, omega], rel=1e-12)
    assert all(abs(m.frequency) < 1e-12 for m in modes[2:])
    decays = [A[j, j] for j in (floquet.AVERAGED_STATE.index(floquet.STATE[i]) for i in floquet.BODY) if j not in (u, v)]
    assert [m.growth_rate for m in modes[2:]] == pytest.approx(sorted(decays, reverse=True), rel=1e-12)


def _row(full, averaged, holds):
    return {"full": {"growth_rate_per_s": full, "description": "a mode"},
            "averaged": {"growth_rate_per_s": averaged, "description": "a mode"}, "holds": holds}


def test_the_design_verdict_refuses_an_averaged_model_that_misses_an_instability():
    """By hand: missed modes that decay in both models leave it usable; a missed mode growing in either
    model (beyond the neutral band) does not; every mode held is usable."""
    verdict = floquet.design_verdict
    assert verdict([_row(-0.8, 0.0, False), _row(2.6, 2.57, True)])["usable"]          # misses a decay only
    assert verdict([_row(-26.0, -26.7, True)])["statement"].endswith("predicts every body mode")
    assert not verdict([_row(3.78, 0.69, False)])["usable"]                            # the full model's instability
    assert not verdict([_row(-0.5, 0.5, False)])["usable"]                             # one only the averaged has
    assert verdict([_row(0.5 * floquet.NEUTRAL, -1.0, False)])["usable"]               # within the neutral band
    assert not verdict([_row(2.0 * floquet.NEUTRAL, -1.0, False)])["usable"]
    assert verdict([_row(None, -1.0, False)])["usable"]                                # an unresolved wing mode

