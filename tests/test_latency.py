"""Sensor latency (wingbeat.plant.sense): a latency of any fraction of a tick, against a hand computation."""

import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.physics.body import BodyState, quaternion_zxy
from wingbeat.sim.plant import Plant, sense, sensor_start
from wingbeat.physics.vehicle import VehicleState


def _reading(k):
    """The true position at tick k: a different curve per axis, so that no two ticks or axes agree."""
    return np.array([0.01 * k * k, -0.3 * k + 0.2, 0.05 * k**3 - k])


def _state(k):
    return VehicleState(BodyState(jnp.asarray(_reading(k)), None, quaternion_zxy(0.0, 0.0, 0.0), None),
                        None, None, None, None, None)


@pytest.mark.parametrize("latency_s, ticks, fraction", [(0.003, 0, 0.3), (0.023, 2, 0.3), (0.0271, 2, 0.71)])
def test_sensors_see_the_reading_a_fraction_of_a_tick_late(latency_s, ticks, fraction):
    """Latency L = (m + f) ticks: at tick k the sensor shows (1 - f) x(k - m) + f x(k - m - 1), linear
    between the two ticks around k - L; before the start, the reading the flight started from."""
    plant = Plant(None, None, 0.01, 0.5, 1, 2).with_sensors(latency_s)
    assert plant.latency_ticks == ticks and plant.latency_fraction == pytest.approx(fraction, abs=1e-9)
    history = sensor_start(plant, _state(0))
    for k in range(8):
        history, m = sense(plant, history, _state(k), jnp.zeros(6), k)
        older, old = _reading(max(k - ticks - 1, 0)), _reading(max(k - ticks, 0))
        expected = (1 - fraction) * old + fraction * older
        np.testing.assert_allclose(np.asarray(m.position), expected, rtol=1e-12, atol=1e-12)
    assert abs(m.position[0] - _reading(7 - ticks)[0]) > 1e-3  # it is late, not the reading of tick 7 - m
