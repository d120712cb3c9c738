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


def split_jit(fn, sharding):
    """``jax.jit(fn)`` with every argument and result divided by ``sharding`` (batch_sharding's), each
    device running ``fn`` on its own share (``jax.shard_map``): no step waits for the other devices.  A
    program that JAX itself partitions joins them wherever it reduces over the batch (a vector env's
    "is any env done?"), and a long loop of such calls dispatched without waiting makes XLA:CPU's
    collectives time out (40 s) and abort the process.  So ``fn`` must treat the rows of the batch
    independently (a ``vmap``, or a reduction whose answer only saves work)."""
    local = jax.shard_map(fn, mesh=sharding.mesh, in_specs=sharding.spec, out_specs=sharding.spec)
    return jax.jit(local, in_shardings=sharding, out_shardings=sharding)
