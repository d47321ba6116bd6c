r"""Paths chained end to start: one motion through several segments.

A chain of task paths (lines, arcs, waypoint paths) is one task path by arc length, each segment
starting where the previous one ends; a chain of joint paths is one joint path, each segment's
parameter continuing the previous one's. The motion along a chain has no stop at the joints
unless it is asked for, so the chain must be C1 there: the unit tangents of consecutive task
segments (or the q' of consecutive joint segments) must agree, otherwise a finite path speed
would need an infinite acceleration and the chain is refused. The curvature (q'') may jump at a
joint: the joints are breakpoints of the chain.

Units: s in m on a task chain (rad on a chain of joint-waypoint paths).
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import PathGeometryError
from .joint import JointPath
from .task import TaskPath, _shape

#: consecutive segments' unit tangents (or q') may differ by this much at a joint, relative
C1_TOLERANCE = 1e-6


def _offsets(lengths: Sequence[float]) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(lengths)))


class _Pieces:
    """Which segment a value of s lies on, and s on it."""

    def __init__(self, lengths: Sequence[float]) -> None:
        self.offsets = _offsets(lengths)
        self._inner = self.offsets[1:-1].tolist()

    @property
    def length(self) -> float:
        return float(self.offsets[-1])

    def split(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment index, local s) for each s (K,); a joint belongs to the segment after it."""
        k = np.searchsorted(self.offsets[1:-1], s, side="right")
        return k, s - self.offsets[k]

    def index(self, s: float) -> int:
        return bisect_right(self._inner, s)

    def inside(self, per_segment: Iterable[Iterable[float]]) -> tuple[float, ...]:
        """The joints, and each segment's own points shifted onto the chain, sorted."""
        points = set(self._inner)
        for off, own in zip(self.offsets[:-1], per_segment):
            points.update(float(off + p) for p in own)
        return tuple(sorted(points))


def _check_joints(segments: Sequence[Any], pieces: _Pieces, check_c1: bool, kind: str, unit: str,
                  *, end: Callable[[Any], np.ndarray], start: Callable[[Any], np.ndarray],
                  tangent: Callable[[Any, float], np.ndarray]) -> None:
    """Refuse a chain whose segment k+1 does not start at k's end (1e-9), or (``check_c1``)
    whose tangent (task: unit r'; joint: q', relative to its size) jumps at a joint."""
    for k in range(len(segments) - 1):
        s_joint = float(pieces.offsets[k + 1])
        gap = float(np.linalg.norm(end(segments[k]) - start(segments[k + 1])))
        if gap > 1e-9:
            raise PathGeometryError(
                f"segment {k + 2} starts {gap:.3g} {unit} from the end of segment {k + 1} (s = "
                f"{s_joint:.6g} {unit}); each segment must start where the previous one ends",
                s_m=s_joint)
        before = tangent(segments[k], segments[k].length)
        after = tangent(segments[k + 1], 0.0)
        scale = 1.0 if kind == "task" else max(float(np.linalg.norm(before)), 1e-12)
        if check_c1 and np.linalg.norm(after - before) > C1_TOLERANCE * scale:
            raise _joint_error(kind, k, s_joint, before, after, unit)


def _joint_error(kind: str, k: int, s_joint: float, before: npt.ArrayLike, after: npt.ArrayLike,
                 unit: str) -> PathGeometryError:
    before, after = np.asarray(before, float), np.asarray(after, float)
    if kind == "task":
        cos = float(np.clip(before @ after / (np.linalg.norm(before) * np.linalg.norm(after)),
                            -1.0, 1.0))
        what = f"the chain turns by {np.degrees(np.arccos(cos)):.4g} deg there (its tangent jumps)"
    else:
        what = (f"the chain's q' jumps there by {np.linalg.norm(after - before):.4g} rad/{unit} "
                f"(from {np.round(before, 4).tolist()} to {np.round(after, 4).tolist()})")
    return PathGeometryError(
        f"segment {k + 2} does not continue segment {k + 1} smoothly: {what}, at s = "
        f"{s_joint:.6g} {unit}; a motion through it at speed would need an infinite "
        f"acceleration, so give segments whose tangents agree at the joint (a blend), or stop "
        f"there (path.stop_between = true)", s_m=s_joint)


class _Chain:
    """What both chains share: their joints, and the segments' breakpoints and kinks on the
    chain (the joints are breakpoints)."""

    segments: tuple[TaskPath, ...] | tuple[JointPath, ...]
    pieces: _Pieces

    @property
    def joints(self) -> tuple[float, ...]:
        """s of each joint between two segments."""
        return tuple(float(x) for x in self.pieces.offsets[1:-1])

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self.pieces.inside([seg.breakpoints for seg in self.segments])

    @property
    def kinks(self) -> tuple[float, ...]:
        joints = set(self.joints)
        inner = self.pieces.inside([seg.kinks for seg in self.segments])
        return tuple(p for p in inner if p not in joints)


