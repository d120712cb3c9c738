"""Figures (matplotlib, PNG) and animations of force maps, flights and studies."""
