"""The split-cycle controller's actuator box: the configured limits, in the units its inputs are in."""

import math

import numpy as np
import pytest

from wingbeat.control import split_cycle as SC
from wingbeat.params import load_params, with_dotted


@pytest.mark.parametrize("limits", [{}, {"split_cycle.amplitude_min_deg": 35.0, "split_cycle.amplitude_max_deg": 70.0,
                                         "split_cycle.split_min": 0.3, "split_cycle.split_max": 0.65,
                                         "controller.beta_max_deg": 12.0}])
def test_the_allocation_clips_to_the_configured_box_in_radians(params, monkeypatch, limits):
    """Inputs u = (amplitude L, R [rad], split L, R [1], beta [rad]) (split_cycle.INPUT_UNITS): the box
    must be the [split_cycle] and controller limits converted so, and a demand far beyond it must land
    on its faces.  The trim and Jacobian (slow, and not what is checked) are stubbed: the identity."""
    p = with_dotted(params, limits)
    u0 = np.array([1.0, 1.0, 0.5, 0.5, 0.0])
    monkeypatch.setattr(SC, "flight_setup", lambda *a, **k: None)
    monkeypatch.setattr(SC, "jacobian", lambda *a, **k: (u0, np.eye(5)))
    ctrl = SC.split_cycle_controller(p)
    sc, c = p.split_cycle, p.controller
    lower = [math.radians(sc.amplitude_min_deg)] * 2 + [sc.split_min] * 2 + [-math.radians(c.beta_max_deg)]
    upper = [math.radians(sc.amplitude_max_deg)] * 2 + [sc.split_max] * 2 + [math.radians(c.beta_max_deg)]
    assert SC.INPUT_UNITS == ("rad", "rad", "1", "1", "rad")
    np.testing.assert_allclose(np.asarray(ctrl.lower), lower, rtol=1e-15)
    np.testing.assert_allclose(np.asarray(ctrl.upper), upper, rtol=1e-15)
    for sign, face in ((1.0, upper), (-1.0, lower)):
        u, clipped = ctrl.allocate(ctrl.u_trim, ctrl.hover + sign * 100.0)
        np.testing.assert_allclose(np.asarray(u), face, rtol=1e-15)
        assert bool(clipped)


def test_the_controllers_body_model_has_the_vehicles_inertia(monkeypatch):
    """wingbeat-physical derives its inertia from its geometry (J_xx 1.16e-7, not the given 3e-4 it
    does not use): the controller must design for the inertia the vehicle flies with.  Designing for
    3e-4 crashed it at 0.29 s in hover (the full-authority controller, built the same way, at 0.25 s)."""
    p = load_params("wingbeat-physical")
    monkeypatch.setattr(SC, "flight_setup", lambda *a, **k: None)
    monkeypatch.setattr(SC, "jacobian", lambda *a, **k: (np.array([1.0, 1.0, 0.5, 0.5, 0.0]), np.eye(5)))
    ctrl = SC.split_cycle_controller(p)
    np.testing.assert_array_equal(np.asarray(ctrl.inertia), p.body.inertia_diagonal)  # copied, not computed
    assert p.body.inertia_diagonal[0] < 1e-3 * p.body.J_xx  # the given value is another one
