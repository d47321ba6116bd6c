r"""Capsules that enclose each link's collision geometry, for clearance to obstacle spheres.

The capsule of link i is its segment (from its joint to the next joint or the tip) grown by the
largest distance of the link's collision geometry (the URDF's ``<collision>`` elements, meshes
read through the robot's package folders) from that segment, so that the capsule's clearance from
an obstacle is a lower bound of the geometry's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import UrdfError
from .native_output import captured_stderr_fd


def collision_capsule_radii(robot) -> np.ndarray:
    r"""Per link, the radius (m) of the capsule about its segment that encloses its collision
    geometry (the URDF's ``<collision>`` elements of the links each joint of the chain moves,
    with the links fixed to them and the locked joints' links), so that the capsule's clearance
    from an obstacle is a lower bound of the geometry's. Meshes are read through the robot's
    ``package_dirs``; a link without collision geometry gets 0.

    Raises:
        UrdfError: the collision geometry cannot be loaded, or has a type without a bound.
    """
    model = robot.model
    if robot.urdf_xml is None:  # a pin.Model: its collision model, if one was given
        if robot.collision_model is None:
            raise UrdfError(
                f"{robot.source}: link_radii = \"collision\" needs the arm's collision geometry; "
                f"give collision_model= with the pin.Model, or link_radii as numbers (m)")
        geom = robot.collision_model
    else:
        try:
            with captured_stderr_fd():
                geom = pin.buildGeomFromUrdfString(
                    model, robot.urdf_xml, pin.GeometryType.COLLISION,
                    package_dirs=[str(Path(d)) for d in robot.package_dirs])
        except Exception as exc:
            raise UrdfError(
                f"{robot.source}: its collision geometry cannot be loaded ({exc}); give "
                f"link_radii as numbers (m, one per link)"
            ) from None
    tip = model.frames[robot.tip_id]
    chain = [int(j) for j in model.supports[tip.parentJoint] if j > 0]
    radii = np.zeros(len(chain))
    for k, joint in enumerate(chain):
        if k + 1 < len(chain):
            b = np.asarray(model.jointPlacements[chain[k + 1]].translation, dtype=float)
        else:
            b = np.asarray(tip.placement.translation, dtype=float)
        for obj in geom.geometryObjects:
            if obj.parentJoint != joint:
                continue
            points, grow = _geometry_points(obj.geometry, obj.placement)
            radii[k] = max(radii[k], float(_segment_distance(points, b).max()) + grow)
    return radii


def _geometry_points(geometry, placement) -> tuple[np.ndarray, float]:
    """Points (K, 3) in the parent joint's frame whose hull, grown by the returned radius (m),
    holds a collision geometry (coal/hpp-fcl object at ``placement``).

    Raises:
        UrdfError: a geometry type without a known bound.
    """
    kind = type(geometry).__name__
    if hasattr(geometry, "vertices"):  # a mesh (BVHModel*) or a convex hull
        local, grow = np.asarray(geometry.vertices(), dtype=float), 0.0
    elif kind == "Box":
        half = np.asarray(geometry.halfSide, dtype=float)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        grow = 0.0
    elif kind == "Sphere":
        local, grow = np.zeros((1, 3)), float(geometry.radius)
    elif kind == "Capsule":
        local = np.array([[0.0, 0.0, -geometry.halfLength], [0.0, 0.0, geometry.halfLength]])
        grow = float(geometry.radius)
    elif kind in ("Cylinder", "Cone"):
        r, h = float(geometry.radius), float(geometry.halfLength)
        phi = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
        ring = np.column_stack((np.cos(phi), np.sin(phi)))
        # the 64-gon's circumscribed radius: a polygon of ring points inside the circle
        ring *= r / np.cos(np.pi / 64)
        local = np.vstack([np.column_stack((ring, np.full(64, z))) for z in (-h, h)])
        grow = 0.0
    else:
        raise UrdfError(
            f"collision geometry of type {kind} has no capsule bound here; give link_radii as "
            f"numbers (m, one per link)"
        )
    R, p = np.asarray(placement.rotation), np.asarray(placement.translation)
    return local @ R.T + p, grow


def _segment_distance(points: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (K,) of points (K, 3) from the segment 0 -> b."""
    bb = float(b @ b)
    lam = np.clip(points @ b / bb, 0.0, 1.0) if bb > 0.0 else np.zeros(points.shape[0])
    return np.linalg.norm(points - lam[:, None] * b, axis=1)
