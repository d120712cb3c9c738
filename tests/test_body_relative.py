"""Body-relative blade elements (wingbeat.vehicle.element_air): each element's air velocity by hand."""

import math

import numpy as np
import pytest

from wingbeat.params import with_dotted
from wingbeat.physics.vehicle import LEFT, RIGHT, AirMotion, element_air, vehicle_model


@pytest.mark.parametrize("side", [LEFT, RIGHT])
@pytest.mark.parametrize("phi", [0.4, -1.1])
def test_element_air_velocity_is_v_plus_omega_cross_r(params, side, phi):
    """An element at x R_W along the span from the root (U_0, side W/2, H_0), e = (sin phi, side cos phi, 0),
    moves at v + omega x r (r its position from the CoM); its parts along s = (cos phi, -side sin phi, 0)
    and z must be a + x R_W b of element_air, every component of v, omega and r non-zero."""
    model = vehicle_model(with_dotted(params, {"aero.body_relative": True}))
    v, omega = np.array([0.31, -0.17, 0.23]), np.array([2.3, -1.7, 3.1])
    a_s, a_z, b_s, b_z = (float(x) for x in element_air(model, side, math.sin(phi), math.cos(phi),
                                                           AirMotion(tuple(v), tuple(omega))))
    root = np.array([model.U_0, side * model.half_width, model.H_0])
    assert np.all(root != 0)
    e = np.array([math.sin(phi), side * math.cos(phi), 0.0])
    s = np.array([math.cos(phi), -side * math.sin(phi), 0.0])
    radius = params.wing.R_W
    for x in (0.0, 0.35, 1.0):
        r = root + x * radius * e
        u = v + np.cross(omega, r)
        assert np.all(np.abs(np.cross(omega, r)) > 1e-4)
        assert a_s + x * radius * b_s == pytest.approx(u @ s, rel=1e-12, abs=1e-15)
        assert a_z + x * radius * b_z == pytest.approx(u[2], rel=1e-12, abs=1e-15)
