"""Moving air: steady wind, a discrete 1-cosine gust and Dryden turbulence, as world-frame fields.

A :class:`WindField` is a pytree of arrays and :func:`wind_at` a pure function of it, the time and
the position, so flights in wind stay batched (vmap over fields) and differentiable.  The wind is
the sum of three parts (world frame, z up, m/s):

- steady: a constant vector;
- gust: the discrete 1-cosine gust of MIL-F-8785C / MIL-HDBK-1797,
  w = (peak / 2) (1 - cos(2 pi (t - start) / length)) for start <= t <= start + length, else 0:
  it peaks at exactly ``peak`` at start + length / 2;
- turbulence: Dryden turbulence (MIL-F-8785C, MIL-HDBK-1797), one series u(tau) per axis, each the
  output of a forming filter driven by unit white noise.  Its components along e (longitudinal),
  z x e (lateral) and z (vertical), e the mean wind's direction (else a heading), have the spectra

      H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s),
      H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2,   T_i = L_i / V,

  (H_w as H_v), so each has variance sigma_i^2 and u has the correlation time T_u.  The per-axis
  sigma_i and L_i are given, or set by MIL-F-8785C's low-altitude rules (:func:`low_altitude`).
  Three models say what V is and where the series is read (docs/conventions.md, "Moving air"):

  - ``frozen`` (the default, as before): a frozen field carried past the vehicle at the velocity
    ``advection`` of a chosen speed, along the steady wind or a heading (Taylor's hypothesis with a
    fictitious speed when there is no wind): at x and t it is u(t - x . e / V);
  - ``taylor``: the same frozen field carried by the mean wind itself, V = |steady|: valid when the
    mean wind is much larger than sigma;
  - ``temporal``: no Taylor's hypothesis; the field is one time series, the same at every point
    (a hovering vehicle stays within a small part of L), with the Dryden spectra in time
    and the correlation times T_i = L_i / V, V = sqrt(|steady|^2 + sigma^2) (sigma the rms of the
    three sigma_i): eddies are swept past a point by the mean wind and by the energy-containing eddies
    themselves (Tennekes 1975, random sweeping), so at hover T_i = L_i / sigma, and in a strong wind
    T_i tends to Taylor's L_i / |steady|.

  The series is drawn once per flight (numpy, seeded) and interpolated linearly in tau.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from ..compile_flags import optimising
from ..errors import InputError
from .trig import library_sincos, sincos


class WindField(NamedTuple):
    steady: jnp.ndarray          # (3,) [m/s]
    gust_peak: jnp.ndarray       # (3,) [m/s]
    gust_start: jnp.ndarray      # [s]
    gust_length: jnp.ndarray     # [s]; 0: no gust
    turbulence: jnp.ndarray      # (n, 3) world-frame samples of the frozen field at tau = tau_0 + k dt [m/s]
    turbulence_t0: jnp.ndarray   # tau_0 [s]
    turbulence_dt: jnp.ndarray   # [s]
    advection: jnp.ndarray       # (3,) velocity carrying the frozen field [m/s]; never 0
    frozen: jnp.ndarray          # 1: tau = t - x . e / V (frozen, taylor); 0: tau = t (temporal)


def gust(field: WindField, t):
    """The 1-cosine gust at time t (3,)."""
    phase = (t - field.gust_start) / jnp.where(field.gust_length > 0, field.gust_length, 1.0)
    on = (phase >= 0) & (phase <= 1) & (field.gust_length > 0)
    # trig's cosine where LLVM vectorises it: a batch computes this at every body stage, for every
    # component of the wind (XLA:CPU fuses it into each), and the C library's took a tenth of a
    # turbulent batch's time (docs/conventions.md, "Sine and cosine")
    cos = (sincos if optimising() else library_sincos)(2 * jnp.pi * phase)[1]
    return jnp.where(on, 0.5 * (1.0 - cos), 0.0) * field.gust_peak


def turbulence(field: WindField, t, position):
    """The Dryden field at time t and world position (3,)."""
    adv = field.advection
    # frozen = 1 multiplies exactly: the frozen fields' numbers are those of before the temporal model
    tau = t - field.frozen * (jnp.dot(jnp.asarray(position), adv) / jnp.dot(adv, adv))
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


FOOT = 0.3048  # m
MODELS = ("frozen", "taylor", "temporal")


def low_altitude(altitude_m: float, wind_6m_m_s: float) -> tuple[np.ndarray, np.ndarray]:
    """MIL-F-8785C's low-altitude (h < 1000 ft) Dryden intensities and scale lengths, as (sigma, L),
    each (3,) in (longitudinal, lateral, vertical) order, m/s and m.

    In feet: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2; sigma_w = 0.1 W_20 (W_20 the wind at
    20 ft = 6 m), sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4."""
    h = altitude_m / FOOT
    k = 0.177 + 0.000823 * h
    sigma_w = 0.1 * wind_6m_m_s
    sigma_u = sigma_w / k ** 0.4
    scale_u = h / k ** 1.2 * FOOT
    return np.array([sigma_u, sigma_u, sigma_w]), np.array([scale_u, scale_u, altitude_m])


def _per_axis(value) -> tuple[float, float, float]:
    """A scalar for all three axes, or three values (longitudinal, lateral, vertical), as floats."""
    v = np.broadcast_to(np.asarray(value, float), (3,))
    return tuple(float(x) for x in v)


def dryden_filters(sigma, scale, speed: float) -> list[tuple[list[float], list[float]]]:
    """The forming filters (numerator, denominator: polynomials in s, highest power first) of the
    longitudinal, lateral and vertical components at speed V; sigma and scale: one value or three."""
    out = []
    for i, (sig, L) in enumerate(zip(_per_axis(sigma), _per_axis(scale))):
        T = L / speed
        if i == 0:
            out.append(([sig * math.sqrt(2 * L / (math.pi * speed))], [T, 1.0]))
        else:
            gain = sig * math.sqrt(L / (math.pi * speed))
            out.append(([gain * math.sqrt(3) * T, gain], [T * T, 2 * T, 1.0]))
    return out


def dryden_series(sigma, scale, speed: float, dt: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """n samples (n, 3) of the Dryden longitudinal, lateral and vertical components at step dt;
    sigma and scale: one value for all three axes or three.

    The forming filters are discretised by scipy.signal (zero-order hold) and driven by white noise of
    one-sided spectral density 1 (rad/s), i.e. samples of variance pi / dt; each filter starts in its
    stationary state by running it over a lead-in of 20 (of the longest) correlation times first."""
    from scipy import signal

    lead = max(math.ceil(20 * (L / speed) / dt) for L in _per_axis(scale))
    white = rng.standard_normal((lead + n, 3)) * math.sqrt(math.pi / dt)
    out = np.empty((n, 3))
    for i, (b, a) in enumerate(_discrete_filters(_per_axis(sigma), _per_axis(scale), float(speed), float(dt))):
        out[:, i] = signal.lfilter(b, a, white[:, i])[lead:]
    return out


@functools.lru_cache(maxsize=64)
def _discrete_filters(sigma: tuple, scale: tuple, speed: float, dt: float) -> tuple:
    """:func:`dryden_filters` discretised (zero-order hold), each as (b, a): kept, because a batch's
    flights share them and scipy's conversion took most of a turbulent batch's preparation
    (256 flights: 0.29 of 0.48 s)."""
    from scipy import signal

    out = []
    for num, den in dryden_filters(sigma, scale, speed):
        b, a, _ = signal.cont2discrete((num, den), dt, method="zoh")
        b, a = np.ravel(b), np.asarray(a)
        b.flags.writeable = a.flags.writeable = False  # shared between calls
        out.append((b, a))
    return tuple(out)


def sweeping_speed(steady, sigma) -> float:
    """The temporal model's V = sqrt(|steady|^2 + sigma^2), sigma the rms of the three sigma_i [m/s]."""
    sig = np.asarray(_per_axis(sigma))
    return float(math.sqrt(float(np.dot(steady, steady)) + float(np.mean(sig * sig))))


