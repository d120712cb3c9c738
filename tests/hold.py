"""A controller for tests: it commands one fixed input and keeps no state."""

import dataclasses

import jax
import jax.numpy as jnp


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Hold:
    """Commands a fixed input; no state."""

    command: object

    def init(self, trim, start):
        return jnp.zeros(())

    def step(self, state, measurement, reference):
        return state, self.command
