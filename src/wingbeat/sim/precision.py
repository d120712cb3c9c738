"""Float32 flights and environments (``numerics.precision = "float32"``; docs/conventions.md, 'Precision').

The physics is written once, for JAX's default float: a float32 flight is the same program traced
with JAX's 64-bit mode off (``jax.enable_x64(False)``), so that every constant, ``jnp.zeros`` and
Python float in it is float32, and its inputs rounded to float32.  Trims, designs, force maps and
everything the report prints are computed in float64 whatever the setting; a float32 flight starts
from the float64 trim, rounded.
"""

from __future__ import annotations

import contextlib
from typing import get_args

import jax
import numpy as np

from ..params import Precision

PRECISIONS = get_args(Precision)  # ("float64", "float32"), as the parameters allow
_NARROW = {"f": np.float32, "i": np.int32, "u": np.uint32}  # dtype kind -> its 32-bit type


def precision_of(what) -> str:
    """The precision named by ``what``: "float64", "float32", or a Params' ``numerics.precision``."""
    precision = what if isinstance(what, str) else what.numerics.precision
    if precision not in PRECISIONS:
        from ..errors import InputError

        raise InputError(f"numerics.precision: must be one of {', '.join(PRECISIONS)} (got {precision!r})")
    return precision


def precision_scope(what):
    """The context to trace and run a flight of this precision in (``what``: a precision or Params).

    For float32, JAX's 64-bit mode is off inside it: ``jax.jit`` traces a float32 program, and a
    function jitted inside it must be called inside it too (JAX keeps one compiled program per mode).
    For float64 it does nothing.  Give the compiled function float32 inputs (:func:`to_precision`)."""
    return contextlib.nullcontext() if precision_of(what) == "float64" else jax.enable_x64(False)


def _narrow(x):
    if isinstance(x, (np.ndarray, np.generic, jax.Array)) and np.dtype(x.dtype).itemsize == 8 and x.dtype.kind in _NARROW:
        return np.asarray(x).astype(_NARROW[x.dtype.kind])
    return x  # Python numbers are weakly typed (float32 in the scope), bools and objects stay


def to_precision(tree, what="float32"):
    """The pytree with its 64-bit arrays as 32-bit numpy arrays for float32 (``what``: a precision or
    Params); unchanged for float64."""
    if precision_of(what) == "float64":
        return tree
    return jax.tree_util.tree_map(_narrow, tree)
