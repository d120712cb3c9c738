"""XLA:CPU settings for work that compiles many programs and runs each briefly: `wingbeat reproduce` and
the test suite.

XLA's defaults spend compile time to make a program run fast, which pays in a study or an environment
that runs one program for minutes.  The report compiles about 40 programs and runs most for seconds.
:data:`QUICK` turns off XLA:CPU's newer fusion emitters (the older elemental ones compile faster) and
LLVM's expensive passes.  Measured on 2 cores, one hour, back to back: a cold `make reproduce` 382 ->
312 s, its compiling 443 -> 320 s over both workers, the time running its flights the same.  A large
batch runs slower: 1024 batched 6 s seeks 816 -> 700 simulated s per CPU-s, 1024 environments 70k ->
44k steps/s.  So everything else keeps XLA's defaults.  The test suite's programs run for well under a
second each, so it also turns LLVM's optimisation off (:data:`SUITE`).

The numbers agree to rounding (Section 7's flights within 2e-13 relative; the report's tables are the
same), not to the last bit: a flight on an unstable orbit crashes at another time.  Cache entries
computed by compiled code (trims, tick maps) are therefore filed under the flags (``cache.key``).

Under XLA's defaults, on a CPU that runs 512-bit vectors at full speed (:func:`full_speed_avx512`: AMD's
with AVX-512, Zen 4 and 5), the package asks XLA for them (:data:`WIDE_VECTORS`, :func:`wide_vectors`);
XLA:CPU's default is 256 bits.  Measured on a 2-core Zen 5 (bench/run.py --vector-width: one core,
alternating, caches off), 256 batched 6 s seeks: the paper's wings 0.72-0.74 -> 0.54-0.60 CPU-s,
body-relative ones 0.98-1.05 -> 0.92-0.95; on Zen 4, 1024 seeks on two devices 1,700 -> 1,923-1,986
simulated s per CPU-s.  Flights are the same to the bit; the periodic design's linear algebra moves in its
last bits (its flights by 1e-15 m over 2 s).  Not for Intel's: several lower their clock for 512-bit work.
:data:`QUICK` and :data:`SUITE` go without (:func:`quick_compile` takes it out), so the report and the
suite compile as before.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

XLA_DEFAULTS = {"xla_cpu_use_fusion_emitters": True, "xla_llvm_disable_expensive_passes": False,
                "xla_backend_optimization_level": 3}  # what the options below change, as XLA sets them
QUICK_OPTIONS = {"xla_cpu_use_fusion_emitters": False, "xla_llvm_disable_expensive_passes": True}  # for one program
# The test suite's: QUICK, and LLVM's optimisation of the generated code off as well.  Its programs run
# for well under a second each, so optimised code does not pay for its compiling.  Measured on 2 cores
# (AMD EPYC, Zen 4), fresh clones back to back: `make test` 316 -> 262 s, its compiling 324 -> 207 CPU-s
# (logged); the numbers agree to rounding (test_compile_flags).  The report keeps QUICK: its batches run
# for seconds, and its tables are a contract.
SUITE_OPTIONS = {**QUICK_OPTIONS, "xla_backend_optimization_level": 0}


def as_flags(options: dict) -> tuple[str, ...]:
    """XLA options as ``$XLA_FLAGS`` words."""
    return tuple(f"--{name}={str(value).lower()}" for name, value in options.items())


QUICK = as_flags(QUICK_OPTIONS)
SUITE = as_flags(SUITE_OPTIONS)
WIDE_VECTORS = ("--xla_cpu_prefer_vector_width=512",)
_added: list[str] = []  # the flags :func:`wide_vectors` put in $XLA_FLAGS unasked


def full_speed_avx512(cpuinfo: str | None = None) -> bool:
    """Whether this CPU (``cpuinfo``: text as Linux's /proc/cpuinfo; None: that file, if any) is one known
    to run 512-bit vectors at full speed: AMD's with AVX-512 (Zen 4 and 5)."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return False
    fields = {}
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields.get("vendor_id") == "AuthenticAMD" and "avx512f" in fields.get("flags", "").split()


def wide_vectors() -> bool:
    """Add :data:`WIDE_VECTORS` to ``$XLA_FLAGS`` for this process and those it starts, where the CPU runs
    them at full speed, JAX has not computed yet, and neither the user (a vector width in ``$XLA_FLAGS``)
    nor :func:`quick_compile` chose otherwise.  Returns whether it did."""
    current = os.environ.get("XLA_FLAGS", "").split()
    named = {flag.split("=")[0] for flag in current}
    if WIDE_VECTORS[0].split("=")[0] in named or set(QUICK) & set(current) or _backend_started():
        return False
    if not full_speed_avx512():
        return False
    os.environ["XLA_FLAGS"] = " ".join([*current, *WIDE_VECTORS])
    _added.extend(WIDE_VECTORS)
    return True


def quick_compile(flags: tuple[str, ...] = QUICK) -> bool:
    """Add ``flags`` (by default :data:`QUICK`) to ``$XLA_FLAGS``, for this process and those it starts (a
    flag the user set there is kept as set).  XLA reads the variable when JAX first computes: if it has
    already, this process keeps its settings and only the processes it starts get the flags; returns
    False then.  (Importing the package's modules computes nothing, so it may come after them: a test
    checks.)"""
    started, removed = _backend_started(), bool(_added)
    current = " ".join(flag for flag in os.environ.get("XLA_FLAGS", "").split() if flag not in _added)
    _added.clear()  # the report and the suite compile without wide_vectors
    named = {flag.split("=")[0] for flag in current.split()}
    added = [flag for flag in flags if flag.split("=")[0] not in named]
    if not added:
        os.environ["XLA_FLAGS"] = current
        return not (started and removed)
    os.environ["XLA_FLAGS"] = " ".join([current, *added]).strip()
    return not started


def flags() -> str:
    """This process's ``$XLA_FLAGS``, normalised: what cache entries from compiled code are filed under."""
    return " ".join(sorted(os.environ.get("XLA_FLAGS", "").split()))


def optimising() -> bool:
    """False when ``$XLA_FLAGS`` turns LLVM's optimisation of the generated code off (as :data:`SUITE`
    does): code that pays only once LLVM vectorises it (:mod:`wingbeat.physics.trig`) is then left out."""
    return "--xla_backend_optimization_level=0" not in flags().split()


def _backend_started() -> bool:
    if "jax" not in sys.modules:
        return False
    from jax._src import xla_bridge  # no public way to ask; if it moves, assume started (flags may not apply)

    return getattr(xla_bridge, "backends_are_initialized", lambda: True)()