class ChainedTaskPath(_Chain, TaskPath):
    """Task paths one after another, by arc length: segment k+1 starts where k ends.

    Args:
        segments: the task paths (at least one), each starting at the previous one's end.
        check_c1: refuse a chain whose unit tangent jumps at a joint (False: a chain the motion
            stops on at every joint may turn there).

    Raises:
        PathGeometryError: no segment, a segment that starts away from the previous one's end
            (more than 1e-9 m), a tangent that jumps at a joint (``check_c1``), mixed
            dimensions or an orientation (pose segments are not chained yet).
    """

    kind = "segments"
    segments: tuple[TaskPath, ...]

    def __init__(self, segments: Sequence[TaskPath], check_c1: bool = True) -> None:
        segments = tuple(segments)
        if not segments:
            raise PathGeometryError("a chain of path segments needs at least one segment")
        if any(seg.has_orientation for seg in segments):
            raise PathGeometryError("pose paths (position and orientation) cannot be chained "
                                    "yet; chain position paths, or give one pose path")
        if len({seg.dim for seg in segments}) > 1:
            raise PathGeometryError("the segments of a chain must have the same task axes")
        self.pieces = _Pieces([seg.length for seg in segments])
        super().__init__(segments[0].start, self.pieces.length)
        self.segments = segments
        _check_joints(segments, self.pieces, check_c1, "task", "m",
                      end=lambda seg: seg.end, start=lambda seg: seg.start,
                      tangent=lambda seg, s: seg.tangent(s))

    def _eval(self, s: npt.ArrayLike, order: int) -> np.ndarray:
        s, scalar = _shape(s)
        k, local = self.pieces.split(s)
        out = np.empty((s.shape[0], self.dim))
        for i in np.unique(k):
            mask = k == i
            out[mask] = np.atleast_2d(self.segments[i](local[mask], order))
        return out[0] if scalar else out

    def position(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 0)

    def tangent(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 1)

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        return self._eval(s, 2)

    def describe(self) -> str:
        parts = "; ".join(f"{k + 1}: {seg.describe()}" for k, seg in enumerate(self.segments))
        return f"{len(self.segments)} segments, {self.length:.4g} m ({parts})"


class ChainedJointPath(_Chain, JointPath):
    """Joint paths one after another: segment k+1's parameter continues k's.

    Args:
        segments: the joint paths, each starting at the previous one's end configuration.
        check_c1: refuse a chain whose q' jumps at a joint.

    Raises:
        PathGeometryError: no segment, different joint counts, a segment that starts away from
            the previous one's end (1e-9 rad), a q' that jumps at a joint (``check_c1``).
    """

    segments: tuple[JointPath, ...]

    def __init__(self, segments: Sequence[JointPath], check_c1: bool = True) -> None:
        segments = tuple(segments)
        if not segments:
            raise PathGeometryError("a chain of joint paths needs at least one segment")
        if len({seg.dof for seg in segments}) > 1:
            raise PathGeometryError("the segments of a joint-path chain must move the same joints")
        self.segments = segments
        self.pieces = _Pieces([seg.length for seg in segments])
        _check_joints(segments, self.pieces, check_c1, "joint", "rad",
                      end=lambda seg: seg.q_end, start=lambda seg: seg.q_start,
                      tangent=lambda seg, s: seg.dq(s))

    @property
    def length(self) -> float:
        return self.pieces.length

    @property
    def dof(self) -> int:
        return self.segments[0].dof

    def derivatives(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        k, local = self.pieces.split(s_arr)
        out = [np.empty((s_arr.shape[0], self.dof)) for _ in range(3)]
        for i in np.unique(k):
            mask = k == i
            parts = self.segments[i].derivatives(local[mask])
            for o in range(3):
                out[o][mask] = np.atleast_2d(parts[o])
        if np.ndim(s) == 0:
            return out[0][0], out[1][0], out[2][0]
        return out[0], out[1], out[2]

    def third_derivative(self, s: npt.ArrayLike) -> np.ndarray:
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        k, local = self.pieces.split(s_arr)
        out = np.empty((s_arr.shape[0], self.dof))
        for i in np.unique(k):
            mask = k == i
            out[mask] = np.atleast_2d(self.segments[i].third_derivative(local[mask]))
        return out[0] if np.ndim(s) == 0 else out
