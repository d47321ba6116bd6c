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
import pinocchio as pin

from .constraints.base import PathDynamics
from .model.robot import RobotModel
from .paths.joint import JointPath


def compute_path_dynamics(robot: RobotModel, path: JointPath, s: np.ndarray) -> PathDynamics:
    """Evaluate q, q', q'' and the coefficients a, b, c of ``path`` at the grid ``s`` (N,) in m."""
    s = np.asarray(s, dtype=float)
    q, dq, ddq = path.derivatives(s)
    return dynamics_from_samples(robot, s, q, dq, ddq)


def dynamics_from_samples(robot: RobotModel, s, q, dq, ddq) -> PathDynamics:
    """The coefficients a, b, c from the path already evaluated on the grid: three RNEA calls a
    point (the floor of any time-optimal solver on this path).

    Args:
        robot: the arm.
        s: (N,) grid.   q, dq, ddq: (N, n) q, q', q'' on it.
    """
    rnea, model, data = pin.rnea, robot.model, robot.data
    zero = np.zeros(q.shape[1])
    c = np.array([rnea(model, data, qk, zero, zero) for qk in q])
    a = np.array([rnea(model, data, qk, zero, dqk) for qk, dqk in zip(q, dq)]) - c
    b = np.array([rnea(model, data, qk, dqk, ddqk) for qk, dqk, ddqk in zip(q, dq, ddq)]) - c
    return PathDynamics(s=np.asarray(s, dtype=float), q=q, dq=dq, ddq=ddq, a=a, b=b, c=c)
