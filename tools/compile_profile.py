"""Where a run's time goes: the tracing, lowering and compiling in a compile log, by test module and by program.

    WINGBEAT_COMPILE_LOG=$PWD/log.jsonl make test    # or any command: wingbeat reproduce, a study, a script
    .venv/bin/python tools/compile_profile.py log.jsonl [--top 25]

The log is :mod:`wingbeat.compile_log`'s: one line per event, from every process that computed.  A program
appears under its function's name; an exported flight (``wingbeat.cache.exported``) is traced as ``flat``
and compiled as ``call``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wingbeat.compile_log import read, summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", type=Path)
    parser.add_argument("--top", type=int, default=25, help="how many modules and programs to list")
    args = parser.parse_args()
    print(summary(read(args.log), args.top))


if __name__ == "__main__":
    main()
