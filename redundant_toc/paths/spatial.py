r"""Cartesian paths beyond one line or arc: waypoints with circular blends, and pose paths.

:class:`BlendedWaypointPath` runs from a start through Cartesian waypoints along straight
segments, each corner replaced by a circular arc of a given radius tangent to both segments
(the blends of Kunz & Stilman's TOTG, 2012). The path is C1 (the tangent is continuous), its
curvature is 1/radius on a blend and 0 on a segment (bounded, with jumps where a blend starts or
ends), and s is its arc length. At a corner whose direction turns by alpha, the blend starts and
ends l = radius * tan(alpha / 2) from the corner, so the two blends on a segment must fit in it.

:class:`PosePath` adds an orientation to a position path, for a pose task (six rows, docs/theory.md
§3.6): held fixed, or interpolated by slerp from the start orientation R0 to exp([rho]x) R0 at the
end (rho a rotation vector in world axes), linearly in s:

.. math::
    R_d(s) = \exp\bigl([\rho]_\times\, s / L\bigr)\, R_0,\qquad
    \omega(s) = \rho / L,\qquad \omega'(s) = 0,

with omega the angular rate in world axes per unit s (rad/m): dR_d/ds = [omega]x R_d. Its v and w
have six rows, [dr/ds; omega] and [dv/ds; omega'], matching the task Jacobian's rows.

Shapes as in :mod:`.task`: s a float or (N,), results (m,) or (N, m).
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from ..errors import PathGeometryError
from .task import TaskPath, _as_vector, _fmt, _shape

#: a corner turning by less than this (rad) is a straight continuation: no blend
STRAIGHT_RAD = 1e-9
#: a corner turning by more than pi minus this (rad) turns back on itself: refused
REVERSAL_RAD = 1e-6


def _round_down(x: float) -> float:
    """x rounded down to 4 significant digits (a radius offered in a message must fit)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 3)
    return math.floor(x / scale) * scale


class _Line:
    """A straight piece: p0 + sigma d, sigma in [0, length]."""

    def __init__(self, p0, d, length):
        self.p0, self.d, self.length = p0, d, length

    def eval(self, sigma, order):
        if order == 0:
            return self.p0 + sigma[:, None] * self.d
        if order == 1:
            return np.broadcast_to(self.d, (sigma.shape[0], self.d.shape[0]))
        return np.zeros((sigma.shape[0], self.d.shape[0]))


class _Blend:
    """A circular piece: c + r (cos phi u + sin phi v), phi = sigma / r in [0, alpha]."""

    def __init__(self, c, u, v, r, alpha):
        self.c, self.u, self.v, self.r = c, u, v, r
        self.length = r * alpha

    def eval(self, sigma, order):
        phi = sigma / self.r
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        if order == 0:
            return self.c + self.r * (cos * self.u + sin * self.v)
        if order == 1:
            return -sin * self.u + cos * self.v
        return -(cos * self.u + sin * self.v) / self.r


