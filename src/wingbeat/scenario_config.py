"""What a flight experiment of Section 7 is, as validated data (light: no JAX, no xarray).

A scenario fixes what happens when (targets, pitch references, an impulse) and what the
controller's sensors add (white noise with a seed); :mod:`wingbeat.scenarios` flies it.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .errors import validated

SCENARIOS = ("hover-takeoff", "pitch-tracking", "target-seek", "perturbation")
DEFAULT_TARGET = {"hover-takeoff": (0.0, 0.0, 1.0), "pitch-tracking": (0.0, 0.0, 0.0),
                  "target-seek": (1.0, 1.0, 1.0), "perturbation": (0.0, 0.0, 0.0)}
PITCH_STEPS = ((1.0, 2.0), (2.0, 4.0), (3.0, 2.0), (4.0, -2.0), (5.0, 0.0))  # (time s, pitch deg)
# Section 7.5: a 7 ms blow from the right-front (body frame: pushing back and to the left), with a
# torque that jumps roll, pitch and yaw by about 2 deg each.
IMPULSE_FORCE = (-0.1414, 0.1414, 0.0)
IMPULSE_TORQUE = (-0.0173, -0.0173, 0.0173)


class Scenario(BaseModel):
    """One flight experiment.  Times in s, positions in m, noise in mm and deg (standard deviations)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Literal["hover-takeoff", "pitch-tracking", "target-seek", "perturbation"]
    duration_s: float = Field(6.0, gt=0, le=600)
    event_time_s: float = Field(1.0, ge=0)
    target_m: tuple[float, float, float] | None = None
    pitch_steps: tuple[tuple[float, float], ...] | None = None
    noise_pos_mm: float = Field(0.0, ge=0, le=1000)
    noise_ang_deg: float = Field(0.0, ge=0, le=90)
    seed: int = Field(0, ge=0)
    impulse_force_N: tuple[float, float, float] = IMPULSE_FORCE
    impulse_torque_Nm: tuple[float, float, float] = IMPULSE_TORQUE
    impulse_duration_s: float = Field(7e-3, ge=0, le=1)

    @field_validator("target_m")
    @classmethod
    def _near(cls, v):
        if v is not None and (not all(map(math.isfinite, v)) or math.dist(v, (0, 0, 0)) > 100):
            raise ValueError("target must be finite and within 100 m of the start")
        return v

    @model_validator(mode="after")
    def _defaults(self) -> Scenario:
        values = [self.duration_s, self.event_time_s, *self.impulse_force_N, *self.impulse_torque_Nm]
        if not all(map(math.isfinite, values)):
            raise ValueError("times, forces and torques must be finite")
        if self.target_m is None:
            object.__setattr__(self, "target_m", DEFAULT_TARGET[self.name])
        if self.pitch_steps is None:
            object.__setattr__(self, "pitch_steps", PITCH_STEPS if self.name == "pitch-tracking" else ())
        for _, pitch in self.pitch_steps:
            if abs(pitch) > 30:
                raise ValueError("pitch references must stay within +-30 deg")
        return self

    @property
    def has_impulse(self) -> bool:
        return self.name == "perturbation"


def make_scenario(names: dict[str, str] | None = None, **fields) -> Scenario:
    """A validated :class:`Scenario`; a bad field is an InputError naming it (or ``names[field]``) and its rule."""
    return validated(Scenario, fields, names)
