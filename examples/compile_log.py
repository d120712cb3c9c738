"""Where the time goes: each program JAX traces, lowers and compiles, logged ($WINGBEAT_COMPILE_LOG).

Run: python compile_log.py
Any command the same way:  WINGBEAT_COMPILE_LOG=$PWD/log.jsonl wingbeat reproduce, then
python tools/compile_profile.py log.jsonl (compile_log.summary: totals by program, and by test module
for the test suite).
"""

import os
from pathlib import Path

log = Path("compile_log.jsonl").resolve()
log.unlink(missing_ok=True)
os.environ["WINGBEAT_COMPILE_LOG"] = str(log)  # before the package first computes: each process reads it once

import jax  # noqa: E402

import wingbeat  # noqa: E402
from wingbeat import compile_log  # noqa: E402

params = wingbeat.load_params()
lift = jax.jit(lambda k: wingbeat.cycle_average(params, k, 0.0).lift)
print(f"lift at k_rot = 1.4e-3: {float(lift(1.4e-3)):.4f} N")

rows = compile_log.read(log)
seconds = {stage: sum(r["seconds"] for r in rows if r["kind"] == stage) for stage in compile_log.STAGES}
print(f"{len(rows)} events: " + ", ".join(f"{kind} {s:.2f} s" for kind, s in seconds.items()))
slowest = max((r for r in rows if r["kind"] == "compile"), key=lambda r: r["seconds"])
print(f"slowest to compile: {slowest['program']}, {slowest['seconds']:.2f} s")
