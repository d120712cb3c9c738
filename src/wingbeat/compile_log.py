"""Where a run's time goes: every program JAX traces, lowers and compiles, logged (``$WINGBEAT_COMPILE_LOG``).

With the variable naming a file, each process that computes with the package (the CLI, a study's
workers, a script, the test suite's workers and the examples they start) appends one JSON line per
event: ``{"pid", "test", "kind", "program", "seconds"}``.  ``kind`` is ``trace``, ``lower`` or
``compile``; ``test`` is pytest's current test (empty outside pytest).  A compilation that the
persistent cache answered is logged too, with the seconds the lookup took.  ``tools/compile_profile.py``
sums a log by test module and by program.  Off (the variable unset), nothing is registered.
"""

from __future__ import annotations

import json
import os

ENV = "WINGBEAT_COMPILE_LOG"
KINDS = {"/jax/core/compile/jaxpr_trace_duration": "trace",
         "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower",
         "/jax/core/compile/backend_compile_duration": "compile"}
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


__all__ = ["ENV", "start"]
