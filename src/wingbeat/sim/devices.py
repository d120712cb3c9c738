"""A batch divided among JAX's devices: the flights of ``fly_batch``, the environments of a vector env.

On a CPU, JAX has one device unless ``XLA_FLAGS=--xla_force_host_platform_device_count=N`` is set
before JAX starts; with one per core, a divided batch runs on every core.  Each device computes its
share with vectors of another width, so a flight's or an env's numbers can differ in the last bit
from an undivided run.
"""

from __future__ import annotations

import jax
import numpy as np


def batch_sharding(n: int):
    """A sharding that divides a leading axis of ``n`` evenly among the devices; None with one device,
    or when ``n`` does not divide evenly (the batch then runs on the first device)."""
    from jax.sharding import Mesh, NamedSharding, PartitionSpec

    devices = jax.devices()
    if len(devices) < 2 or n % len(devices):
        return None
    return NamedSharding(Mesh(np.array(devices), ("batch",)), PartitionSpec("batch"))
