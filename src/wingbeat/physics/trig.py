"""Sine and cosine as elementwise arithmetic, which XLA:CPU vectorises (a flight's scanned wing substeps).

XLA:CPU (jaxlib 0.10.2) compiles ``jnp.sin`` and ``jnp.cos`` to a call of the C library's scalar
function for each element, which no compiler flag changes.  Measured with ``perf`` on 1024 batched
target seeks (paper's wings, one core), those calls took three quarters of the flight's time.  The
same functions written as arithmetic (a reduction by pi/2, then a polynomial on [-pi/4, pi/4])
compile to vector instructions: 16 -> 2-3 ns an element in float64 on the machine of docs/api.md.
They cost compile time for every copy in a program, so :func:`wingbeat.physics.vehicle.multirate_step`
uses them in its scanned substeps only (and :func:`wingbeat.physics.wind.gust` for the gust's profile),
and only where LLVM optimises (docs/conventions.md, "Sine and cosine").

- float64: fdlibm's reduction in one Cody-Waite step (pi/2 in two parts, the first with 33
  significant bits, the remainder kept as a tail) and its kernels __kernel_sin and __kernel_cos
  (Sun Microsystems 1993, as in FreeBSD's and musl's libm).  Within 1 ulp of the correctly rounded
  value for |x| < 1.6e6 (2^20 pi/2, where n pi/2 stops being exact), except within 1e-10 |n| of
  n pi/2, where the absolute error stays below 2e-26 |n| (fdlibm takes a second step there, which
  cost 9 % of a flight's time and is not needed at this size: the pitch is never that close to a
  right angle for long, and omega t carries an error of 1e-16 |omega t| already).
- float32: Cephes' sinf and cosf (Moshier 1989: pi/2 in three parts, minimax polynomials): within
  2 ulp for |x| <= 4, and within 2^-23 (one float32 ulp of 1) of the exact value for |x| < 1.6e6.
  Near a zero of a large argument the relative error grows, but x itself is uncertain there by
  2^-24 |x|, far more.

Derivatives are exact: d sin = cos dx, d cos = -sin dx (``jax.custom_jvp``), to any order.  The
function is jitted, so that a program traces it once for each shape, not at every call.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

# float64 (fdlibm): 2/pi, then pi/2 = P1 + P1T, P1 with 33 significant bits (n P1 exact for |n| < 2^20)
INV_PIO2 = 6.36619772367581382433e-01
P1, P1T = 1.57079632673412561417e+00, 6.07710050650619224932e-11
SIN = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
       2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
COS = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
       -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)

# float32 (Cephes): pi/2 = F1 + F2 + F3, F1 and F2 short enough that n F1 and n F2 are exact for |n| < 2^13
F1, F2, F3 = 1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8
SIN_F = (-1.6666654611e-1, 8.3321608736e-3, -1.9515295891e-4)
COS_F = (4.166664568298827e-2, -1.388731625493765e-3, 2.443315711809948e-5)


def _horner(z, coefficients):
    out = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        out = c + z * out
    return out


def _reduced64(x):
    """n and y0 + y1 = x - n pi/2 (|y0| <= pi/4 + ulp), to about 2e-26 |n| (fdlibm's first step)."""
    n = jnp.round(x * INV_PIO2)
    r = x - n * P1  # exact
    w = n * P1T
    y0 = r - w
    return n, y0, (r - y0) - w


def _kernels64(y0, y1):
    """fdlibm's __kernel_sin(y0, y1, 1) and __kernel_cos(y0, y1) on |y0| <= pi/4."""
    z = y0 * y0
    v = z * y0
    s = y0 - ((z * (0.5 * y1 - v * _horner(z, SIN[1:])) - y1) - v * SIN[0])
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * (z * _horner(z, COS)) - y0 * y1))
    return s, c


def _sincos32(x):
    """n, and Cephes' sinf and cosf kernels at x - n pi/2 (float32 throughout)."""
    n = jnp.round(x * INV_PIO2)
    y = ((x - n * F1) - n * F2) - n * F3
    z = y * y
    return n, y + y * z * _horner(z, SIN_F), 1.0 - 0.5 * z + z * z * _horner(z, COS_F)


@jax.custom_jvp
@jax.jit
def sincos(x):
    """(sin x, cos x), elementwise, for float64 or float32 ``x`` (any other real type: as float)."""
    x = jnp.asarray(x)
    if x.dtype not in (jnp.float32, jnp.float64):
        x = x.astype(float)
    if x.dtype == jnp.float32:
        n, s, c = _sincos32(x)
    else:
        n, y0, y1 = _reduced64(x)
        s, c = _kernels64(y0, y1)
    half = jnp.floor(0.5 * n)
    odd = n != 2.0 * half                     # quadrants 1 and 3: sine and cosine swap
    flip = half != 2.0 * jnp.floor(0.5 * half)  # quadrants 2 and 3: the sine changes sign
    sin = jnp.where(odd, c, s)
    cos = jnp.where(odd, s, c)
    return jnp.where(flip, -sin, sin), jnp.where(flip != odd, -cos, cos)


@sincos.defjvp
def _sincos_jvp(primals, tangents):
    (x,), (dx,) = primals, tangents
    s, c = sincos(x)
    return (s, c), (c * dx, -s * dx)


def library_sincos(x):
    """(jnp.sin x, jnp.cos x): the C library's, one call an element; compiles faster where it is unrolled."""
    return jnp.sin(x), jnp.cos(x)


def sin(x):
    """sin x (:func:`sincos`)."""
    return sincos(x)[0]


def cos(x):
    """cos x (:func:`sincos`)."""
    return sincos(x)[1]
