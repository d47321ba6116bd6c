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

from dataclasses import replace

import numpy as np

from .constraints.base import PathDynamics
from .model.robot import RobotModel
from .paths.joint import JointPath

#: a breakpoint b of the path is bracketed by the grid points b -/+ this fraction of the length
BREAK_GAP = 1e-9


def path_grid(path: JointPath, n: int) -> np.ndarray:
    """A grid of about ``n`` points on [0, length]: uniform, with every breakpoint b of the path
    bracketed by b -/+ :data:`BREAK_GAP` * length (uniform points closer than a quarter step to
    b dropped), so that each side of a jump in q'' is sampled at its own limit."""
    L = float(path.length)
    s = np.linspace(0.0, L, int(n))
    breaks = [float(b) for b in path.breakpoints if 0.0 < b < L]
    if not breaks:
        return s
    h, gap = L / max(int(n) - 1, 1), BREAK_GAP * L
    keep = np.ones(s.shape, dtype=bool)
    for b in breaks:
        keep &= np.abs(s - b) >= 0.25 * h
    keep[0] = keep[-1] = True
    extra = np.array([[b - gap, b + gap] for b in breaks]).ravel()
    return np.unique(np.concatenate((s[keep], extra)))


def break_intervals(path: JointPath, s: np.ndarray) -> tuple[int, ...]:
    """Indices k of the intervals [s_k, s_k+1] of the grid ``s`` that hold a breakpoint."""
    s = np.asarray(s, dtype=float)
    out = set()
    for b in path.breakpoints:
        k = int(np.searchsorted(s, b, side="right")) - 1
        if 0 <= k < s.shape[0] - 1 and s[k] < b < s[k + 1]:
            out.add(k)
    return tuple(sorted(out))


def compute_path_dynamics(robot: RobotModel, path: JointPath, s: np.ndarray) -> PathDynamics:
    """Evaluate q, q', q'' and the coefficients a, b, c of ``path`` at the grid ``s`` (N,) in m
    (the intervals holding a breakpoint of the path are marked, see :func:`path_grid`)."""
    s = np.asarray(s, dtype=float)
    q, dq, ddq = path.derivatives(s)
    dyn = dynamics_from_samples(robot, s, q, dq, ddq)
    breaks = break_intervals(path, s) if s.ndim == 1 and s.shape[0] > 1 else ()
    return replace(dyn, breaks=breaks) if breaks else dyn


def dynamics_from_samples(robot: RobotModel, s, q, dq, ddq) -> PathDynamics:
    """The coefficients a, b, c from the path already evaluated on the grid: three RNEA calls a
    point (the floor of any time-optimal solver on this path).

    Args:
        robot: the arm.
        s: (N,) grid.   q, dq, ddq: (N, n) q, q', q'' on it.
    """
    zero = np.zeros_like(q)
    c = robot.rnea_many(q, zero, zero)
    a = robot.rnea_many(q, zero, dq) - c
    b = robot.rnea_many(q, dq, ddq) - c
    return PathDynamics(s=np.asarray(s, dtype=float), q=q, dq=dq, ddq=ddq, a=a, b=b, c=c)
