"""A script that compiles more than it runs: XLA's quicker settings, as `wingbeat reproduce` uses them.

Call ``quick_compile()`` first, before the flights: XLA reads its flags when JAX first computes.  It
compiles about 30 % faster and runs large batches slower (docs/conventions.md, "Numerics";
`python bench/run.py --compile`); the numbers agree with XLA's defaults to rounding.
"""

import os

from wingbeat.compile_flags import quick_compile

applied = quick_compile()  # True: this process compiles with them (and so do the processes it starts)

import wingbeat  # noqa: E402

flight = wingbeat.fly(wingbeat.load_params(), "target-seek", duration_s=1.0)
print(f"1 s of the target seek, crashed: {flight.summary['crashed']}")
print(f"compiled with the quick settings: {applied} ({os.environ['XLA_FLAGS']})")
