"""Writing results safely: every file appears whole or not at all."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
from pathlib import Path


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
    """An xarray Dataset as netCDF4."""
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4")
    return Path(path)


def write_text(text: str, path: Path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(obj, path: Path) -> Path:
    return write_text(json.dumps(obj, indent=2) + "\n", path)
