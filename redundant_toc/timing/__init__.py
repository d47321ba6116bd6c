"""The time-optimal parameterization: phase plane, switch points, Bobrow, integrators, toppra."""
