r"""Dynamics along the joint path (docs/theory.md §5, [4.8.1-4.8.3]).

With qd = q' sd and qdd = q' sdd + q'' sd^2, the equation of motion M qdd + h(q, qd) = tau becomes

.. math::
    \tau(s) = a(s)\,\ddot s + b(s)\,\dot s^2 + c(s),\quad a = M q',\quad
    b = M q'' + C(q, q') q',\quad c = g(q),

computed here with Pinocchio's RNEA: c = rnea(q, 0, 0), a = rnea(q, 0, q') - c and
b = rnea(q, q', q'') - c (the velocity-product term of RNEA is quadratic in the velocity, so
q' in place of qd gives C(q, q') q').
"""

from __future__ import annotations

import numpy as np

from .constraints.base import PathDynamics
from .model.robot import RobotModel
from .paths.joint import JointPath


def compute_path_dynamics(robot: RobotModel, path: JointPath, s: np.ndarray) -> PathDynamics:
    """Evaluate q, q', q'' and the coefficients a, b, c of ``path`` at the grid ``s`` (N,) in m."""
    s = np.asarray(s, dtype=float)
    q, dq, ddq = path.derivatives(s)
    zero = np.zeros_like(q)
    c = np.array([robot.gravity(qi) for qi in q])
    a = robot.rnea_many(q, zero, dq) - c
    b = robot.rnea_many(q, dq, ddq) - c
    return PathDynamics(s=s, q=q, dq=dq, ddq=ddq, a=a, b=b, c=c)
