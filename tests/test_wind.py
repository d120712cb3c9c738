"""Moving air (wingbeat.wind): the frozen turbulence travels downwind, each Dryden component has its own spectrum."""

import math

import numpy as np
import pytest

from wingbeat.physics.wind import turbulence, wind_field


def test_frozen_turbulence_is_carried_downwind():
    """Taylor's hypothesis: what is seen at x at time t is seen at x + V s at t + s (V the advection),
    never upwind; across the wind nothing moves (the series is of t - x . e / |V| alone)."""
    field = wind_field(steady=(0.6, -0.8, 0.1), sigma=0.4, scale=0.5, speed=1.3, duration=4.0, dt=0.01, seed=2)
    v = np.asarray(field.advection)
    assert np.dot(v, (0.6, -0.8, 0.1)) > 0 and np.linalg.norm(v) == pytest.approx(1.3, rel=1e-12)
    at = lambda t, x: np.asarray(turbulence(field, t, np.asarray(x, float)), float)  # noqa: E731
    x0 = np.array([0.07, -0.11, 0.03])
    for t, s in ((0.5, 0.13), (1.2, 0.37), (2.0, 0.021)):
        here = at(t, x0)
        np.testing.assert_allclose(at(t + s, x0 + v * s), here, rtol=0, atol=1e-12)
        np.testing.assert_allclose(at(t - s, x0 - v * s), here, rtol=0, atol=1e-12)
        across = np.cross(v, (0.0, 0.0, 1.0))
        np.testing.assert_allclose(at(t, x0 + 0.3 * across), here, rtol=0, atol=1e-12)
        # and it does change: the upwind point sees it s later, not s earlier
        assert np.abs(at(t + s, x0 - v * s) - here).max() > 1e-3


def _acf(x, lag):
    x = x - x.mean()
    return float(np.mean(x[:-lag] * x[lag:]) / x.var())


def test_each_dryden_component_has_its_own_spectrum():
    """Along e, z x e and z of the advection (here 30 deg from +x towards +y, no steady wind), the
    world-frame series has variance sigma^2 and the Dryden autocorrelations (MIL-HDBK-1797), at
    separations xi = V tau:  longitudinal exp(-xi / L), lateral and vertical (1 - xi / (2 L)) exp(-xi / L).
    4e5 samples, 1e4 correlation times: the estimates' scatter is about 0.01, the bound 0.03."""
    sigma, scale, speed, dt = 0.5, 2.0, 1.0, 0.05
    field = wind_field(sigma=sigma, scale=scale, speed=speed, duration=20000.0, dt=dt, seed=3, heading_deg=30.0)
    h = math.radians(30.0)
    lon, lat, up = np.array([math.cos(h), math.sin(h), 0.0]), np.array([-math.sin(h), math.cos(h), 0.0]), np.eye(3)[2]
    np.testing.assert_allclose(np.asarray(field.advection), speed * lon, atol=1e-15)
    series = np.asarray(field.turbulence)
    T = scale / speed
    forms = {"longitudinal": (lon, lambda r: math.exp(-r)), "lateral": (lat, lambda r: (1 - r / 2) * math.exp(-r)),
             "vertical": (up, lambda r: (1 - r / 2) * math.exp(-r))}
    for name, (axis, closed) in forms.items():
        u = series @ axis
        assert u.std() == pytest.approx(sigma, rel=0.03), name
        for r in (0.5, 1.0, 2.0, 3.0):
            assert _acf(u, round(r * T / dt)) == pytest.approx(closed(r), abs=0.03), (name, r)
