"""Per-wing strokes (wingbeat.params.Stroke): each wing's amplitude and split checked on its own."""

import math

import pytest
from pydantic import ValidationError

from wingbeat.params import Stroke


@pytest.mark.parametrize("fields, wing", [
    (dict(phi_0_deg=60.0, amplitude_offset_deg=35.0), "left"),    # left 95 deg
    (dict(phi_0_deg=60.0, amplitude_offset_deg=-35.0), "right"),  # right 95 deg
    (dict(phi_0_deg=20.0, amplitude_offset_deg=-25.0), "left"),   # left -5 deg
    (dict(phi_0_deg=20.0, amplitude_offset_deg=25.0), "right"),   # right -5 deg
    (dict(split_cycle=0.6, split_offset=0.25), "left"),           # left 0.85
    (dict(split_cycle=0.6, split_offset=-0.25), "right"),         # right 0.85
    (dict(split_cycle=0.3, split_offset=-0.15), "left"),          # left 0.15
    (dict(split_cycle=0.3, split_offset=0.15), "right"),          # right 0.15
])
def test_a_wing_out_of_range_is_refused_naming_that_wing(fields, wing):
    """The other wing is in range in every case: only a check of each wing by its own value refuses it."""
    with pytest.raises(ValidationError, match=f"the {wing} wing's"):
        Stroke(**fields)


@pytest.mark.parametrize("fields, shapes", [
    (dict(phi_0_deg=60.0, amplitude_offset_deg=30.0), ((90.0, 0.5), (30.0, 0.5))),
    (dict(phi_0_deg=45.0, amplitude_offset_deg=-45.0), ((0.0, 0.5), (90.0, 0.5))),
    (dict(split_cycle=0.5, split_offset=0.29), ((60.0, 0.79), (60.0, 0.21))),
    (dict(split_cycle=0.5, split_offset=-0.29), ((60.0, 0.21), (60.0, 0.79))),
])
def test_each_wing_at_its_limit_is_accepted(fields, shapes):
    """Both ends of [0, 90] deg are allowed for each wing, and a split just inside (0.2, 0.8) on either."""
    got = Stroke(**fields).wing_shapes()
    for (amplitude, split), (a, s) in zip(got, shapes):
        assert amplitude == pytest.approx(math.radians(a), abs=1e-15) and split == pytest.approx(s, abs=1e-12)
