r"""The start configurations that put the tip where the path starts: the self-motion at s = 0.

Every q with fk(q) = r(0) (and, for a pose task, the tip's orientation R(q) = R(0)) starts the
same task path; they form the self-motion manifold of the start point, of dimension
r = n - m (n joints, m task coordinates). The search moves the start over it with coordinates u:

- r = 1: the manifold is a curve. It is traced from q0 along the null vector of J (predictor,
  a step of :data:`TRACE_STEP_RAD` in joint space) with Newton steps back onto the start point
  (corrector), in both directions until it closes on itself (a loop: u is then periodic) or
  reaches a singularity (sigma_min(J) below the resolution's threshold). u is the arc length
  along the curve from q0, in rad; u = 0 is q0. Configurations outside the joint ranges stay on
  the trace (the admissible part can be in several pieces) and are refused when chosen.
- r > 1: a chart around q0, q(u) = the Newton projection of q0 + N u onto the start point, with
  N an orthonormal basis (n, r) of the null space of J(q0) and |u_i| <= :data:`CHART_BOUND_RAD`.

A revolute joint whose angle leaves its range by a whole turn is wrapped back into it.
"""

from __future__ import annotations

import numpy as np

from ..errors import JointLimitError, SingularConfigurationError, fmt_q

#: predictor step along the self-motion curve, rad (joint-space arc length)
TRACE_STEP_RAD = 0.02
#: steps per direction before a trace that neither closes nor ends is cut
MAX_TRACE_STEPS = 5000
#: half-width of the chart's box for r > 1, rad
CHART_BOUND_RAD = 1.0
#: a projection onto the start point must reach this residual, m (rad for orientation rows)
PROJECTION_TOLERANCE = 1e-12


def project(robot, task_path, q: np.ndarray, iterations: int = 30) -> np.ndarray:
    """Newton steps (minimum-norm) from q onto the task path's start point.

    Raises:
        SingularConfigurationError: the steps do not converge (q is too far from the start
            point, or near a singularity).
    """
    q = np.array(q, dtype=float)
    for _ in range(iterations):
        fk, J, _ = robot.kinematics(q)
        e = robot.task_error(task_path, 0.0, q, fk)
        if np.linalg.norm(e) <= PROJECTION_TOLERANCE:
            return q
        q = q + J.T @ np.linalg.solve(J @ J.T, e)
    raise SingularConfigurationError(
        f"no start configuration near q = {fmt_q(q)} puts the tip on the path's start point "
        f"(Newton residual {np.linalg.norm(e):.3g}); narrow the search", q_rad=q,
    )


