r"""Cartesian paths beyond one line or arc: waypoints with circular or clothoid blends, poses.

:class:`BlendedWaypointPath` runs from a start through Cartesian waypoints along straight
segments, each corner replaced by a circular arc of a given radius tangent to both segments
(the blends of Kunz & Stilman's TOTG, 2012). The path is C1 (the tangent is continuous), its
curvature is 1/radius on a blend and 0 on a segment (bounded, with jumps where a blend starts or
ends), and s is its arc length. At a corner whose direction turns by alpha, the blend starts and
ends l = radius * tan(alpha / 2) from the corner, so the two blends on a segment must fit in it.

With ``blend="clothoid"`` each corner is rounded instead by a symmetric pair of clothoids (Euler
spirals) in the plane of its two segments, so that the curvature is continuous and a jerk-limited
(third-order) timing can cross it. With e1 the incoming direction, e2 the unit normal in that
plane toward the outgoing direction, A = corner - l e1 where the blend starts and sigma the arc
length from A, the first half (sigma in [0, Lc]) turns by alpha / 2 with a curvature that grows
linearly from 0 to kappa_max = alpha / Lc:

.. math::
    \kappa(\sigma) = \frac{\alpha\,\sigma}{L_c^2},\qquad
    \theta(\sigma) = \frac{\alpha\,\sigma^2}{2 L_c^2},\qquad
    r(\sigma) = A + X(\sigma)\, e_1 + Y(\sigma)\, e_2,

    X(\sigma) = L_c \sqrt{\pi/\alpha}\; C\!\left(\sigma \sqrt{\alpha/\pi} / L_c\right),\qquad
    Y(\sigma) = L_c \sqrt{\pi/\alpha}\; S\!\left(\sigma \sqrt{\alpha/\pi} / L_c\right),

with C(z) = int_0^z cos(pi t^2 / 2) dt and S(z) = int_0^z sin(pi t^2 / 2) dt the Fresnel
integrals; v = cos(theta) e1 + sin(theta) e2 (unit: s stays the arc length) and
w = kappa (-sin(theta) e1 + cos(theta) e2). The second half is its mirror image about the
corner's bisector, run backwards from the blend's end B = corner + l d_out. The pair leaves each
segment at the tangent length X(Lc) + Y(Lc) tan(alpha / 2) = Lc (X1 + Y1 tan(alpha / 2)), with
(X1, Y1) the end of a half of unit length (X and Y scale with Lc at fixed alpha); Lc is chosen so
that this equals the circular blend's l = radius * tan(alpha / 2):

.. math::
    L_c = \frac{r \tan(\alpha/2)}{X_1 + Y_1 \tan(\alpha/2)},\qquad
    X_1 = \sqrt{\pi/\alpha}\; C(\sqrt{\alpha/\pi}),\quad
    Y_1 = \sqrt{\pi/\alpha}\; S(\sqrt{\alpha/\pi}).

The clothoid blend thus occupies the same part of each segment as the circular blend of the same
radius (and fits where it fits); it is 2 Lc long (from r alpha for a small turn to 1.45 r alpha
near a reversal) and its peak curvature alpha / Lc is 2 / radius for a small turn, 1.87 / radius at
a right angle and 1.38 / radius near a reversal. Its w is continuous (0 at both ends, like the
segments'); dw/ds jumps where a blend starts, where it turns from growing to shrinking (its
middle) and where it ends (the path's ``kinks``).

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
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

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

    def __init__(self, p0: np.ndarray, d: np.ndarray, length: float) -> None:
        self.p0, self.d, self.length = p0, d, length

    def eval(self, sigma: np.ndarray, order: int) -> np.ndarray:
        if order == 0:
            out: np.ndarray = self.p0 + sigma[:, None] * self.d
            return out
        if order == 1:
            return np.broadcast_to(self.d, (sigma.shape[0], self.d.shape[0]))
        return np.zeros((sigma.shape[0], self.d.shape[0]))


class _Blend:
    """A circular piece: c + r (cos phi u + sin phi v), phi = sigma / r in [0, alpha]."""

    def __init__(self, c: np.ndarray, u: np.ndarray, v: np.ndarray, r: float, alpha: float) -> None:
        self.c, self.u, self.v, self.r = c, u, v, r
        self.length = r * alpha

    def eval(self, sigma: np.ndarray, order: int) -> np.ndarray:
        phi = sigma / self.r
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        if order == 0:
            out: np.ndarray = self.c + self.r * (cos * self.u + sin * self.v)
            return out
        if order == 1:
            out1: np.ndarray = -sin * self.u + cos * self.v
            return out1
        out2: np.ndarray = -(cos * self.u + sin * self.v) / self.r
        return out2


def _fresnel_xy(t: np.ndarray, alpha: float, Lc: float) -> tuple[np.ndarray, np.ndarray]:
    r"""The local end point (X, Y) of a clothoid of length t, m: tangent angle
    alpha t^2 / (2 Lc^2), by the Fresnel integrals (module docstring)."""
    from scipy.special import fresnel  # scipy only where a clothoid is built or evaluated

    scale = math.sqrt(math.pi / alpha)
    S, C = fresnel(t / (Lc * scale))
    return Lc * scale * C, Lc * scale * S


class _ClothoidBlend:
    """A symmetric clothoid pair, sigma in [0, 2 Lc]: the first half from a along e1 curving
    toward e2; the second its mirror image, run backwards from b along f1 curving toward f2."""

    def __init__(self, a: np.ndarray, e1: np.ndarray, e2: np.ndarray, b: np.ndarray,
                 f1: np.ndarray, f2: np.ndarray, alpha: float, Lc: float) -> None:
        self.a, self.e1, self.e2, self.b, self.f1, self.f2 = a, e1, e2, b, f1, f2
        self.alpha, self.Lc = alpha, Lc
        self.length = 2.0 * Lc

    def eval(self, sigma: np.ndarray, order: int) -> np.ndarray:
        sigma = np.clip(sigma, 0.0, self.length)
        first = sigma <= self.Lc
        t = np.where(first, sigma, self.length - sigma)[:, None]  # from the nearer blend end
        g1 = np.where(first[:, None], self.e1, self.f1)
        g2 = np.where(first[:, None], self.e2, self.f2)
        if order == 0:
            X, Y = _fresnel_xy(t, self.alpha, self.Lc)
            out: np.ndarray = np.where(first[:, None], self.a, self.b) + X * g1 + Y * g2
            return out
        theta = self.alpha * t**2 / (2 * self.Lc**2)
        cos, sin = np.cos(theta), np.sin(theta)
        if order == 1:  # d/dsigma = -d/dt on the second half
            out3: np.ndarray = np.where(first[:, None], 1.0, -1.0) * (cos * g1 + sin * g2)
            return out3
        kappa = self.alpha * t / self.Lc**2
        out4: np.ndarray = kappa * (-sin * g1 + cos * g2)
        return out4


class BlendedWaypointPath(TaskPath):
    r"""From ``start`` through the Cartesian ``points`` along segments with corner blends.

    Args:
        start: (m,) the path start, m (fk(q0) in a problem file).
        points: (K, m) the waypoints after the start, m; the path ends at the last one.
        blend_radius: radius of every corner's circular blend, m (> 0; needed when K >= 2); a
            clothoid blend is sized like it (it leaves the segments at the same points).
        blend: ``"circular"`` (an arc of that radius: curvature jumps at the blend's ends) or
            ``"clothoid"`` (a symmetric pair of Euler spirals: curvature continuous, module
            docstring).

    Attributes:
        points: (K + 1, m) start and waypoints.   blend_radius: m.   blend: the blend kind.
        corners: per interior waypoint, (turning angle alpha in rad, l = r tan(alpha/2) in m).

    Raises:
        PathGeometryError: an unknown blend kind, fewer than one waypoint, coordinates of the
            wrong size, two consecutive points closer than 1e-6 m, a corner that turns back on
            itself, a non-positive radius, or blends that do not fit on a segment (naming the
            segment, what they need and the largest radius that fits).
    """

    kind = "waypoints"

    def __init__(self, start: npt.ArrayLike, points: npt.ArrayLike, blend_radius: float | None = None,
                 blend: str = "circular") -> None:
        if blend not in ("circular", "clothoid"):
            raise PathGeometryError(f'blend must be "circular" or "clothoid"; got {blend!r}')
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
            assert r is not None  # checked above: a corner needs a blend radius
            alpha = math.acos(float(np.clip(d[k - 1] @ d[k], -1.0, 1.0)))
            if alpha > math.pi - REVERSAL_RAD:
                raise PathGeometryError(
                    f"the path turns back on itself at waypoint {k} {_fmt(P[k])} (the segments "
                    f"before and after it are antiparallel); no blend can round that corner: "
                    f"add a waypoint beside it"
                )
            if blend == "clothoid":
                # acos(d_in . d_out) is off by EPS / sin(alpha) rad (a relative 1e-4 at 1e-6
                # rad); the two clothoid halves meet on the bisector only with alpha accurate
                alpha = 2.0 * math.atan2(float(np.linalg.norm(d[k] - d[k - 1])),
                                         float(np.linalg.norm(d[k] + d[k - 1])))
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
        pieces: list[_Line | _Blend | _ClothoidBlend] = []
        cursor = P[0]
        for k in range(len(lengths)):
            l_out = corners[k][1] if k < len(corners) else 0.0
            end = P[k + 1] - l_out * d[k]
            length = float(np.linalg.norm(end - cursor))
            if length > 0.0:
                pieces.append(_Line(cursor, d[k], length))
            if k < len(corners) and corners[k][1] > 0.0:
                alpha, l = corners[k]
                cursor = P[k + 1] + l * d[k + 1]
                if blend == "clothoid":
                    pieces.append(_clothoid_pair(end, cursor, d[k], d[k + 1], alpha, l))
                else:
                    assert r is not None  # checked above: a corner needs a blend radius
                    bisector = d[k + 1] - d[k]
                    bisector /= np.linalg.norm(bisector)
                    c = P[k + 1] + (r / math.cos(alpha / 2)) * bisector
                    u = (end - c) / r
                    pieces.append(_Blend(c, u, d[k], r, alpha))
            else:
                cursor = end
        self._pieces = pieces
        self._starts = np.cumsum([0.0] + [p.length for p in pieces])
        super().__init__(start, float(self._starts[-1]))
        self.points = P
        self.blend_radius = r
        self.blend = blend
        self.corners = tuple(corners)

    def _eval(self, s: npt.ArrayLike, order: int) -> np.ndarray:
        s, scalar = _shape(s)
        s = np.clip(s, 0.0, self.length)
        k = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._pieces) - 1)
        out = np.empty((s.shape[0], self.dim))
        for j in np.unique(k):
            mask = k == j
            out[mask] = self._pieces[j].eval(s[mask] - self._starts[j], order)
        return out[0] if scalar else out

    def position(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 0)

    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 1)

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 2)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The s where a circular blend starts or ends (the curvature jumps between 0 and
        1/radius); none for clothoid blends (the curvature is continuous)."""
        if self.blend == "clothoid":
            return ()
        return tuple(float(x) for x in self._starts[1:-1])

    @property
    def kinks(self) -> tuple[float, ...]:
        """The s inside the path where a clothoid blend starts, peaks (its middle) or ends: w is
        continuous there but dw/ds jumps; none for circular blends."""
        if self.blend != "clothoid":
            return ()
        s = {float(x) for j, p in enumerate(self._pieces) if isinstance(p, _ClothoidBlend)
             for x in (self._starts[j], self._starts[j] + p.Lc, self._starts[j + 1])}
        return tuple(sorted(x for x in s if 0.0 < x < self.length))

    @property
    def blend_bounds(self) -> list[tuple[float, float]]:
        """(s at the start, s at the end) of every blend, m: where the curvature jumps (circular)
        or starts and stops changing with s (clothoid)."""
        return [(float(self._starts[j]), float(self._starts[j + 1]))
                for j, p in enumerate(self._pieces) if isinstance(p, (_Blend, _ClothoidBlend))]

    def describe(self) -> str:
        blends = sum(isinstance(p, (_Blend, _ClothoidBlend)) for p in self._pieces)
        if not blends:
            radius = ""
        elif self.blend == "clothoid":
            radius = f", {blends} clothoid blend(s) sized like radius {self.blend_radius:.4g} m"
        else:
            radius = f", {blends} blend(s) of radius {self.blend_radius:.4g} m"
        return (f"waypoints from {_fmt(self.start)} through {len(self.points) - 1} point(s) to "
                f"{_fmt(self.points[-1])}{radius}, {self.length:.4g} m")


def _clothoid_pair(a: np.ndarray, b: np.ndarray, d_in: np.ndarray, d_out: np.ndarray, alpha: float,
                   l: float) -> _ClothoidBlend:
    """The clothoid blend from a (on the incoming segment, l before the corner) to b (l after
    it) turning d_in (unit) into d_out (unit) by alpha, rad (module docstring)."""
    X1, Y1 = (float(x[0]) for x in _fresnel_xy(np.array([1.0]), alpha, 1.0))
    Lc = l / (X1 + Y1 * math.tan(alpha / 2))
    # the in-plane normal toward d_out: d_out - d_in with its d_in part removed is orthogonal to
    # d_in to rounding, where d_out - (d_in . d_out) d_in is off by EPS / alpha
    turn = d_out - d_in
    e2 = turn - (turn @ d_in) * d_in
    e2 /= np.linalg.norm(e2)
    # the mirror about the bisector (the reflection I - 2 n n^T, n along d_in + d_out) takes
    # d_in to -d_out: the second half's frame, run backwards from b
    n = (d_in + d_out) / np.linalg.norm(d_in + d_out)
    f2 = e2 - 2.0 * (e2 @ n) * n
    return _ClothoidBlend(a, d_in, e2, b, -d_out, f2, alpha, Lc)


def _check_rotation(R: npt.ArrayLike, what: str) -> np.ndarray:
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
        out: np.ndarray = np.eye(3) + K
        return out
    out5: np.ndarray = np.eye(3) + math.sin(theta) / theta * K + (1 - math.cos(theta)) / theta**2 * K @ K
    return out5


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

    def __init__(self, path: TaskPath, start_rotation: npt.ArrayLike,
                 rotation: Sequence[float] | None = None) -> None:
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

    @property
    def kinks(self) -> tuple[float, ...]:
        return self.path.kinks

    def position(self, s: npt.ArrayLike) -> np.ndarray:
        return self.path.position(s)

    def rotation(self, s: npt.ArrayLike) -> np.ndarray:
        """R_d(s), (3, 3) or (N, 3, 3)."""
        s_arr, scalar = _shape(s)
        R = np.array([_exp3(self._omega * x) @ self.start_rotation for x in s_arr])
        return R[0] if scalar else R

    @property
    def end_rotation(self) -> np.ndarray:
        """R_d(length), (3, 3)."""
        return self.rotation(self.length)

    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        v = np.atleast_2d(self.path.tangent(s))
        out = np.hstack((v, np.broadcast_to(self._omega, (v.shape[0], 3))))
        return out[0] if np.ndim(s) == 0 else out

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        w = np.atleast_2d(self.path.curvature(s))
        out = np.hstack((w, np.zeros((w.shape[0], 3))))
        return out[0] if np.ndim(s) == 0 else out

    def describe(self) -> str:
        if self.holds_orientation:
            return f"{self.path.describe()}, orientation held"
        angle = float(np.linalg.norm(self.rotation_vector))
        axis = ", ".join(f"{x:.4g}" for x in self.rotation_vector / angle)
        return f"{self.path.describe()}, orientation slerped {angle:.4g} rad about ({axis})"
