r"""The arm as a chain of link segments in task coordinates, for obstacle avoidance (docs/theory.md §4).

Link i (i = 1..n) runs from the origin of joint i to the origin of joint i + 1; the last link runs
from the last joint to the end-effector frame. Each link is a capsule about its segment: of radius
0 by default (the segment itself), or of the radius that encloses the link's collision geometry
(:func:`redundant_toc.model.collision.collision_capsule_radii`, the robot's ``link_radii``).
The *end point* of link i is p_i (the next joint's origin, or the tip), the point s_i = |p_i - c|
of the inverse-kinematic function [5.2, 5.3] is measured from. Points are in task coordinates
(the robot's ``task_axes``), so for the planar reference arm they are (x, y) in m.

Everything comes from Pinocchio on a ``pin.Data`` of this object's own (the robot's data is left
alone): joint placements ``oMi``, joint Jacobians and their time variations in the
LOCAL_WORLD_ALIGNED frame, whose linear rows are d(origin)/dq.

Shapes: P (n + 1, m) points [joint 1 origin, ..., joint n origin, tip], in m;
Jp (n + 1, m, n) their Jacobians in m/rad; dJp (n + 1, m, n) = sum_k dJp/dq_k dq_k.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..errors import UrdfError
from .robot import RobotModel

_FRAME = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _child_link(model, joint: int) -> str:
    """Name of the URDF link a joint moves (its first body frame), or the joint's name."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
            return frame.name
    return model.names[joint]


class LinkChain:
    """Link end points of a serial arm and their Jacobians.

    Args:
        robot: the arm; its joints must form one serial chain from the base to the tip frame.

    Raises:
        UrdfError: some joint is not on the chain from the base to the tip frame.
    """

    def __init__(self, robot: RobotModel) -> None:
        model = robot.model
        tip_joint = model.frames[robot.tip_id].parentJoint
        chain = [int(j) for j in model.supports[tip_joint] if j > 0]
        if len(chain) != robot.nq:
            raise UrdfError(
                f"obstacle avoidance needs a serial arm: the chain from the base to "
                f"{robot.tip_frame!r} has {len(chain)} of the {robot.nq} joints"
            )
        self.robot = robot
        self.model = model
        self.data = model.createData()
        self.chain = tuple(chain)
        self.rows = list(robot.task_axes)
        self.link_names = tuple(_child_link(model, j) for j in chain)
        radii = getattr(robot, "link_radii", None)
        self.radii = np.zeros(len(chain)) if radii is None else np.asarray(radii, dtype=float)
        if self.radii.shape != (len(chain),):
            raise UrdfError(
                f"link_radii has {self.radii.size} values but the arm has {len(chain)} links; "
                f"give one capsule radius (m) per link"
            )

    @property
    def links(self) -> int:
        """Number of links n (one per joint)."""
        return len(self.chain)

    def points(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """P (n + 1, m): joint origins and the tip, in task coordinates, m."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self._points()

    def points_many(self, q: np.ndarray) -> np.ndarray:
        """P (N, n + 1, m) for joint angles q (N, n)."""
        return np.array([self.points(qi) for qi in np.atleast_2d(q)])

    def _points(self) -> np.ndarray:
        pts = [self.data.oMi[j].translation for j in self.chain]
        pts.append(self.data.oMf[self.robot.tip_id].translation)
        return np.array(pts)[:, self.rows]

    def jacobians(
        self, q: np.ndarray, dq: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        r"""Points, their Jacobians and (with ``dq``) the Jacobians' derivative along dq.

        Args:
            q: (n,) joint angles, rad.
            dq: (n,) direction in joint space (q'(s) gives d/ds, qd gives d/dt), or None.

        Returns:
            P (n + 1, m) in m, Jp (n + 1, m, n) in m/rad, dJp (n + 1, m, n) or None.
        """
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float)
        if dq is None:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.computeJointJacobiansTimeVariation(model, data, q, np.asarray(dq, dtype=float))
        pin.updateFramePlacements(model, data)
        P = self._points()
        rows = self.rows
        Jp = [pin.getJointJacobian(model, data, j, _FRAME)[rows, :] for j in self.chain]
        Jp.append(pin.getFrameJacobian(model, data, self.robot.tip_id, _FRAME)[rows, :])
        dJp: np.ndarray | None = None
        if dq is not None:
            rates = [
                pin.getJointJacobianTimeVariation(model, data, j, _FRAME)[rows, :]
                for j in self.chain
            ]
            rates.append(
                pin.getFrameJacobianTimeVariation(model, data, self.robot.tip_id, _FRAME)[rows, :]
            )
            dJp = np.array(rates)
        return P, np.array(Jp), dJp