def null_basis(J: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, n - m) of the null space of a full-row-rank J (m, n)."""
    m = J.shape[0]
    return np.linalg.svd(J)[2][m:].T


class StartManifold:
    """Coordinates u on the self-motion manifold of the path's start point.

    Args:
        robot: the arm (n - m >= 1).   task_path: the path; its start point and orientation.
        q0: (n,) the given start configuration, on the manifold.
        singularity_threshold: the trace ends where sigma_min(J) falls below this, m/rad.

    Attributes:
        dim: r.   lower, upper: (r,) the box of u.   closed: whether the r = 1 curve is a loop.
        sigma: (K,) arc lengths of the traced nodes (r = 1), rad.   nodes: (K, n) the nodes.
    """

    def __init__(self, robot, task_path, q0, singularity_threshold: float) -> None:
        self.robot, self.task_path = robot, task_path  # the robot only while tracing
        self.q0 = np.asarray(q0, dtype=float)
        self.dim = robot.nq - robot.task_dim
        if self.dim < 1:
            raise SingularConfigurationError(
                f"{robot.name} has no redundancy for this task ({robot.nq} joints, "
                f"{robot.task_dim} task coordinates): there is no start configuration to search"
            )
        self.threshold = float(singularity_threshold)
        model = robot.model
        self.revolute = np.array([model.joints[j].shortname().startswith("JointModelR")
                                  for j in range(1, model.njoints)])
        self.closed = False
        if self.dim == 1:
            self._trace()
            if self.closed:
                half = 0.5 * self.period
                self.lower, self.upper = np.array([-half]), np.array([half])
            else:
                self.lower, self.upper = self.sigma[:1].copy(), self.sigma[-1:].copy()
        else:
            self.basis = null_basis(robot.jacobian(self.q0))
            self.lower = np.full(self.dim, -CHART_BOUND_RAD)
            self.upper = np.full(self.dim, CHART_BOUND_RAD)
        self.robot = None  # not carried to the workers: configuration() is given the arm

    def _step(self, q, direction):
        q = project(self.robot, self.task_path, q + TRACE_STEP_RAD * direction)
        J = self.robot.jacobian(q)
        _, sig, vt = np.linalg.svd(J)
        n = vt[-1]
        return q, (n if n @ direction >= 0.0 else -n), float(sig[-1])

    def _trace(self) -> None:
        n0 = np.linalg.svd(self.robot.jacobian(self.q0))[2][-1]
        sides = []
        for sign in (1.0, -1.0):
            q, direction, nodes = self.q0, sign * n0, []
            for k in range(MAX_TRACE_STEPS):
                try:
                    q, direction, sigma_min = self._step(q, direction)
                except SingularConfigurationError:
                    break
                if sigma_min < self.threshold:
                    break
                nodes.append(q)
                if k > 3 and np.linalg.norm(self._turns(q - self.q0)) < TRACE_STEP_RAD:
                    self.closed = True  # back at q0, or at q0 turned by whole turns: a loop
                    break
            sides.append(np.array(nodes).reshape(-1, self.robot.nq))
            if self.closed:
                break
        if self.closed:
            self.nodes = np.vstack([self.q0[None], sides[0]])
            self.sigma = _arc_length(self.nodes)
            self.winding = self.nodes[-1] - self.q0 - self._turns(self.nodes[-1] - self.q0)
            self.period = float(self.sigma[-1] + np.linalg.norm(self._turns(self.nodes[-1]
                                                                            - self.q0)))
            return
        self.nodes = np.vstack([sides[1][::-1], self.q0[None], sides[0]])
        sigma = _arc_length(self.nodes)
        self.sigma = sigma - sigma[len(sides[1])]

    def _turns(self, dq: np.ndarray) -> np.ndarray:
        """dq with the revolute joints' whole turns taken out (each in [-pi, pi))."""
        return np.where(self.revolute, (dq + np.pi) % (2.0 * np.pi) - np.pi, dq)

    def configuration(self, u, robot) -> np.ndarray:
        """The start configuration (n,) at coordinates u (r,), rad, inside the joint ranges
        (``robot``: the arm the manifold was traced for).

        Raises:
            JointLimitError: it is outside the joint ranges (even wrapped by whole turns).
            SingularConfigurationError: the projection fails.
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if self.dim == 1:
            sigma = float(u[0])
            if self.closed:
                sigma %= self.period
                nodes = np.vstack([self.nodes, (self.q0 + self.winding)[None]])
                knots = np.append(self.sigma, self.period)
            else:
                nodes, knots = self.nodes, self.sigma
                sigma = float(np.clip(sigma, knots[0], knots[-1]))
            guess = np.array([np.interp(sigma, knots, nodes[:, i]) for i in range(nodes.shape[1])])
        else:
            guess = self.q0 + self.basis @ u
        q = project(robot, self.task_path, guess)
        return self._in_range(q, robot)

    def _in_range(self, q: np.ndarray, robot) -> np.ndarray:
        lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
        turns = np.round((np.clip(q, lower, upper) - q) / (2.0 * np.pi))
        wrapped = q + 2.0 * np.pi * turns
        wrapped = np.where(self.revolute, wrapped, q)
        outside = (wrapped < lower) | (wrapped > upper)
        if outside.any():
            i = int(np.argmax(outside))
            raise JointLimitError(
                f"the start configuration q = {fmt_q(q)} puts {robot.joints.names[i]} at "
                f"{q[i]:.4f} rad, outside its range [{lower[i]:.4f}, {upper[i]:.4f}] rad",
                q_rad=q, joint=robot.joints.names[i],
            )
        return wrapped


def _arc_length(nodes: np.ndarray) -> np.ndarray:
    """Cumulative joint-space distance (K,) along the nodes (K, n), from 0."""
    return np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(nodes, axis=0), axis=1))))