class BlendedWaypointPath(TaskPath):
    r"""From ``start`` through the Cartesian ``points`` along segments with circular blends.

    Args:
        start: (m,) the path start, m (fk(q0) in a problem file).
        points: (K, m) the waypoints after the start, m; the path ends at the last one.
        blend_radius: radius of every corner's circular blend, m (> 0; needed when K >= 2).

    Attributes:
        points: (K + 1, m) start and waypoints.   blend_radius: m.
        corners: per interior waypoint, (turning angle alpha in rad, l = r tan(alpha/2) in m).

    Raises:
        PathGeometryError: fewer than one waypoint, coordinates of the wrong size, two
            consecutive points closer than 1e-6 m, a corner that turns back on itself, a
            non-positive radius, or blends that do not fit on a segment (naming the segment,
            what they need and the largest radius that fits).
    """

    kind = "waypoints"

    def __init__(self, start, points, blend_radius: Optional[float] = None) -> None:
        start = _as_vector(start, None, "waypoint path start")
        dim = start.shape[0]
        rows = np.asarray(points, dtype=float)
        if rows.ndim != 2 or rows.shape[0] < 1 or rows.shape[1] != dim or not np.all(
                np.isfinite(rows)):
            raise PathGeometryError(
                f"waypoints must be a list of at least one point of {dim} finite numbers (m); "
                f"got {points!r}"
            )
        P = np.vstack((start, rows))
        seg = np.diff(P, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        for k, L in enumerate(lengths):
            if L < 1e-6:
                raise PathGeometryError(
                    f"waypoints {k} and {k + 1} (counting the start as 0) are {L:.3g} m apart; "
                    f"consecutive points must differ (remove the repeated one)"
                )
        d = seg / lengths[:, None]
        if len(lengths) > 1:
            if blend_radius is None or not np.isfinite(blend_radius) or blend_radius <= 0.0:
                raise PathGeometryError(
                    f"a path through {len(lengths)} segments needs a positive blend radius (m) "
                    f"for its corners; got {blend_radius!r}"
                )
        r = None if blend_radius is None else float(blend_radius)
        corners = []
        for k in range(1, len(lengths)):
            alpha = math.acos(float(np.clip(d[k - 1] @ d[k], -1.0, 1.0)))
            if alpha > math.pi - REVERSAL_RAD:
                raise PathGeometryError(
                    f"the path turns back on itself at waypoint {k} {_fmt(P[k])} (the segments "
                    f"before and after it are antiparallel); no blend can round that corner: "
                    f"add a waypoint beside it"
                )
            corners.append((alpha, 0.0 if alpha < STRAIGHT_RAD else r * math.tan(alpha / 2)))
        tans = [0.0] + [math.tan(a / 2) if a >= STRAIGHT_RAD else 0.0 for a, _ in corners] + [0.0]
        fits = [L / (tans[k] + tans[k + 1]) for k, L in enumerate(lengths)
                if tans[k] + tans[k + 1] > 0.0]
        for k, L in enumerate(lengths):
            need = (tans[k] + tans[k + 1]) * (r or 0.0)
            if need > L * (1 + 1e-12):
                raise PathGeometryError(
                    f"the blends of radius {r:g} m do not fit on the segment from {_fmt(P[k])} "
                    f"to {_fmt(P[k + 1])}: they take {need:.4g} m of its {L:.4g} m; give "
                    f"blend_radius <= {_round_down(min(fits)):.4g} m (the largest that fits "
                    f"every segment) or move the waypoints apart"
                )
        pieces = []
        cursor = P[0]
        for k in range(len(lengths)):
            l_out = corners[k][1] if k < len(corners) else 0.0
            end = P[k + 1] - l_out * d[k]
            length = float(np.linalg.norm(end - cursor))
            if length > 0.0:
                pieces.append(_Line(cursor, d[k], length))
            if k < len(corners) and corners[k][1] > 0.0:
                alpha = corners[k][0]
                bisector = d[k + 1] - d[k]
                bisector /= np.linalg.norm(bisector)
                c = P[k + 1] + (r / math.cos(alpha / 2)) * bisector
                u = (end - c) / r
                pieces.append(_Blend(c, u, d[k], r, alpha))
                cursor = P[k + 1] + corners[k][1] * d[k + 1]
            else:
                cursor = end
        self._pieces = pieces
        self._starts = np.cumsum([0.0] + [p.length for p in pieces])
        super().__init__(start, float(self._starts[-1]))
        self.points = P
        self.blend_radius = r
        self.corners = tuple(corners)

    def _eval(self, s, order):
        s, scalar = _shape(s)
        s = np.clip(s, 0.0, self.length)
        k = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._pieces) - 1)
        out = np.empty((s.shape[0], self.dim))
        for j in np.unique(k):
            mask = k == j
            out[mask] = self._pieces[j].eval(s[mask] - self._starts[j], order)
        return out[0] if scalar else out

    def position(self, s):
        return self._eval(s, 0)

    def tangent(self, s):
        return self._eval(s, 1)

    def curvature(self, s):
        return self._eval(s, 2)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The s where a blend starts or ends (the curvature jumps between 0 and 1/radius)."""
        return tuple(float(x) for x in self._starts[1:-1])

    @property
    def blend_bounds(self) -> list[tuple[float, float]]:
        """(s at the start, s at the end) of every blend, m: where the curvature jumps."""
        return [(float(self._starts[j]), float(self._starts[j + 1]))
                for j, p in enumerate(self._pieces) if isinstance(p, _Blend)]

    def describe(self) -> str:
        blends = sum(isinstance(p, _Blend) for p in self._pieces)
        radius = "" if not blends else f", {blends} blend(s) of radius {self.blend_radius:.4g} m"
        return (f"waypoints from {_fmt(self.start)} through {len(self.points) - 1} point(s) to "
                f"{_fmt(self.points[-1])}{radius}, {self.length:.4g} m")


def _check_rotation(R, what: str) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise PathGeometryError(f"{what} must be a finite 3x3 rotation matrix; got {R!r}")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or abs(np.linalg.det(R) - 1.0) > 1e-6:
        raise PathGeometryError(f"{what} is not a rotation matrix (R^T R != I or det R != 1)")
    return R


def _exp3(rho: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: the rotation exp([rho]x), (3, 3)."""
    theta = float(np.linalg.norm(rho))
    K = np.array([[0.0, -rho[2], rho[1]], [rho[2], 0.0, -rho[0]], [-rho[1], rho[0], 0.0]])
    if theta < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(theta) / theta * K + (1 - math.cos(theta)) / theta**2 * K @ K


