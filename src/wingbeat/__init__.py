"""wingbeat: flapping-wing MAV simulation with tunable-impedance wing joints (Mahjoubi & Byl 2012)."""

import os
import sys

# The physics is written for 64-bit floats (force maps and shooting residuals need them).  JAX is
# not imported here (the CLI's help and errors answer without it); it reads this when it is.
os.environ.setdefault("JAX_ENABLE_X64", "1")
if "jax" in sys.modules:
    sys.modules["jax"].config.update("jax_enable_x64", True)

__version__ = "0.1.0"
