r"""Task paths by arc length: r(s), v(s) = dr/ds, w(s) = dv/ds (docs/theory.md §3.1, [4.4.1]).

s is the arc length in m from 0 to ``length``; v is the unit tangent and w the curvature vector
(1/m). Every method takes s as a float or an array of shape (N,) and returns (m,) or (N, m).
Lines work in any number of task coordinates; arcs in the plane or in space (about an axis).
:mod:`.spatial` adds the path through Cartesian waypoints with circular blends and the pose
path (position and orientation) of a 6-D task.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import numpy.typing as npt

from ..errors import PathGeometryError


def _as_vector(value: npt.ArrayLike, dim: int | None, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or (dim is not None and arr.shape[0] != dim) or not np.all(np.isfinite(arr)):
        want = f"{dim} finite numbers" if dim else "a list of finite numbers"
        raise PathGeometryError(f"{what} must be {want}; got {value!r}")
    return arr


class TaskPath(ABC):
    """A task-space curve parameterized by arc length s in [0, length] (m)."""

    #: kind name used in problem files
    kind: str = ""
    #: True for a pose path (it has ``rotation(s)``; v and w then have six rows)
    has_orientation: bool = False

    def __init__(self, start: npt.ArrayLike, length: float) -> None:
        self.start = _as_vector(start, None, "path start")
        if not np.isfinite(length) or length <= 0.0:
            raise PathGeometryError(f"path length must be positive and finite; got {length!r} m")
        self.length = float(length)

    @property
    def dim(self) -> int:
        """Number of task rows m (of v and w); the position's for a position path."""
        return int(self.start.shape[0])

    @property
    def position_dim(self) -> int:
        """Number of position coordinates (of r)."""
        return int(self.start.shape[0])

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Values of s inside the path where the curvature w jumps (v stays continuous)."""
        return ()

    @property
    def kinks(self) -> tuple[float, ...]:
        """Values of s inside the path where w is continuous but dw/ds jumps (where a
        curvature-continuous blend starts, turns or ends)."""
        return ()

    @property
    def end(self) -> np.ndarray:
        """r(length), (m,) in m."""
        return self.position(self.length)

    def __call__(self, s: npt.ArrayLike, order: int = 0) -> np.ndarray:
        """r (order 0, m), v (order 1) or w (order 2, 1/m) at s."""
        if order == 0:
            return self.position(s)
        if order == 1:
            return self.tangent(s)
        if order == 2:
            return self.curvature(s)
        raise ValueError(f"order must be 0, 1 or 2; got {order}")

    @abstractmethod
    def position(self, s: npt.ArrayLike) -> np.ndarray:
        """r(s) in m."""

    @abstractmethod
    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        """v(s) = dr/ds, unit length."""

    @abstractmethod
    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        """w(s) = dv/ds in 1/m."""

    @abstractmethod
    def describe(self) -> str:
        """One-line human description with units."""


def _shape(s: npt.ArrayLike) -> tuple[np.ndarray, bool]:
    arr = np.asarray(s, dtype=float)
    return np.atleast_1d(arr), arr.ndim == 0


class LinePath(TaskPath):
    """Straight line from ``start`` along the unit ``direction`` for ``length`` m.

    Raises:
        PathGeometryError: direction not of unit length (within 1e-6), wrong size, or length <= 0.
    """

    kind = "line"

    def __init__(self, start: npt.ArrayLike, direction: npt.ArrayLike, length: float) -> None:
        super().__init__(start, length)
        d = _as_vector(direction, self.dim, "line direction")
        norm = float(np.linalg.norm(d))
        if abs(norm - 1.0) > 1e-6:
            raise PathGeometryError(
                f"line direction must be a unit vector; |{list(d)}| = {norm:.6g}; "
                f"divide it by its length"
            )
        self.direction = d / norm

    def position(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        r = self.start + s[:, None] * self.direction
        out: np.ndarray = r[0] if scalar else r
        return out

    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        v = np.broadcast_to(self.direction, (s.shape[0], self.dim)).copy()
        out: np.ndarray = v[0] if scalar else v
        return out

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        w = np.zeros((s.shape[0], self.dim))
        return w[0] if scalar else w

    def describe(self) -> str:
        d = ", ".join(f"{x:.4g}" for x in self.direction)
        return f"line from {_fmt(self.start)} along ({d}), {self.length:.4g} m"


class ArcPath(TaskPath):
    r"""Circular arc from ``start`` about ``center`` through the signed ``angle`` (rad).

    In the plane (2-D task) the arc turns about ``center``, counter-clockwise for angle > 0, and
    its radius is |start - center|. In space (3-D task) it turns ``start`` about the *axis line*
    through ``center`` along ``axis`` (right-handed for angle > 0): its centre is the point of
    that line nearest to ``start``, its radius the distance from ``start`` to the line, so
    ``center`` may be any point on the axis. The length is radius * |angle|.

    Raises:
        PathGeometryError: not a 2-D or 3-D task, an axis given in the plane or missing in
            space, a zero axis, radius below 1 mm, angle zero or not finite.
    """

    kind = "arc"

    def __init__(self, start: npt.ArrayLike, center: npt.ArrayLike, angle: float,
                 axis: npt.ArrayLike | None = None) -> None:
        start = _as_vector(start, None, "arc start")
        if start.shape[0] not in (2, 3):
            raise PathGeometryError(
                f"an arc needs a planar (2-D) or spatial (3-D) task; the start has "
                f"{start.shape[0]} coordinates"
            )
        center = _as_vector(center, start.shape[0], "arc center")
        if not np.isfinite(angle) or angle == 0.0:
            raise PathGeometryError(f"arc angle must be non-zero and finite; got {angle!r} rad")
        self.axis: np.ndarray | None = None
        if start.shape[0] == 2:
            if axis is not None:
                raise PathGeometryError("a planar arc turns about the plane's normal; give no axis")
        else:
            if axis is None:
                raise PathGeometryError("an arc in space needs an axis (3 numbers)")
            a = _as_vector(axis, 3, "arc axis")
            norm = float(np.linalg.norm(a))
            if norm < 1e-9:
                raise PathGeometryError(f"arc axis must be a non-zero vector; got {list(a)}")
            self.axis = a / norm
            center = center + float((start - center) @ self.axis) * self.axis  # on the axis line
        radius = float(np.linalg.norm(start - center))
        if radius < 1e-3:
            raise PathGeometryError(
                f"arc radius |start - center| = {radius:.3g} m is below 1 mm; move the center"
                + ("" if self.axis is None else " or the axis (the start is on the axis line)")
            )
        super().__init__(start, radius * abs(float(angle)))
        self.center = center
        self.radius = radius
        self.angle = float(angle)
        self._sign = 1.0 if angle > 0 else -1.0
        self._phi0 = float(np.arctan2(start[1] - center[1], start[0] - center[0]))
        if self.axis is not None:  # the basis of the circle's plane: u to the start, v = axis x u
            self._u = (start - center) / radius
            self._v = np.cross(self.axis, self._u)

    def _phi(self, s: np.ndarray) -> np.ndarray:
        if self.axis is not None:
            out: np.ndarray = self._sign * s / self.radius
            return out
        out1: np.ndarray = self._phi0 + self._sign * s / self.radius
        return out1

    def _circle(self, phi: np.ndarray) -> np.ndarray:
        """(cos phi, sin phi) in the arc's plane, (N, dim)."""
        if self.axis is None:
            return np.column_stack((np.cos(phi), np.sin(phi)))
        out: np.ndarray = np.cos(phi)[:, None] * self._u + np.sin(phi)[:, None] * self._v
        return out

    def _circle_normal(self, phi: np.ndarray) -> np.ndarray:
        """(-sin phi, cos phi) in the arc's plane: d/dphi of :meth:`_circle`."""
        if self.axis is None:
            return np.column_stack((-np.sin(phi), np.cos(phi)))
        out: np.ndarray = -np.sin(phi)[:, None] * self._u + np.cos(phi)[:, None] * self._v
        return out

    def position(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        r = self.center + self.radius * self._circle(self._phi(s))
        out: np.ndarray = r[0] if scalar else r
        return out

    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        v = self._sign * self._circle_normal(self._phi(s))
        out: np.ndarray = v[0] if scalar else v
        return out

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        s, scalar = _shape(s)
        w = -self._circle(self._phi(s)) / self.radius
        out: np.ndarray = w[0] if scalar else w
        return out

    def describe(self) -> str:
        if self.axis is None:
            turn = "counter-clockwise" if self.angle > 0 else "clockwise"
        else:
            a = ", ".join(f"{x:.4g}" for x in self.axis)
            turn = f"{'right' if self.angle > 0 else 'left'}-handed about ({a})"
        return (
            f"arc from {_fmt(self.start)} about {_fmt(self.center)}, radius {self.radius:.4g} m, "
            f"{abs(self.angle):.4g} rad {turn}, {self.length:.4g} m"
        )


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in p) + ") m"