class PosePath(TaskPath):
    r"""A position path with an orientation: the path of a pose task (six rows).

    Args:
        path: the position path r(s) (3-D), parameterized by arc length.
        start_rotation: (3, 3) the orientation R0 at s = 0 (the tip's at q0).
        rotation: (3,) rotation vector rho in world axes, rad, from R0 to the end orientation
            exp([rho]x) R0 (slerp, |rho| <= pi); None or zeros to hold R0.

    Raises:
        PathGeometryError: a position path that is not 3-D, R0 not a rotation, |rho| > pi.
    """

    has_orientation = True

    def __init__(self, path: TaskPath, start_rotation, rotation: Optional[Sequence[float]] = None):
        if path.has_orientation or path.dim != 3:
            raise PathGeometryError(
                f"a pose path needs a 3-D position path; got one of {path.dim} coordinates"
            )
        super().__init__(path.start, path.length)
        self.path = path
        self.kind = path.kind
        self.start_rotation = _check_rotation(start_rotation, "the start orientation")
        rho = np.zeros(3) if rotation is None else _as_vector(rotation, 3, "orientation rotation")
        angle = float(np.linalg.norm(rho))
        if angle > math.pi + 1e-12:
            raise PathGeometryError(
                f"the orientation turns by |rotation| = {angle:.6g} rad, more than pi: slerp "
                f"takes the shorter way round; give a rotation vector of at most pi rad"
            )
        self.rotation_vector = rho
        self._omega = rho / path.length

    @property
    def dim(self) -> int:
        return 6

    @property
    def position_dim(self) -> int:
        return 3

    @property
    def holds_orientation(self) -> bool:
        """True when the orientation stays R0 along the whole path."""
        return not np.any(self.rotation_vector)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self.path.breakpoints

    def position(self, s):
        return self.path.position(s)

    def rotation(self, s) -> np.ndarray:
        """R_d(s), (3, 3) or (N, 3, 3)."""
        s_arr, scalar = _shape(s)
        R = np.array([_exp3(self._omega * x) @ self.start_rotation for x in s_arr])
        return R[0] if scalar else R

    @property
    def end_rotation(self) -> np.ndarray:
        """R_d(length), (3, 3)."""
        return self.rotation(self.length)

    def tangent(self, s):
        v = np.atleast_2d(self.path.tangent(s))
        out = np.hstack((v, np.broadcast_to(self._omega, (v.shape[0], 3))))
        return out[0] if np.ndim(s) == 0 else out

    def curvature(self, s):
        w = np.atleast_2d(self.path.curvature(s))
        out = np.hstack((w, np.zeros((w.shape[0], 3))))
        return out[0] if np.ndim(s) == 0 else out

    def describe(self) -> str:
        if self.holds_orientation:
            return f"{self.path.describe()}, orientation held"
        angle = float(np.linalg.norm(self.rotation_vector))
        axis = ", ".join(f"{x:.4g}" for x in self.rotation_vector / angle)
        return f"{self.path.describe()}, orientation slerped {angle:.4g} rad about ({axis})"
