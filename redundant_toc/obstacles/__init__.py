"""Obstacles in the task space: their definition, clearance and the self-motion scan."""
