"""A study's chunks on disk: each an atomically written netCDF file with its SHA-256 beside it
(``chunk-NNNNN.nc.sha256``, as ``sha256sum`` writes it), and which of them must be computed (again).
Shared by studies (wingbeat.studies.study) and sensitivity runs (wingbeat.studies.sensitivity)."""

from __future__ import annotations

import hashlib
from pathlib import Path

from ..results import atomic_path, ctrl_c_held, write_text


def _chunk_path(folder: Path, chunk: int) -> Path:
    return folder / "chunks" / f"chunk-{chunk:05d}.nc"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _sum_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def write_chunk(ds, path: Path) -> None:
    """``ds`` as netCDF at ``path``, its checksum beside it.  The checksum is in place before the
    chunk: a chunk on disk always has one (a stale one, if cut off in between: recomputed)."""
    with ctrl_c_held(), atomic_path(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4")
        write_text(f"{_sha256(tmp)}  {path.name}\n", _sum_path(path))


def chunk_fault(path: Path) -> str | None:
    """Why the chunk at ``path`` cannot be used (missing, no checksum, another checksum), or None."""
    if not path.is_file():
        return "missing"
    try:
        expected = _sum_path(path).read_text().split()[0]
    except (OSError, IndexError):
        return f"no checksum ({_sum_path(path).name})"
    if _sha256(path) != expected:
        return f"does not match its checksum ({_sum_path(path).name})"
    return None


def chunks_to_compute(folder: Path, count: int, log) -> list[int]:
    """The chunks of ``count`` to compute: missing ones, and (with one line to ``log`` each) those
    that do not match their checksum."""
    todo = []
    for c in range(count):
        fault = chunk_fault(_chunk_path(folder, c))
        if fault is not None:
            todo.append(c)
            if fault != "missing":
                log(f"wingbeat: {_chunk_path(folder, c)} {fault}: computing it again")
    return todo
