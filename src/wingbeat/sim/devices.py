"""A batch divided among JAX's devices: the flights of ``fly_batch``, the environments of a vector env.

On a CPU, JAX has one device unless ``XLA_FLAGS=--xla_force_host_platform_device_count=N`` is set
before JAX starts; with one per core, a divided batch runs on every core.  Each device computes its
share with vectors of another width, so a flight's or an env's numbers can differ from an undivided
run by rounding (a few ulps).
"""

from __future__ import annotations

import warnings

import jax
import numpy as np

AXIS = "batch"
_warned: set = set()  # (batch, devices) said once a process: a vector env jits its reset and its step


def batch_sharding(n: int):
    """A sharding that divides a leading axis of ``n`` evenly among the devices; None with one device,
    or when ``n`` does not divide evenly (the batch then runs on the first device, with a warning)."""
    from jax.sharding import Mesh, NamedSharding, PartitionSpec

    devices = jax.devices()
    if len(devices) < 2:
        return None
    if n % len(devices):
        if (n, len(devices)) in _warned:
            return None
        _warned.add((n, len(devices)))
        warnings.warn(f"a batch of {n} does not divide evenly among the {len(devices)} devices: it runs on one "
                      f"(a multiple of {len(devices)} runs on all)", UserWarning, stacklevel=3)
        return None
    return NamedSharding(Mesh(np.array(devices), (AXIS,)), PartitionSpec(AXIS))


def batch_jit(fn, n: int):
    """``jax.jit(fn)`` for a batch of ``n`` rows, the leading axis of every argument and result: refused
    in one line, when traced, for an argument of another length.  With several devices and ``n``
    dividing evenly (:func:`batch_sharding`), every argument and result is divided among them, each
    device running ``fn`` on its own share (``jax.shard_map``): no call waits for the other devices.  A
    program that JAX itself partitions joins them wherever it reduces over the batch (a vector env's
    "is any env done?"), and a long loop of such calls dispatched without waiting makes XLA:CPU's
    collectives time out (40 s) and abort the process.  So ``fn`` must treat the rows independently
    (a ``vmap``, or a reduction whose answer only saves work)."""
    from ..errors import InputError

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"batch: must be the number of rows, an integer >= 1 (got {n!r})")
    sharding = batch_sharding(int(n))
    local = fn if sharding is None else jax.shard_map(fn, mesh=sharding.mesh, in_specs=sharding.spec,
                                                      out_specs=sharding.spec)

    def checked(*args):  # Python at trace time only: the shapes are known then
        for leaf in jax.tree_util.tree_leaves(args):
            if np.ndim(leaf) == 0 or np.shape(leaf)[0] != n:
                raise InputError(f"batch: {n}, the leading axis of every argument, but an argument has shape "
                                 f"{np.shape(leaf)}")
        return local(*args)

    # the arguments' division left to the program (shard_map's in_specs), not to jit's in_shardings,
    # which would refuse a batch of another length with JAX's own error before the check above
    return jax.jit(checked) if sharding is None else jax.jit(checked, out_shardings=sharding)
