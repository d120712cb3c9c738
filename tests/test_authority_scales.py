"""Control authority's units (wingbeat.authority.scales): each input's half range over the actuator box."""

import math

import numpy as np
import pytest

from wingbeat.analysis import authority as au
from wingbeat.params import with_dotted


@pytest.mark.parametrize("limits", [{}, {"controller.k_min": 1.3e-3, "controller.k_max": 6.9e-3,
                                         "controller.psi0_max_deg": 25.0, "controller.beta_max_deg": 11.0}])
def test_input_scales_are_the_half_ranges_of_the_actuator_box(params, limits):
    """A scaled input of +-1 spans the box (docs: "per actuator half range"): k_rot in [k_min, k_max]
    has half range (k_max - k_min) / 2, |psi_0| <= psi0_max and |beta| <= beta_max half ranges psi0_max
    and beta_max, in radians; the wrench units are the weight (forces) and weight x R_0 (moments)."""
    p = with_dotted(params, limits)
    c = p.controller
    box = np.array([[c.k_min, c.k_max]] * 2 + [[-math.radians(c.psi0_max_deg), math.radians(c.psi0_max_deg)]] * 2
                   + [[-math.radians(c.beta_max_deg), math.radians(c.beta_max_deg)]])
    inputs, wrench = au.scales(p)
    np.testing.assert_allclose(inputs, (box[:, 1] - box[:, 0]) / 2, rtol=1e-15)
    np.testing.assert_allclose(wrench, [p.weight] * 3 + [p.weight * p.body.R_0] * 3, rtol=1e-15)
