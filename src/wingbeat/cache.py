"""The on-disk cache: hover trims, traced flights and JAX's compiled executables, reused by every later process.

It lives in the user cache folder (platformdirs), or in ``$WINGBEAT_CACHE_DIR``; setting that to
``off`` turns both caches off.  Deleting the folder changes no result, only the time: an entry
that is missing, unreadable or from another version is recomputed.  Entries are keyed by a hash
of everything they depend on and of the package version, and are written atomically.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
from pathlib import Path

from . import __version__
from .results import write_json, atomic_path

ENV = "WINGBEAT_CACHE_DIR"
# JAX stores an executable only if compiling it took this long [s]: a flight's compile does, small ones don't
COMPILE_TIME_MIN_S = 0.2


def folder() -> Path | None:
    """The cache folder, or None when ``$WINGBEAT_CACHE_DIR`` is ``off``."""
    chosen = os.environ.get(ENV)
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    import platformdirs

    return Path(platformdirs.user_cache_dir("wingbeat"))


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """A hash of the package's own source files, in every folder: an edited integrator never reuses a
    stale entry.  Each file's path (relative, sorted) and contents: the same on every machine."""
    digest = hashlib.sha256()
    package = Path(__file__).parent
    for path in sorted(package.rglob("*.py"), key=lambda p: p.relative_to(package).as_posix()):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def key(*parts, code: bool = True) -> str:
    """A hash of ``parts`` (JSON-serialisable) and, with ``code``, of the package version, its source
    files and ``$XLA_FLAGS`` (which move compiled results by rounding: compile_flags.py).  Without: what
    data shipped with the package is filed under (checked against the code by the tests instead)."""
    from .compile_flags import flags

    text = json.dumps([__version__, source_fingerprint(), flags(), *parts] if code else list(parts), sort_keys=True,
                      separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _entry(kind: str, name: str) -> Path | None:
    root = folder()
    return None if root is None else root / kind / f"{name}.json"


def load(kind: str, name: str):
    """The object stored under ``kind/name``, or None (no cache, no entry, or an unreadable one)."""
    path = _entry(kind, name)
    try:
        return json.loads(path.read_text()) if path is not None else None
    except (OSError, ValueError):
        return None


def store(kind: str, name: str, obj) -> None:
    """Store ``obj`` (JSON) under ``kind/name``; a cache that cannot be written is skipped."""
    path = _entry(kind, name)
    if path is not None:
        try:
            write_json(obj, path)
        except OSError:
            pass


_compile_cache_on = False


def use_compilation_cache() -> None:
    """Point JAX's persistent compilation cache at ``<cache folder>/jax`` (once per process).

    A folder the user gave JAX itself (``JAX_COMPILATION_CACHE_DIR``) is kept.  The compile log
    (:mod:`wingbeat.compile_log`) starts here too: wherever the package computes."""
    global _compile_cache_on
    from .compile_flags import wide_vectors
    from .compile_log import start

    wide_vectors()  # before JAX first computes (it reads $XLA_FLAGS then)
    start()
    root = folder()
    if _compile_cache_on or root is None or os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return
    import jax

    jax.config.update("jax_compilation_cache_dir", str(root / "jax"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", COMPILE_TIME_MIN_S)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    _compile_cache_on = True


_exported: dict = {}  # (cache folder, entry name) -> the exported computation as a jitted function, loaded in this process
_entries: dict = {}   # (name, argument tree and types, source, folder) -> entry name: hashed once per process


def exported(name: str, fn, jitted, args: tuple):
    """A function that gives ``jitted(*a)`` (``jitted`` is ``jax.jit(fn)``) for arguments ``a`` of the
    structure, types and shapes of ``args``, without tracing ``fn`` again in a later process.

    Tracing a flight (thousands of small operations) takes longer than running it.  The first call
    exports the traced computation (``jax.export``) into ``<cache folder>/exported``, keyed by a hash
    of the arguments' structure, types and shapes, the package's source, and the JAX version and
    backend; later processes deserialize it, and JAX's compilation cache supplies the executable.
    The same computation, compiled the same way: the numbers are the same to the last bit.  The
    function is jitted, so that a call costs what one of ``jitted`` does (a flight flown in segments
    calls it often: scenarios.SEGMENT_TICKS).  ``fn`` must depend on the package's own code only (no
    plug-ins: their source is not hashed).  With no cache folder it is ``jitted``.
    """
    import jax
    import numpy as np
    from jax import export

    root = folder()
    if root is None:
        return jitted
    leaves, tree = jax.tree_util.tree_flatten(args)
    types = tuple((type(x).__name__, np.shape(x), np.dtype(x.dtype if hasattr(x, "dtype") else np.result_type(x)).name)
                  for x in leaves)
    x64 = bool(jax.config.jax_enable_x64)  # off: a float32 program (sim/precision.py), its Python floats float32
    seen = (name, tree, types, x64, source_fingerprint(), str(root))
    entry = _entries.get(seen)
    if entry is None:
        entry = _entries[seen] = key("exported", name, str(tree), [list(t) for t in types], x64, jax.__version__,
                                     jax.default_backend())  # the source too
    if (root, entry) not in _exported:  # a process whose cache folder changed fills the new one too
        path = root / "exported" / f"{entry}.pickle"
        try:
            blob, out_tree = pickle.loads(path.read_bytes())
            exp = export.deserialize(bytearray(blob))
        except Exception:  # missing, unreadable or of another layout: export again
            exp, out_tree = _export(fn, tree, leaves)
            _store_bytes(path, pickle.dumps((exp.serialize(), out_tree)))

        def call(*a, exp=exp, out_tree=out_tree):
            return jax.tree_util.tree_unflatten(out_tree, exp.call(*jax.tree_util.tree_leaves(a)))

        # every argument and result on the one device, stated: an argument that a jitted call gave (the
        # flight's state, segment after segment) would otherwise lower with its sharding, and compile again
        one = jax.sharding.SingleDeviceSharding(jax.devices()[0])
        _exported[root, entry] = jax.jit(call, in_shardings=one, out_shardings=one)
    return _exported[root, entry]


def exported_call(name: str, fn, jitted, args: tuple):
    """``jitted(*args)`` through :func:`exported`: not traced again in a later process."""
    return exported(name, fn, jitted, args)(*args)


def _export(fn, tree, leaves):
    """``fn`` traced as a function of the flattened arguments, and the tree of its results."""
    import jax
    from jax import export

    out = {}

    def flat(*leaves):
        result, out["tree"] = jax.tree_util.tree_flatten(fn(*jax.tree_util.tree_unflatten(tree, leaves)))
        return result

    return export.export(jax.jit(flat))(*leaves), out["tree"]


def _store_bytes(path: Path, data: bytes) -> None:
    try:
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
    except OSError:
        pass
