r"""The joint-path contract: q(s), q'(s), q''(s) on arrays of s.

A redundancy resolution turns a task path r(s) into a joint path q(s) with s in [0, length] (m,
the task path's arc length). Both the phase-plane solver (through :mod:`.path_dynamics`) and the
toppra boundary (:mod:`.toppra_adapter`) consume this one contract; it mirrors toppra's
``path(s, order)``.

A joint path can also be given directly, with no task path and no redundancy resolution:

- :class:`WaypointJointPath`: the not-a-knot cubic spline through joint waypoints, the same spline
  as toppra's ``SplineInterpolator``. Its s is the cumulative joint-space chord length (rad) by
  default, or a parameter the user gives (in the user's unit).
- :class:`CallableJointPath`: any callable that returns q, q', q'' on an array of s.

Shapes: s float -> (n,), s (N,) -> (N, n). Units: q in rad, q' in rad/[s], q'' in rad/[s]^2, where
[s] is m on a resolved task path and rad on a chord-length waypoint path.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import PathGeometryError
from ..splines import cubic_spline


class JointPath(ABC):
    """A geometric joint path q(s), s in [0, length] (m for a task path's arc length)."""

    @property
    @abstractmethod
    def length(self) -> float:
        """End value s_f of the path parameter (m on a resolved task path)."""

    @property
    @abstractmethod
    def dof(self) -> int:
        """Number of joints n."""

    @abstractmethod
    def derivatives(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' at s, each (N, n) for s of shape (N,) or (n,) for a float."""

    def __call__(self, s: npt.ArrayLike, order: int = 0) -> np.ndarray:
        """q (order 0), q' (order 1) or q'' (order 2) at s."""
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2; got {order}")
        return self.derivatives(s)[order]

    def q(self, s: npt.ArrayLike) -> np.ndarray:
        """Joint angles in rad."""
        return self(s, 0)

    def dq(self, s: npt.ArrayLike) -> np.ndarray:
        """q'(s) = dq/ds in rad/[s] (rad/m on a task path)."""
        return self(s, 1)

    def ddq(self, s: npt.ArrayLike) -> np.ndarray:
        """q''(s) = d^2q/ds^2 in rad/[s]^2 (rad/m^2 on a task path)."""
        return self(s, 2)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Values of s inside the path where q'' may jump (q and q' stay continuous), e.g. where
        a blend of a task path starts or ends; the path coefficients are interpolated on each
        side separately there. None by default."""
        return ()

    @property
    def kinks(self) -> tuple[float, ...]:
        """Values of s inside the path where q'' is continuous but q''' may jump (the knots of
        a cubic spline; where a curvature-continuous blend starts, turns or ends). Jerk-limited
        motion passes them at speed (q''' is bounded on each side); the third-order solver's
        grid brackets them. None by default."""
        return ()

    def third_derivative(self, s: npt.ArrayLike) -> np.ndarray:
        r"""q'''(s) in rad/[s]^3, (N, n) for s (N,), (n,) for a float.

        By default differences of q'' with the step h = 1e-4 * length: central where
        [s - 2h, s + 2h] holds no end, breakpoint or kink, one-sided of second order (away from
        it) otherwise, so that it never differences across a jump of q'' or q'''. A path with an
        exact q''' overrides it.
        """
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        L = float(self.length)
        h = 1e-4 * L
        special = np.array(sorted({0.0, L, *self.breakpoints, *self.kinks}))
        # special[k - 1] <= s < special[k]: at a kink itself, its right side (as a spline's
        # pieces are evaluated there)
        k = np.clip(np.searchsorted(special, s_arr, side="right"), 1, special.shape[0] - 1)
        left, right = s_arr - special[k - 1], special[k] - s_arr
        central = (left >= 2.0 * h) & (right >= 2.0 * h)
        # one-sided towards the side with more room, the step shrunk to fit two of it there
        backward = ~central & (left > right)
        room = np.where(backward, left, right)
        step = np.where(backward, -1.0, 1.0) * np.minimum(h, 0.5 * room)
        step = np.where(step == 0.0, h, step)   # s on a special point with nothing beyond it
        c, o = s_arr[central], s_arr[~central]
        o_step = step[~central]
        # one call for every point needed: s -/+ h where central, s, s + step, s + 2 step else
        query = np.concatenate((c - h, c + h, o, o + o_step, o + 2.0 * o_step))
        d2 = np.atleast_2d(self.derivatives(np.clip(query, 0.0, L))[2])
        nc, no = c.shape[0], o.shape[0]
        out = np.empty((s_arr.shape[0], d2.shape[1]))
        out[central] = (d2[nc:2 * nc] - d2[:nc]) / (2.0 * h)
        at = 2 * nc
        f0, f1, f2 = d2[at:at + no], d2[at + no:at + 2 * no], d2[at + 2 * no:]
        out[~central] = (-3.0 * f0 + 4.0 * f1 - f2) / (2.0 * o_step[:, None])
        return out[0] if np.ndim(s) == 0 else out

    @property
    def q_start(self) -> np.ndarray:
        """q(0), (n,) rad."""
        return self.q(0.0)

    @property
    def q_end(self) -> np.ndarray:
        """q(length), (n,) rad: the end configuration the backward integration starts from."""
        return self.q(self.length)


class TailJointPath(JointPath):
    """A piece of a joint path, from ``offset_m`` on (to ``end_m``, or its end), with s measured
    from there: q_piece(s) = q(offset_m + s), s in [0, end_m - offset_m] (what a re-timing or a
    stop from a state inside the path moves along, or one segment of a chain).

    Args:
        parent: the whole path.
        offset_m: where the piece starts on it, in [0, parent.length).
        end_m: where it ends, in (offset_m, parent.length] (None: the path's end).

    Raises:
        PathGeometryError: offset_m or end_m outside the path, or end_m <= offset_m.
    """

    def __init__(self, parent: JointPath, offset_m: float, end_m: float | None = None) -> None:
        offset = float(offset_m)
        if not (np.isfinite(offset) and 0.0 <= offset < parent.length):
            raise PathGeometryError(
                f"the rest of the path must start inside it: s = {offset_m!r} is outside "
                f"[0, {parent.length:.6g})", s_m=offset if np.isfinite(offset) else None)
        if isinstance(parent, TailJointPath):   # a piece of a piece: offsets on the whole path
            end_m = parent.end_m if end_m is None else parent.offset_m + float(end_m)
            offset = parent.offset_m + offset  # (two statements: mypy narrows parent so)
            parent = parent.parent
        end = float(parent.length) if end_m is None else float(end_m)
        if not (offset < end <= float(parent.length)):
            raise PathGeometryError(
                f"a piece of the path must end after its start, inside the path: [{offset:.6g}, "
                f"{end:.6g}] is not inside [0, {parent.length:.6g}]", s_m=offset)
        self.parent: JointPath = parent
        self.offset_m: float = offset
        self.end_m: float = end

    @property
    def length(self) -> float:
        return self.end_m - self.offset_m

    @property
    def dof(self) -> int:
        return self.parent.dof

    def _on_parent(self, s: npt.ArrayLike) -> np.ndarray:
        """s on the whole path; at a piece's end inside the path, just before it (1e-12 of the
        path's length), so that the piece sees the side of a jump of q' or q'' it ends on."""
        s_abs = np.asarray(s, dtype=float) + self.offset_m
        if self.end_m < float(self.parent.length):
            s_abs = np.minimum(s_abs, self.end_m - 1e-12 * float(self.parent.length))
        out: np.ndarray = s_abs
        return out

    def derivatives(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.parent.derivatives(self._on_parent(s))

    def _inside(self, points: Iterable[float]) -> tuple[float, ...]:
        return tuple(p - self.offset_m for p in points if self.offset_m < p < self.end_m)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self._inside(self.parent.breakpoints)

    @property
    def kinks(self) -> tuple[float, ...]:
        return self._inside(self.parent.kinks)

    def third_derivative(self, s: npt.ArrayLike) -> np.ndarray:
        return self.parent.third_derivative(self._on_parent(s))


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _waypoint_array(waypoints: npt.ArrayLike) -> np.ndarray:
    """``waypoints`` as a finite (K, n) float array, K >= 2, n >= 1.

    Raises:
        PathGeometryError: naming the waypoint (and joint) that is wrong.
    """
    try:
        w = np.array(waypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PathGeometryError(_explain_waypoints(waypoints, exc)) from None
    if w.ndim != 2:
        raise PathGeometryError(
            f"waypoints must be a (K, n) array, one row of n joint angles (rad) per waypoint; "
            f"got shape {w.shape}"
        )
    if w.shape[0] < 2:
        raise PathGeometryError(
            f"waypoints must be at least 2 (K >= 2) for a joint path; got {w.shape[0]}"
        )
    if w.shape[1] < 1:
        raise PathGeometryError("waypoints need at least one joint angle each; got empty rows")
    bad = np.argwhere(~np.isfinite(w))
    if bad.size:
        k, j = (int(i) for i in bad[0])
        raise PathGeometryError(
            f"waypoint {k}, joint {j} is {w[k, j]}; every joint angle must be finite (rad)"
        )
    return w


def _explain_waypoints(waypoints: Any, exc: Exception) -> str:
    """Why ``waypoints`` is not a (K, n) array of numbers: a ragged or non-numeric row."""
    try:
        rows = list(waypoints)
    except TypeError:
        return f"waypoints must be a (K, n) array of joint angles (rad); got {waypoints!r}"
    width = None
    for k, row in enumerate(rows):
        try:
            r = np.array(row, dtype=float)
        except (TypeError, ValueError):
            return f"waypoint {k} is not a list of joint angles (rad); got {row!r}"
        if r.ndim != 1:
            return f"waypoint {k} must be a flat list of joint angles (rad); got {row!r}"
        if width is None:
            width = r.shape[0]
        elif r.shape[0] != width:
            return (
                f"waypoint {k} has {r.shape[0]} joint angles but waypoint 0 has {width}; give "
                f"every waypoint the same joints"
            )
    return f"waypoints must be a (K, n) array of joint angles (rad): {exc}"


def _chord_parameter(w: np.ndarray) -> np.ndarray:
    r"""Cumulative joint-space chord length s_k = sum_{j<=k} |w_j - w_{j-1}|, s_0 = 0 (rad).

    Raises:
        PathGeometryError: two consecutive waypoints are equal, or the sum overflows.
    """
    with np.errstate(over="ignore"):
        chord = np.linalg.norm(np.diff(w, axis=0), axis=1)
    zero = np.flatnonzero(chord == 0.0)
    if zero.size:
        k = int(zero[0]) + 1
        raise PathGeometryError(
            f"waypoint {k} equals waypoint {k - 1}: a zero-length segment, along which the "
            f"default parameter (cumulative joint-space chord length) does not increase; remove "
            f"the repeated waypoint or give a strictly increasing parameter"
        )
    with np.errstate(over="ignore"):
        s = np.concatenate(([0.0], np.cumsum(chord)))
    if not np.isfinite(s[-1]):
        raise PathGeometryError(
            "waypoints too far apart: their cumulative joint-space chord length overflows; give "
            "waypoints of physical magnitude (rad)"
        )
    return s


def _given_parameter(parameter: npt.ArrayLike, count: int) -> np.ndarray:
    """A user's parameter, checked and shifted to start at 0.

    Raises:
        PathGeometryError: wrong length, non-finite, or not strictly increasing.
    """
    try:
        p = np.array(parameter, dtype=float)
    except (TypeError, ValueError):
        raise PathGeometryError(
            f"parameter must be a list of {count} numbers, one per waypoint; got {parameter!r}"
        ) from None
    if p.ndim != 1 or p.shape[0] != count:
        raise PathGeometryError(
            f"parameter must have one value per waypoint: {count} waypoints but parameter has "
            f"shape {p.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(p))
    if bad.size:
        k = int(bad[0])
        raise PathGeometryError(f"parameter[{k}] is {p[k]}; every parameter value must be finite")
    step = np.flatnonzero(~(p[1:] > p[:-1]))
    if step.size:
        k = int(step[0]) + 1
        raise PathGeometryError(
            f"parameter must be strictly increasing: parameter[{k}] = {float(p[k])!r} is not "
            f"above parameter[{k - 1}] = {float(p[k - 1])!r}"
        )
    with np.errstate(over="ignore"):
        shifted = p - p[0]
    if not np.isfinite(shifted[-1]):
        raise PathGeometryError(
            f"parameter spans {float(p[0])!r} to {float(p[-1])!r}, beyond the float range once "
            f"shifted to start at 0; give a parameter of physical magnitude"
        )
    step = np.flatnonzero(np.diff(shifted) <= 0.0)
    if step.size:  # rounding of the shift merged two values that were distinct
        k = int(step[0]) + 1
        raise PathGeometryError(
            f"parameter[{k - 1}] = {float(p[k - 1])!r} and parameter[{k}] = {float(p[k])!r} "
            f"coincide once the parameter is shifted to start at 0 (their difference is below "
            f"the float resolution at {float(p[k] - p[0]):.3g}); spread them apart"
        )
    out: np.ndarray = shifted
    return out


def _check_spline_finite(w: np.ndarray, s: np.ndarray,
                         coefficients: np.ndarray | None = None) -> None:
    """Refuse a spline whose slopes (or, given, coefficients (4, K - 1, n)) overflow.

    Raises:
        PathGeometryError: naming the segment whose parameter step is too short.
    """
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        values = np.diff(w, axis=0) / np.diff(s)[:, None] if coefficients is None else coefficients
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        k = int(bad[0][0] if coefficients is None else bad[0][1])
        raise PathGeometryError(
            f"parameter step of {float(s[k + 1] - s[k]):.3g} between waypoints {k} and {k + 1} "
            f"is too short for their joint change of {float(np.abs(w[k + 1] - w[k]).max()):.3g} "
            f"rad: the spline overflows; spread the parameter"
        )


class WaypointJointPath(JointPath):
    r"""The not-a-knot cubic spline q(s) through joint waypoints, as toppra interpolates them.

    The spline is scipy's ``CubicSpline(parameter, waypoints, bc_type="not-a-knot", axis=0)``
    with q' and q'' from ``derivative()``, built by :func:`redundant_toc.splines.cubic_spline` in
    the same floating-point operations (without importing scipy): the construction of toppra's
    ``SplineInterpolator(parameter, waypoints)`` (:meth:`to_toppra` gives that object), so both
    solvers see the same path. Not-a-knot makes q''' continuous at the second and second-last
    waypoints (K >= 4). With 2 waypoints scipy replaces both end conditions by the chord's slope,
    so the path is the straight line between them (q'' = 0); with 3 it is the one parabola through
    them (q''' = 0).

    Default parameter: the cumulative joint-space chord length, s_0 = 0 and
    s_k = sum_{j<=k} |w_j - w_{j-1}| (rad), so s is in rad and |q'| is about 1. A given parameter
    may start anywhere; it is shifted to start at 0, since every joint path runs over
    [0, length]. Outside [0, length] the end cubics are extended (as toppra does).

    Args:
        waypoints: (K, n) joint angles in rad, one row per waypoint, K >= 2.
        parameter: (K,) path parameter at the waypoints, strictly increasing and finite, in any
            unit (q' is then in rad per that unit); None for the chord length (rad).

    Attributes:
        waypoints: (K, n) the waypoints, rad (read-only).
        parameter: (K,) the parameter at the waypoints, shifted to start at 0 (read-only).

    Raises:
        PathGeometryError: fewer than 2 waypoints, ragged or non-finite waypoints, two consecutive
            equal waypoints under the default parameter (a zero-length segment), a parameter of
            the wrong length, non-finite or not strictly increasing, or a spline that overflows.
            The message starts with the argument at fault ("waypoint..." or "parameter...").
    """

    def __init__(self, waypoints: npt.ArrayLike, parameter: npt.ArrayLike | None = None) -> None:
        w = _waypoint_array(waypoints)
        s = _chord_parameter(w) if parameter is None else _given_parameter(parameter, w.shape[0])
        _check_spline_finite(w, s)
        spline = cubic_spline(s, w)
        _check_spline_finite(w, s, spline.c)
        self._waypoints = _read_only(w)
        self._parameter = _read_only(s)
        self._spline = spline
        self._d1 = spline.derivative()
        self._d2 = self._d1.derivative()
        self._d3 = self._d2.derivative()

    @property
    def waypoints(self) -> np.ndarray:
        """(K, n) waypoints, rad (read-only)."""
        return self._waypoints

    @property
    def parameter(self) -> np.ndarray:
        """(K,) parameter at the waypoints, starting at 0 (read-only)."""
        return self._parameter

    @property
    def length(self) -> float:
        """Last parameter value s_f (rad for the default chord length)."""
        return float(self._parameter[-1])

    @property
    def dof(self) -> int:
        return int(self._waypoints.shape[1])

    def derivatives(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q (rad), q' (rad/[s]), q'' (rad/[s]^2) at s, each (N, n) for s (N,), (n,) for a float."""
        s_arr = np.asarray(s, dtype=float)
        return self._spline(s_arr), self._d1(s_arr), self._d2(s_arr)

    @property
    def kinks(self) -> tuple[float, ...]:
        """The interior knots, where the spline's q''' (constant on each piece) may jump."""
        return tuple(float(x) for x in self._parameter[1:-1])

    def third_derivative(self, s: npt.ArrayLike) -> np.ndarray:
        """q''' (rad/[s]^3) of the spline, exact."""
        return self._d3(np.asarray(s, dtype=float))

    def to_toppra(self) -> Any:
        """toppra's ``SplineInterpolator`` over the same (shifted) parameter and waypoints.

        Returns:
            toppra.SplineInterpolator: the identical spline, for toppra's own algorithms.
        """
        import toppra  # optional at the boundary: the core does not import toppra

        return toppra.SplineInterpolator(self._parameter.copy(), self._waypoints.copy())


class CallableJointPath(JointPath):
    r"""A joint path given by a user's function of s.

    Every call of :meth:`derivatives` passes ``fn`` a (N,) array of s (a float becomes a (1,)
    array) and checks that it returns q, q', q'' each of shape (N, dof) and finite; a wrong shape
    or a non-finite value is refused there, from the first call on.

    Args:
        fn: ``fn(s) -> (q, q', q'')`` for s (N,), each (N, dof); q in rad, q' in rad/[s],
            q'' in rad/[s]^2.
        length: end value s_f > 0 of the parameter, in the unit of s.
        dof: number of joints n >= 1.

    Raises:
        PathGeometryError: ``fn`` is not callable, ``length`` is not positive and finite, or
            ``dof`` is not a positive integer; on a call, ``fn``'s answer has the wrong form.
    """

    def __init__(self, fn: Callable[[np.ndarray], Any], length: float, dof: int) -> None:
        if not callable(fn):
            raise PathGeometryError(f"fn must be callable as fn(s) -> (q, q', q''); got {fn!r}")
        if isinstance(length, bool) or not isinstance(length, (int, float, np.number)):
            raise PathGeometryError(f"length must be a number; got {length!r}")
        if not (math.isfinite(length) and length > 0.0):
            raise PathGeometryError(f"length must be positive and finite; got {length!r}")
        if isinstance(dof, bool) or not isinstance(dof, (int, np.integer)) or dof < 1:
            raise PathGeometryError(
                f"dof must be a positive integer (number of joints); got {dof!r}"
            )
        self._fn = fn
        self._length = float(length)
        self._dof = int(dof)

    @property
    def length(self) -> float:
        return self._length

    @property
    def dof(self) -> int:
        return self._dof

    def derivatives(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' from ``fn``, each (N, n) for s (N,), (n,) for a float.

        Raises:
            PathGeometryError: ``fn`` does not return three finite (N, n) arrays.
        """
        s_arr = np.asarray(s, dtype=float)
        if s_arr.ndim > 1:
            raise PathGeometryError(f"s must be a float or a (N,) array; got shape {s_arr.shape}")
        s_vec = np.atleast_1d(s_arr)
        out = self._fn(s_vec)
        if isinstance(out, np.ndarray) or not isinstance(out, (tuple, list)) or len(out) != 3:
            raise PathGeometryError(
                f"fn must return the tuple (q, q', q''); got {type(out).__name__}"
                + (f" of {len(out)} items" if isinstance(out, (tuple, list)) else "")
            )
        q, dq, ddq = (self._checked(a, name, s_vec) for a, name in zip(out, ("q", "q'", "q''")))
        if s_arr.ndim == 0:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq

    def _checked(self, value: Any, name: str, s: np.ndarray) -> np.ndarray:
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise PathGeometryError(
                f"fn returned a {name} that is not an array of numbers"
            ) from None
        expected = (s.shape[0], self._dof)
        if a.shape != expected:
            raise PathGeometryError(
                f"fn returned {name} of shape {a.shape} for s of shape {s.shape}; expected "
                f"{expected} (N, dof): one row of {self._dof} joint values per s"
            )
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            k, j = (int(i) for i in bad[0])
            raise PathGeometryError(
                f"fn returned {name} = {a[k, j]} at s = {s[k]:.6g}, joint {j}; q, q' and q'' "
                f"must be finite on [0, {self._length:g}]", s_m=s[k],
            )
        return a
