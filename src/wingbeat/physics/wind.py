"""Moving air: steady wind, a discrete 1-cosine gust and Dryden turbulence, as world-frame fields.

A :class:`WindField` is a pytree of arrays and :func:`wind_at` a pure function of it, the time and
the position, so flights in wind stay batched (vmap over fields) and differentiable.  The wind is
the sum of three parts (world frame, z up, m/s):

- steady: a constant vector;
- gust: the discrete 1-cosine gust of MIL-F-8785C / MIL-HDBK-1797,
  w = (peak / 2) (1 - cos(2 pi (t - start) / length)) for start <= t <= start + length, else 0:
  it peaks at exactly ``peak`` at start + length / 2;
- turbulence: Dryden turbulence (MIL-F-8785C, MIL-HDBK-1797) of intensity sigma and scale length L,
  a frozen field carried past the vehicle at the velocity ``advection`` (Taylor's hypothesis): at
  position x and time t it is the series u(tau) at tau = t - x . e / V (e, V: the advection's
  direction and speed).  Its components along e (longitudinal), z x e (lateral) and z (vertical) have
  the Dryden spectra

      H_u(s) = sigma sqrt(2 L / (pi V)) / (1 + T s),
      H_v(s) = H_w(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) T s) / (1 + T s)^2,   T = L / V,

  driven by unit white noise; so each has variance sigma^2 and u has the correlation time L / V.
  The series is drawn once per flight (numpy, seeded) and interpolated linearly in tau.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np


class WindField(NamedTuple):
    steady: jnp.ndarray          # (3,) [m/s]
    gust_peak: jnp.ndarray       # (3,) [m/s]
    gust_start: jnp.ndarray      # [s]
    gust_length: jnp.ndarray     # [s]; 0: no gust
    turbulence: jnp.ndarray      # (n, 3) world-frame samples of the frozen field at tau = tau_0 + k dt [m/s]
    turbulence_t0: jnp.ndarray   # tau_0 [s]
    turbulence_dt: jnp.ndarray   # [s]
    advection: jnp.ndarray       # (3,) velocity carrying the frozen field [m/s]


def gust(field: WindField, t):
    """The 1-cosine gust at time t (3,)."""
    phase = (t - field.gust_start) / jnp.where(field.gust_length > 0, field.gust_length, 1.0)
    on = (phase >= 0) & (phase <= 1) & (field.gust_length > 0)
    return jnp.where(on, 0.5 * (1.0 - jnp.cos(2 * jnp.pi * phase)), 0.0) * field.gust_peak


def turbulence(field: WindField, t, position):
    """The frozen Dryden field at time t and world position (3,)."""
    adv = field.advection
    tau = t - jnp.dot(jnp.asarray(position), adv) / jnp.dot(adv, adv)
    # linear between the samples of the uniform grid (held at its ends): an index, not a search
    x = jnp.clip((tau - field.turbulence_t0) / field.turbulence_dt, 0.0, field.turbulence.shape[0] - 1.0)
    i = jnp.minimum(jnp.floor(x).astype(int), field.turbulence.shape[0] - 2)
    frac = x - i
    return (1.0 - frac) * field.turbulence[i] + frac * field.turbulence[i + 1]


def wind_at(field: WindField, t, position):
    """The wind (world frame, m/s) at time t and position: steady + gust + turbulence, a tuple."""
    w = field.steady + gust(field, t) + turbulence(field, t, jnp.stack(position))
    return (w[0], w[1], w[2])


def axes(advection) -> np.ndarray:
    """Rows: the longitudinal (along the advection), lateral (z x e) and vertical unit vectors."""
    e = np.asarray(advection, float) / np.linalg.norm(advection)
    lateral = np.cross([0.0, 0.0, 1.0], e)
    if np.linalg.norm(lateral) < 1e-9:  # carried straight up or down
        lateral = np.array([0.0, 1.0, 0.0])
    lateral /= np.linalg.norm(lateral)
    return np.stack([e, lateral, np.cross(e, lateral)])


def dryden_series(sigma: float, scale: float, speed: float, dt: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """n samples (n, 3) of the Dryden longitudinal, lateral and vertical components at step dt.

    The forming filters are discretised by scipy.signal (zero-order hold) and driven by white noise of
    one-sided spectral density 1 (rad/s), i.e. samples of variance pi / dt; each filter starts in its
    stationary state by running it over a lead-in of 20 correlation times first."""
    from scipy import signal

    T = scale / speed
    forms = [([sigma * math.sqrt(2 * scale / (math.pi * speed))], [T, 1.0]),
             ([sigma * math.sqrt(scale / (math.pi * speed)) * math.sqrt(3) * T, sigma * math.sqrt(scale / (math.pi * speed))],
              [T * T, 2 * T, 1.0])]
    lead = math.ceil(20 * T / dt)
    white = rng.standard_normal((lead + n, 3)) * math.sqrt(math.pi / dt)
    out = np.empty((n, 3))
    for i, (num, den) in enumerate((forms[0], forms[1], forms[1])):
        b, a, _ = signal.cont2discrete((num, den), dt, method="zoh")
        out[:, i] = signal.lfilter(np.ravel(b), a, white[:, i])[lead:]
    return out


def wind_field(steady=(0.0, 0.0, 0.0), gust_peak=(0.0, 0.0, 0.0), gust_start: float = 0.0, gust_length: float = 0.0,
               sigma: float = 0.0, scale: float = 1.0, speed: float = 1.0, duration: float = 10.0, dt: float = 0.01,
               seed: int = 0, margin_m: float = 5.0, heading_deg: float = 0.0) -> WindField:
    """A WindField; the turbulence covers ``duration`` plus ``margin_m`` of travel each way.

    The frozen turbulence travels along the steady wind when there is one, else horizontally at
    ``heading_deg`` from +x (towards +y), at ``speed``."""
    steady = np.asarray(steady, float)
    heading = math.radians(heading_deg)
    direction = steady if np.linalg.norm(steady) > 0 else np.array([math.cos(heading), math.sin(heading), 0.0])
    advection = speed * direction / np.linalg.norm(direction)
    extra = margin_m / speed
    n = math.ceil((duration + 2 * extra) / dt) + 1
    series = np.zeros((n, 3))  # the same shape with or without turbulence, so that fields batch
    if sigma > 0:
        # independent of the noise stream drawn from the same seed (scenarios.noise)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
        series = dryden_series(sigma, scale, speed, dt, n, rng) @ axes(advection)
    return WindField(steady, np.asarray(gust_peak, float), np.asarray(float(gust_start)),
                     np.asarray(float(gust_length)), series, np.asarray(-extra), np.asarray(float(dt)), advection)


__all__ = ["WindField", "gust", "turbulence", "wind_at", "dryden_series", "wind_field", "axes"]
