r"""Robot model: a URDF arm on Pinocchio, seen through the task coordinates.

The task is the position of one frame (the end effector, ``tip`` by default) along some world
axes: ``task_axes=(0, 1)`` is the planar (x, y) task of the reference arm, ``(0, 1, 2)`` the full
position of a spatial arm. Everything here is Pinocchio; the model is never modified after
loading (gravity stays at Pinocchio's default, -9.81 m/s^2 along world z), and the algorithms
write into this object's own ``pin.Data``.

Notation: q (n,) joint angles in rad, qd (n,) rad/s, qdd (n,) rad/s^2, tau (n,) N*m;
m = number of task axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from ..errors import UrdfError
from ..io.resources import resolve_urdf

_FRAME = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointInfo:
    """What the URDF says about the actuated joints, in Pinocchio's joint order.

    Attributes:
        names: joint names, length n.
        lower_rad: (n,) lower position limits in rad.
        upper_rad: (n,) upper position limits in rad.
        effort_nm: (n,) effort limits in N*m.
        velocity_rad_s: (n,) velocity limits in rad/s (the URDF's ``velocity`` attribute).
    """

    names: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    effort_nm: np.ndarray
    velocity_rad_s: np.ndarray


def validate_urdf(path: Path) -> None:
    """Parse and validate a URDF with yourdfpy.

    Raises:
        UrdfError: the file does not parse as URDF or fails yourdfpy's validation.
    """
    import xml.etree.ElementTree as ElementTree

    import yourdfpy  # imported here: only loading needs it

    try:  # strict XML first: yourdfpy's parser silently recovers from broken markup
        ElementTree.parse(str(path))
    except ElementTree.ParseError as exc:
        raise UrdfError(f"URDF {path} does not parse as XML: {exc}; fix the markup") from None
    except OSError as exc:
        raise UrdfError(f"URDF {path} cannot be read: {exc}") from None
    try:
        urdf = yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False, build_collision_scene_graph=False
        )
    except Exception as exc:  # yourdfpy raises lxml, ValueError, KeyError, ... on bad files
        raise UrdfError(f"URDF {path} does not parse: {type(exc).__name__}: {exc}") from None
    if not urdf.validate():
        raise UrdfError(
            f"URDF {path} fails validation (yourdfpy); check that every joint names existing "
            f"parent/child links and that the links form one tree"
        )


class RobotModel:
    """A fixed-base serial arm loaded from a URDF, with its task-space kinematics.

    Args:
        urdf: a shipped model name (``"three_link_planar"``) or a path to a URDF file.
        tip_frame: name of the end-effector frame (a link or joint of the URDF).
        task_axes: world axes (0 = x, 1 = y, 2 = z) that the task constrains.

    Raises:
        UrdfError: the URDF is missing, malformed, has no ``tip_frame``, or has joints that are
            not single-degree-of-freedom (revolute/prismatic) ones.
    """

    def __init__(
        self,
        urdf: str | Path = "three_link_planar",
        tip_frame: str = "tip",
        task_axes: Sequence[int] = (0, 1),
    ) -> None:
        self.urdf_path = resolve_urdf(urdf)
        validate_urdf(self.urdf_path)
        try:
            self.model = pin.buildModelFromUrdf(str(self.urdf_path))
        except Exception as exc:
            raise UrdfError(f"Pinocchio cannot build {self.urdf_path}: {exc}") from None
        if self.model.nq != self.model.nv:
            raise UrdfError(
                f"{self.urdf_path}: only revolute/prismatic joints are supported "
                f"(nq={self.model.nq}, nv={self.model.nv})"
            )
        if self.model.nq == 0:
            raise UrdfError(f"{self.urdf_path} has no actuated joints")
        if not self.model.existFrame(tip_frame):
            names = [f.name for f in self.model.frames]
            raise UrdfError(
                f"{self.urdf_path} has no frame {tip_frame!r}; frames are {', '.join(names)}"
            )
        axes = tuple(int(a) for a in task_axes)
        if not axes or len(set(axes)) != len(axes) or any(a not in (0, 1, 2) for a in axes):
            raise UrdfError(f"task_axes must be distinct values among 0, 1, 2; got {task_axes}")
        self.data = self.model.createData()
        self.tip_frame = tip_frame
        self.tip_id = self.model.getFrameId(tip_frame)
        self.task_axes = axes
        self.joints = JointInfo(
            names=tuple(self.model.names[1:]),
            lower_rad=np.array(self.model.lowerPositionLimit, dtype=float),
            upper_rad=np.array(self.model.upperPositionLimit, dtype=float),
            effort_nm=np.array(self.model.effortLimit, dtype=float),
            velocity_rad_s=np.array(self.model.velocityLimit, dtype=float),
        )

    # ----------------------------------------------------------------- sizes and geometry
    @property
    def nq(self) -> int:
        """Number of joints n."""
        return self.model.nq

    @property
    def task_dim(self) -> int:
        """Number of task coordinates m."""
        return len(self.task_axes)

    @property
    def name(self) -> str:
        """The URDF's robot name."""
        return self.model.name

    def base_position(self) -> np.ndarray:
        """Task coordinates (m,) of the first joint's origin, in m."""
        oMj = self.model.jointPlacements[1]
        return np.array(oMj.translation)[list(self.task_axes)]

    def reach_radius(self) -> float:
        r"""Upper bound of the tip's distance from the first joint, in m.

        The sum of the offsets between consecutive joints along the chain to the tip frame and
        of the tip frame's offset from its joint; for a planar arm with joint axes normal to the
        plane it is exactly the stretched-out reach.
        """
        frame = self.model.frames[self.tip_id]
        total = float(np.linalg.norm(frame.placement.translation))
        joint = frame.parentJoint
        while self.model.parents[joint] > 0:
            total += float(np.linalg.norm(self.model.jointPlacements[joint].translation))
            joint = self.model.parents[joint]
        return total

    # ----------------------------------------------------------------- kinematics
    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task position (m,) of the tip frame in m at joint angles q (n,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return np.array(self.data.oMf[self.tip_id].translation)[list(self.task_axes)]

    def fk_many(self, q: np.ndarray) -> np.ndarray:
        """Task positions (N, m) in m for joint angles q (N, n)."""
        q = np.atleast_2d(q)
        return np.array([self.fk(qi) for qi in q])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        r"""Task Jacobian (m, n) of the tip position, in m/rad: dr = J(q) dq."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.tip_id, _FRAME)
        return J[list(self.task_axes), :]

    def kinematics(
        self, q: np.ndarray, dq: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        r"""Tip position, Jacobian and (optionally) the Jacobian's derivative along dq.

        Args:
            q: (n,) joint angles in rad.
            dq: (n,) direction in joint space; with dq = q'(s) the derivative is dJ/ds, with
                dq = qd it is dJ/dt.

        Returns:
            r (m,) in m, J (m, n) in m/rad, and dJ (m, n) = sum_k dJ/dq_k dq_k, or None.
        """
        q = np.asarray(q, dtype=float)
        if dq is None:
            pin.computeJointJacobians(self.model, self.data, q)
        else:
            pin.computeJointJacobiansTimeVariation(
                self.model, self.data, q, np.asarray(dq, dtype=float)
            )
        pin.updateFramePlacements(self.model, self.data)
        rows = list(self.task_axes)
        r = np.array(self.data.oMf[self.tip_id].translation)[rows]
        J = pin.getFrameJacobian(self.model, self.data, self.tip_id, _FRAME)[rows, :]
        dJ = None
        if dq is not None:
            dJ = pin.getFrameJacobianTimeVariation(self.model, self.data, self.tip_id, _FRAME)
            dJ = dJ[rows, :]
        return r, J, dJ

    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions (n + 1, 3) in m of every joint origin and then the tip frame."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        pts = [np.array(self.data.oMi[j].translation) for j in range(1, self.model.njoints)]
        pts.append(np.array(self.data.oMf[self.tip_id].translation))
        return np.array(pts)

    # ----------------------------------------------------------------- dynamics
    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        r"""Inverse dynamics tau = M(q) qdd + C(q, qd) qd + g(q), (n,) in N*m."""
        return np.array(
            pin.rnea(
                self.model,
                self.data,
                np.asarray(q, dtype=float),
                np.asarray(qd, dtype=float),
                np.asarray(qdd, dtype=float),
            )
        )

    def rnea_many(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Inverse dynamics over N samples: arrays (N, n) in, (N, n) N*m out."""
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        model, data = self.model, self.data
        return np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity g(q), (n,) in N*m."""
        return np.array(
            pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float))
        )

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), (n, n) in kg*m^2 (CRBA, symmetrized)."""
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""Forward dynamics qdd = M^{-1}(tau - h(q, qd)), (n,) in rad/s^2 (ABA)."""
        return np.array(
            pin.aba(
                self.model,
                self.data,
                np.asarray(q, dtype=float),
                np.asarray(qd, dtype=float),
                np.asarray(tau, dtype=float),
            )
        )
