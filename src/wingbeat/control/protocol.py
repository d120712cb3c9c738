"""What a controller is given and gives: the protocol every controller speaks (docs/api.md, "Controllers").

A controller is any object with ``init(trim, start) -> state`` and ``step(state, measurement,
reference) -> (state, command)``, where ``measurement`` is a :class:`Measurement`, ``reference``
a :class:`Reference` and ``command`` a :class:`wingbeat.physics.vehicle.Command`; it may declare
the vehicle it flies (``scheme``) and name diagnostics (``DIAGNOSTICS``, ``diagnostics(state)``).
The plant (:mod:`wingbeat.sim.plant`) drives it at ``controller.rate_hz``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from ..params import Params
from ..physics.vehicle import Command  # noqa: F401  (part of the protocol: what step returns)


def samples_per_cycle(params: Params) -> int:
    """Control samples per stroke cycle: the window of the speed estimate (4 at 100 Hz / 25 Hz)."""
    return max(1, round(params.controller.rate_hz / params.stroke.frequency_hz))


class Measurement(NamedTuple):
    """What the sensors give a controller at one tick (docs/api.md, "Controllers")."""

    position: jnp.ndarray    # world position of the CoM [m], noisy when asked
    angles: jnp.ndarray      # Tait-Bryan ZXY (roll, pitch, yaw) [rad], noisy when asked
    time: jnp.ndarray = 0.0  # time since the start of the flight [s]


class Reference(NamedTuple):
    """What a controller is asked to do at one tick."""

    target: jnp.ndarray    # world position [m]
    pitch: jnp.ndarray     # body pitch [rad]


def stroke_average(past, m: Measurement):
    """The window of the last stroke cycle's measurements and its mean (angles unwrapped about the newest)."""
    newest = jnp.concatenate([m.position, m.angles])
    window = jnp.concatenate([past[1:], newest[None]], axis=0)
    offset = window - newest
    offset = offset.at[:, 3:].set(jnp.angle(jnp.exp(1j * offset[:, 3:])))  # wrap angle differences
    mean = newest + offset.mean(axis=0)
    return window, mean


def scheme_of(controller) -> str:
    """The vehicle a controller flies: "tunable-impedance", or the "split-cycle" one it declares (``scheme``)."""
    return getattr(controller, "scheme", "tunable-impedance")
