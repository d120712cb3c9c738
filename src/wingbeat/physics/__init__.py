"""The physics of one vehicle: joint, aerodynamics, planform, wing, body, the whole vehicle, wind (Sections 2-5)."""

# Everything the package compiles is built from these modules, so JAX's persistent compilation cache is
# switched on when they are first imported: before it was, in the trim and force-map entry points only,
# a process that first compiled through cycle_average or a rollout compiled those programs again each run.
from ..cache import use_compilation_cache

use_compilation_cache()
