"""wingbeat: flapping-wing MAV simulation with tunable-impedance wing joints (Mahjoubi & Byl 2012)."""

import jax

# The physics is written for 64-bit floats (force maps and shooting residuals need them).
jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