def wind_field(steady=(0.0, 0.0, 0.0), gust_peak=(0.0, 0.0, 0.0), gust_start: float = 0.0, gust_length: float = 0.0,
               sigma=0.0, scale=1.0, speed: float = 1.0, duration: float = 10.0, dt: float = 0.01,
               seed: int = 0, margin_m: float = 5.0, heading_deg: float = 0.0, model: str = "frozen") -> WindField:
    """A WindField; sigma and scale are one value for the three axes or three (longitudinal, lateral,
    vertical; :func:`low_altitude` gives MIL-F-8785C's).

    ``model`` (module docstring): ``frozen`` carries the field at ``speed`` along the steady wind when
    there is one, else horizontally at ``heading_deg`` from +x (towards +y); ``taylor`` carries it with
    the steady wind (which it needs); ``temporal`` reads one time series everywhere, its axes along the
    steady wind or the heading.  The series covers ``duration`` plus ``margin_m / speed`` s each way
    (``margin_m`` of travel in the frozen model), so that fields of one duration, dt and speed batch."""
    if model not in MODELS:
        raise InputError(f"model: must be one of {', '.join(MODELS)} (got {model!r})")
    steady = np.asarray(steady, float)
    wind_speed = float(np.linalg.norm(steady))
    if model == "taylor" and wind_speed == 0:
        raise InputError("model: 'taylor' carries the turbulence with the mean wind, and there is none (steady = 0)")
    heading = math.radians(heading_deg)
    direction = steady if wind_speed > 0 else np.array([math.cos(heading), math.sin(heading), 0.0])
    advection = steady if model == "taylor" else speed * direction / np.linalg.norm(direction)
    extra = margin_m / speed
    n = math.ceil((duration + 2 * extra) / dt) + 1
    series = np.zeros((n, 3))  # the same shape with or without turbulence, so that fields batch
    if any(s > 0 for s in _per_axis(sigma)):
        carried = {"frozen": speed, "taylor": wind_speed, "temporal": sweeping_speed(steady, sigma)}[model]
        # independent of the noise stream drawn from the same seed (scenarios.noise)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
        series = dryden_series(sigma, scale, carried, dt, n, rng) @ axes(advection)
    return WindField(steady, np.asarray(gust_peak, float), np.asarray(float(gust_start)),
                     np.asarray(float(gust_length)), series, np.asarray(-extra), np.asarray(float(dt)), advection,
                     np.asarray(0.0 if model == "temporal" else 1.0))


__all__ = ["WindField", "gust", "turbulence", "wind_at", "dryden_series", "dryden_filters", "wind_field", "axes",
           "low_altitude", "sweeping_speed", "MODELS"]
