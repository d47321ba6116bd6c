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
    N, n = q.shape
    zero = np.zeros(n)
    c = np.empty((N, n))
    a = np.empty((N, n))
    b = np.empty((N, n))
    for k in range(N):
        qk = q[k]
        ck = rnea(model, data, qk, zero, zero)
        c[k] = ck
        a[k] = rnea(model, data, qk, zero, dq[k]) - ck
        b[k] = rnea(model, data, qk, dq[k], ddq[k]) - ck
    return PathDynamics(s=np.asarray(s, dtype=float), q=q, dq=dq, ddq=ddq, a=a, b=b, c=c)
