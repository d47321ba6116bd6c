r"""Obstacles in the task plane (SPEC section 7).

An obstacle is a circle (a point when its radius is 0) in the plane of the task. The
inverse-kinematic function F(q) = sum_i alpha_i s_i^(a_i) [5.1] uses its centre; clearance is
measured from every link segment to the circle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class Obstacle:
    """A circular obstacle in the task plane.

    Attributes:
        center: (x_c, y_c) in m.
        radius: m; 0 for a point obstacle. Clearance is measured to the circle.
        weights: alpha_i of F, one per joint-chain end point, or None (found automatically).
        powers: a_i of F, or None (found automatically).
        beta: (beta1, beta2) of F(q(s)) = beta0 + beta1 s + beta2 s^2 (beta0 = F(q0)).
    """

    center: tuple[float, float]
    radius: float = 0.0
    weights: Optional[tuple[float, ...]] = None
    powers: Optional[tuple[float, ...]] = None
    beta: tuple[float, float] = (0.0, 0.0)
