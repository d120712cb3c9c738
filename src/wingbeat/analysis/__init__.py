"""Analyses: force maps, control authority, the stroke-averaged model, stability, power, calibration."""
