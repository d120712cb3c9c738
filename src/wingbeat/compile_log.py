"""Where a run's time goes: every program JAX traces, lowers and compiles, logged (``$WINGBEAT_COMPILE_LOG``).

With the variable naming a file, each process that computes with the package (the CLI, a study's
workers, a script, the test suite's workers and the examples they start) appends one JSON line per
event: ``{"pid", "test", "kind", "program", "seconds"}``.  ``kind`` is ``trace``, ``lower`` or
``compile``; ``test`` is pytest's current test (empty outside pytest).  A compilation that the
persistent cache answered is logged too, with the seconds the lookup took.  ``tools/compile_profile.py``
sums a log by test module and by program (:func:`summary`).  Off (the variable unset), nothing is registered.
"""

from __future__ import annotations

import collections
import json
import os
from pathlib import Path

ENV = "WINGBEAT_COMPILE_LOG"
KINDS = {"/jax/core/compile/jaxpr_trace_duration": "trace",
         "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower",
         "/jax/core/compile/backend_compile_duration": "compile"}
STAGES = tuple(KINDS.values())
_started = False


def start() -> None:
    """Log this process's compilations to ``$WINGBEAT_COMPILE_LOG``, if it is set (once per process)."""
    global _started
    path = os.environ.get(ENV)
    if _started or not path:
        return
    import jax.monitoring

    def record(event: str, seconds: float, **info) -> None:
        kind = KINDS.get(event)
        if kind is None:
            return
        line = json.dumps({"pid": os.getpid(), "test": os.environ.get("PYTEST_CURRENT_TEST", "").split(" ")[0],
                           "kind": kind, "program": info.get("fun_name", ""), "seconds": seconds})
        with open(path, "a", encoding="utf-8") as f:  # a line per write: processes sharing the file do not interleave
            f.write(line + "\n")

    jax.monitoring.register_event_duration_secs_listener(record)
    _started = True


def read(path) -> list[dict]:
    """A compile log's events, in the order written."""
    return [json.loads(line) for line in Path(path).read_text(encoding="utf-8").splitlines() if line.strip()]


def program_name(name: str) -> str:
    """``jit(f)`` and ``f`` are one program: the compile and lower events name it the first way, the trace the second."""
    return name[4:-1] if name.startswith("jit(") and name.endswith(")") else name


def summary(rows: list[dict], top: int = 25) -> str:
    """The seconds of each stage in all, then for the ``top`` test modules and programs (text)."""
    seconds = collections.defaultdict(collections.Counter)  # group -> stage -> seconds
    compiles = collections.Counter()  # program -> compilations
    for r in rows:
        module = r["test"].split("::")[0] or "(outside pytest)"
        for group in (("all",), ("module", module), ("program", program_name(r["program"]))):
            seconds[group][r["kind"]] += r["seconds"]
        compiles[program_name(r["program"])] += r["kind"] == "compile"
    total = seconds[("all",)]
    lines = [f"{len(rows)} events from {len({r['pid'] for r in rows})} processes: "
             + ", ".join(f"{kind} {total[kind]:.1f} s" for kind in STAGES)]
    for what in ("module", "program"):
        groups = sorted((g for g in seconds if g[0] == what), key=lambda g: -sum(seconds[g].values()))[:top]
        lines.append(f"\nby {what} (seconds: " + ", ".join(STAGES) + ")")
        for g in groups:
            n = f" ({compiles[g[1]]} compiles)" if what == "program" else ""
            lines.append(f"  {sum(seconds[g].values()):8.1f}  " + " ".join(f"{seconds[g][k]:7.1f}" for k in STAGES)
                         + f"  {g[1]}{n}")
    return "\n".join(lines)


__all__ = ["ENV", "STAGES", "start", "read", "summary"]
