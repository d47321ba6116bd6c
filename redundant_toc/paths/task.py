r"""Task paths by arc length: r(s), v(s) = dr/ds, w(s) = dv/ds (docs/theory.md §3.1, [4.4.1]).

s is the arc length in m from 0 to ``length``; v is the unit tangent and w the curvature vector
(1/m). Every method takes s as a float or an array of shape (N,) and returns (m,) or (N, m).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..errors import PathGeometryError


def _as_vector(value, dim: int | None, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or (dim is not None and arr.shape[0] != dim) or not np.all(np.isfinite(arr)):
        want = f"{dim} finite numbers" if dim else "a list of finite numbers"
        raise PathGeometryError(f"{what} must be {want}; got {value!r}")
    return arr


class TaskPath(ABC):
    """A task-space curve parameterized by arc length s in [0, length] (m)."""

    #: kind name used in problem files
    kind: str = ""

    def __init__(self, start, length: float) -> None:
        self.start = _as_vector(start, None, "path start")
        if not np.isfinite(length) or length <= 0.0:
            raise PathGeometryError(f"path length must be positive and finite; got {length!r} m")
        self.length = float(length)

    @property
    def dim(self) -> int:
        """Number of task coordinates m."""
        return self.start.shape[0]

    @property
    def end(self) -> np.ndarray:
        """r(length), (m,) in m."""
        return self.position(self.length)

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """r (order 0, m), v (order 1) or w (order 2, 1/m) at s."""
        if order == 0:
            return self.position(s)
        if order == 1:
            return self.tangent(s)
        if order == 2:
            return self.curvature(s)
        raise ValueError(f"order must be 0, 1 or 2; got {order}")

    @abstractmethod
    def position(self, s) -> np.ndarray:
        """r(s) in m."""

    @abstractmethod
    def tangent(self, s) -> np.ndarray:
        """v(s) = dr/ds, unit length."""

    @abstractmethod
    def curvature(self, s) -> np.ndarray:
        """w(s) = dv/ds in 1/m."""

    @abstractmethod
    def describe(self) -> str:
        """One-line human description with units."""


def _shape(s) -> tuple[np.ndarray, bool]:
    s = np.asarray(s, dtype=float)
    return np.atleast_1d(s), s.ndim == 0


class LinePath(TaskPath):
    """Straight line from ``start`` along the unit ``direction`` for ``length`` m.

    Raises:
        PathGeometryError: direction not of unit length (within 1e-6), wrong size, or length <= 0.
    """

    kind = "line"

    def __init__(self, start, direction, length: float) -> None:
        super().__init__(start, length)
        d = _as_vector(direction, self.dim, "line direction")
        norm = float(np.linalg.norm(d))
        if abs(norm - 1.0) > 1e-6:
            raise PathGeometryError(
                f"line direction must be a unit vector; |{list(d)}| = {norm:.6g}; "
                f"divide it by its length"
            )
        self.direction = d / norm

    def position(self, s):
        s, scalar = _shape(s)
        r = self.start + s[:, None] * self.direction
        return r[0] if scalar else r

    def tangent(self, s):
        s, scalar = _shape(s)
        v = np.broadcast_to(self.direction, (s.shape[0], self.dim)).copy()
        return v[0] if scalar else v

    def curvature(self, s):
        s, scalar = _shape(s)
        w = np.zeros((s.shape[0], self.dim))
        return w[0] if scalar else w

    def describe(self) -> str:
        d = ", ".join(f"{x:.4g}" for x in self.direction)
        return f"line from {_fmt(self.start)} along ({d}), {self.length:.4g} m"


class ArcPath(TaskPath):
    r"""Circular arc in the plane from ``start`` about ``center`` through the signed ``angle``.

    The radius is |start - center|; angle > 0 turns counter-clockwise (rad). The length is
    radius * |angle|.

    Raises:
        PathGeometryError: not a planar (2-D) task, radius below 1 mm, angle zero or not finite.
    """

    kind = "arc"

    def __init__(self, start, center, angle: float) -> None:
        start = _as_vector(start, 2, "arc start (an arc is planar)")
        center = _as_vector(center, 2, "arc center")
        radius = float(np.linalg.norm(start - center))
        if radius < 1e-3:
            raise PathGeometryError(
                f"arc radius |start - center| = {radius:.3g} m is below 1 mm; move the center"
            )
        if not np.isfinite(angle) or angle == 0.0:
            raise PathGeometryError(f"arc angle must be non-zero and finite; got {angle!r} rad")
        super().__init__(start, radius * abs(float(angle)))
        self.center = center
        self.radius = radius
        self.angle = float(angle)
        self._sign = 1.0 if angle > 0 else -1.0
        self._phi0 = float(np.arctan2(start[1] - center[1], start[0] - center[0]))

    def _phi(self, s):
        return self._phi0 + self._sign * s / self.radius

    def position(self, s):
        s, scalar = _shape(s)
        phi = self._phi(s)
        r = self.center + self.radius * np.column_stack((np.cos(phi), np.sin(phi)))
        return r[0] if scalar else r

    def tangent(self, s):
        s, scalar = _shape(s)
        phi = self._phi(s)
        v = self._sign * np.column_stack((-np.sin(phi), np.cos(phi)))
        return v[0] if scalar else v

    def curvature(self, s):
        s, scalar = _shape(s)
        phi = self._phi(s)
        w = -np.column_stack((np.cos(phi), np.sin(phi))) / self.radius
        return w[0] if scalar else w

    def describe(self) -> str:
        turn = "counter-clockwise" if self.angle > 0 else "clockwise"
        return (
            f"arc from {_fmt(self.start)} about {_fmt(self.center)}, radius {self.radius:.4g} m, "
            f"{abs(self.angle):.4g} rad {turn}, {self.length:.4g} m"
        )


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in p) + ") m"
