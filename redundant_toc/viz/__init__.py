"""Visualisation: matplotlib figures and the meshcat replay (optional extras)."""
