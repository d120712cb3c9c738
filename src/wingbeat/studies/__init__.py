"""Studies of many flights: Monte Carlo robustness and parameter sensitivity, batched, resumable."""
