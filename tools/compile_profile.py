"""Where a run's time goes: the tracing, lowering and compiling in a compile log, by test module and by program.

    WINGBEAT_COMPILE_LOG=$PWD/log.jsonl make test    # or any command: wingbeat reproduce, a study, a script
    .venv/bin/python tools/compile_profile.py log.jsonl [--top 25]

The log is :mod:`wingbeat.compile_log`'s: one line per event, from every process that computed.  A program
appears under its function's name; an exported flight (``wingbeat.cache.exported``) is traced as ``flat``
and compiled as ``call``.
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

KINDS = ("compile", "trace", "lower")


def program_name(name: str) -> str:
    """``jit(f)`` and ``f`` are one program: the compile and lower events name it the first way, the trace the second."""
    return name[4:-1] if name.startswith("jit(") and name.endswith(")") else name


def summary(rows: list[dict], top: int = 25) -> str:
    seconds = collections.defaultdict(collections.Counter)  # group -> kind -> seconds
    counts = collections.Counter()
    for r in rows:
        module = r["test"].split("::")[0] or "(outside pytest)"
        for group in (("all",), ("module", module), ("program", program_name(r["program"]))):
            seconds[group][r["kind"]] += r["seconds"]
        counts[("program", program_name(r["program"]), r["kind"])] += 1
    total = seconds[("all",)]
    lines = [f"{len(rows)} events from {len({r['pid'] for r in rows})} processes: "
             + ", ".join(f"{kind} {total[kind]:.1f} s" for kind in KINDS)]
    for what in ("module", "program"):
        groups = sorted((g for g in seconds if g[0] == what), key=lambda g: -sum(seconds[g].values()))[:top]
        lines.append(f"\nby {what} (seconds: " + ", ".join(KINDS) + ")")
        for g in groups:
            n = f" ({counts[('program', g[1], 'compile')]} compiles)" if what == "program" else ""
            lines.append(f"  {sum(seconds[g].values()):8.1f}  " + " ".join(f"{seconds[g][k]:7.1f}" for k in KINDS)
                         + f"  {g[1]}{n}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", type=Path)
    parser.add_argument("--top", type=int, default=25, help="how many modules and programs to list")
    args = parser.parse_args()
    rows = [json.loads(line) for line in args.log.read_text(encoding="utf-8").splitlines() if line.strip()]
    print(summary(rows, args.top))


if __name__ == "__main__":
    main()
