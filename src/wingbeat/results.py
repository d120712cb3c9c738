"""Writing results safely: every file appears whole or not at all, and a Ctrl-C waits for it."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import signal
import threading
from pathlib import Path


@contextlib.contextmanager
def ctrl_c_held():
    """Hold a Ctrl-C (SIGINT) back until the block has ended, then deliver it.

    A KeyboardInterrupt raised inside xarray's netCDF writer can leave its file lock taken: the
    writer's own clean-up then waits for that lock forever.  Writes are short, so the wait is too."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        yield  # signals reach only the main thread; None: a handler not set from Python, left alone
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            signal.raise_signal(signal.SIGINT)  # to the handler that was there: KeyboardInterrupt, usually


@contextlib.contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it over ``path`` only if the block succeeds.

    The file is created with mode 0666 less the user's umask, like any other file (not mkstemp's 0600)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.stem}.{secrets.token_hex(8)}.tmp{path.suffix}"  # the suffix tells writers the format
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_netcdf(ds, path: Path) -> Path:
    """An xarray Dataset, or a :class:`wingbeat.sim.scenarios.Trajectory`, as netCDF4 (a Ctrl-C meanwhile
    takes effect once it is written: :func:`ctrl_c_held`)."""
    with ctrl_c_held(), atomic_path(path) as tmp:
        if hasattr(ds, "to_netcdf"):
            ds.to_netcdf(tmp, format="NETCDF4")
        else:
            _write_trajectory(ds, tmp)
    return Path(path)


def _write_trajectory(traj, path: Path) -> None:
    """A Trajectory written with netCDF4 itself, encoded as xarray encodes its Dataset (floats with a
    NaN fill value, strings variable-length), so that ``xarray.load_dataset`` reads back the same
    Dataset; without importing xarray and dask, which cost more than the flight."""
    import netCDF4
    import numpy as np

    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        for name, (values, _) in traj.coords.items():
            nc.createDimension(name, len(values))
        columns = {**traj.variables, **{name: ((name,), values, meta) for name, (values, meta) in traj.coords.items()}}
        for name, (dims, values, meta) in columns.items():
            values = np.asarray(values)
            text = values.dtype.kind in "US"
            var = nc.createVariable(name, str if text else values.dtype, dims,
                                    fill_value=np.nan if values.dtype.kind == "f" else None)
            var.setncatts(meta)
            var[:] = values.astype(object) if text else values
        nc.setncatts(traj.attrs)


def write_text(text: str, path: Path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(obj, path: Path) -> Path:
    return write_text(json.dumps(obj, indent=2) + "\n", path)
