"""The vectorised sine and cosine (physics/trig.py) against the C library's and exact values.

The reference is numpy's (the C library's, correctly rounded or within 1 ulp of it on any common
platform) and, near multiples of pi/2 where the remainder x - n pi/2 is all that is left, an exact Decimal value.
Our own results can move by an ulp with the machine's contraction of products and sums into FMA,
so float64 is held to 2 ulp of numpy (1 measured here) and float32 to 3 (2 measured).
"""

from decimal import Decimal, getcontext

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.physics import trig

sincos = jax.jit(trig.sincos)
PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494459")


def ulps(got, ref):
    """|got - ref| in units of the last place of ref, in ref's own precision."""
    ref = np.asarray(ref)
    return np.abs(np.asarray(got, dtype=float) - ref.astype(float)) / np.spacing(np.abs(ref)).astype(float)


@pytest.mark.parametrize("width", [4.0, 1000.0])
def test_float64_within_two_ulp_of_the_c_library(width):
    x = np.random.default_rng(0).uniform(-width, width, 200_000)
    s, c = sincos(jnp.asarray(x))
    assert ulps(s, np.sin(x)).max() <= 2 and ulps(c, np.cos(x)).max() <= 2
    # every quadrant's sign and every coefficient matter: a single flipped one misses by far more
    assert np.abs(np.asarray(s) - np.sin(x)).max() < 1e-15
    # the reduction's tail: with it 3 % of results differ from the C library's in the last bit, without it 16 %
    assert np.mean(np.asarray(s) != np.sin(x)) < 0.08 and np.mean(np.asarray(c) != np.cos(x)) < 0.08


def test_float64_near_right_angles_keeps_the_remainder():
    """fl(k pi/2) is within an ulp of a zero of sin or cos; the value there is the tiny remainder
    x - k pi/2, which the reduction must carry: held to 2e-26 |k| absolute (docs in trig.py)."""
    getcontext().prec = 60
    k = np.arange(-1000, 1001)
    x = k * (np.pi / 2)
    d = np.array([float(Decimal(float(v)) - int(n) * PI / 2) for v, n in zip(x, k)])  # exact remainders
    q = np.mod(k, 4)
    exact_sin = np.select([q == 0, q == 1, q == 2], [np.sin(d), np.cos(d), -np.sin(d)], -np.cos(d))
    exact_cos = np.select([q == 0, q == 1, q == 2], [np.cos(d), -np.sin(d), -np.cos(d)], np.sin(d))
    s, c = map(np.asarray, sincos(jnp.asarray(x)))
    for got, exact in ((s, exact_sin), (c, exact_cos)):
        assert np.all(np.abs(got - exact) <= 2e-26 * np.maximum(np.abs(k), 1) + np.spacing(np.abs(exact)))
    assert np.abs(d).max() > 1e-14  # the remainders tested are far above that bound: a zero would fail


def test_float32_within_its_own_precision():
    x = np.random.default_rng(1).uniform(-4, 4, 200_000).astype(np.float32)
    s, c = sincos(jnp.asarray(x))
    assert s.dtype == jnp.float32 and c.dtype == jnp.float32
    assert ulps(s, np.sin(x.astype(float)).astype(np.float32)).max() <= 3
    assert ulps(c, np.cos(x.astype(float)).astype(np.float32)).max() <= 3
    wide = np.random.default_rng(2).uniform(-1e5, 1e5, 200_000).astype(np.float32)
    s, c = sincos(jnp.asarray(wide))
    assert np.abs(np.asarray(s, float) - np.sin(wide.astype(float))).max() <= 2**-23
    assert np.abs(np.asarray(c, float) - np.cos(wide.astype(float))).max() <= 2**-23


def test_derivatives_are_the_other_function():
    x = jnp.linspace(-7.0, 7.0, 101)
    s, c = trig.sincos(x)
    d_sin = jax.vmap(jax.grad(trig.sin))(x)
    d2_cos = jax.vmap(jax.grad(jax.grad(trig.cos)))(x)
    np.testing.assert_array_equal(d_sin, c)
    np.testing.assert_array_equal(d2_cos, -c)
    np.testing.assert_array_equal(jax.jacfwd(trig.cos)(x).diagonal(), -s)
    assert float(trig.sin(3)) == pytest.approx(np.sin(3), abs=1e-16)  # an integer argument: as a float
