"""Flights: the plant and its rollout, the hover trim, scenarios, Gymnasium environments."""
