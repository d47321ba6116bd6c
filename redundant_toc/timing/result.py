r"""Result types of the time-optimal solvers: switches, curves' common interface, the profile.

Kept apart from the algorithms so that the solver (:mod:`.bobrow`) and its integrators
(:mod:`.curves`, :mod:`.bulirsch_stoer`) share them without importing each other.

Units: s in m, sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, TypeVar, cast

import numpy as np
import numpy.typing as npt

from .phase_plane import PhasePlane

if TYPE_CHECKING:
    from .curves import BridgeCurve

#: a time or times
_T = TypeVar("_T", float, np.ndarray)


class Curve(Protocol):
    """What every phase-plane curve offers (an integrated curve, a bridge, a slide).

    Attributes:
        sign: +1 when the curve's own time tau runs with t, -1 when against it.
        accel: "max" (sdd = g), "min" (sdd = f), "bridge" (constant sdd) or "slide" (along the
            velocity-limit curve).
        tau_end: the curve's own time at its end, s.
    """

    sign: int
    accel: str
    tau_end: float

    @property
    def s_range(self) -> tuple[float, float]: ...

    def state(self, tau: npt.ArrayLike) -> np.ndarray: ...

    def tau_at(self, s: npt.ArrayLike) -> np.ndarray: ...

    def sd_at(self, s: npt.ArrayLike) -> np.ndarray: ...

    def points(self) -> np.ndarray: ...


class SwitchKind(str, enum.Enum):
    """Why the bang-bang control switches there."""

    #: the full-acceleration curve meets the full-deceleration curve (single switching)
    CROSSING = "crossing"
    #: a curve touches the MVC tangentially (multiple switching)
    TANGENT = "tangent"
    #: the MVC is discontinuous or has a kink there
    DISCONTINUITY = "discontinuity"
    #: a zero-inertia (dynamic singular) point
    SINGULAR = "singular"
    #: the profile starts to slide along the velocity-limit curve (first-order limits bind)
    VELOCITY_LIMIT = "velocity_limit"
    #: the profile leaves the velocity-limit curve on full acceleration
    VELOCITY_LIMIT_EXIT = "velocity_limit_exit"


@dataclass(frozen=True)
class Switch:
    """A switch of the bang-bang control.

    Attributes:
        s_m: path position, m.
        sd_m_per_s: path speed there, m/s.
        t_s: time of the switch, s.
        kind: why it switches.
    """

    s_m: float
    sd_m_per_s: float
    t_s: float
    kind: SwitchKind


@dataclass(frozen=True)
class BobrowOptions:
    """Integration tolerances of the phase-plane curves.

    Attributes:
        rtol: relative tolerance of the time-domain integration.
        atol: absolute tolerance, in m and m/s.
        max_duration_s: a curve still running after this time is reported as stalled.
        max_evaluations: a curve whose integration needs more right-hand-side evaluations than
            this is given up (SolverError) instead of crawling on (the shipped examples need a
            few thousand in all; a stiff problem, e.g. a huge velocity coefficient, millions).
        integrator: ``"compiled"`` (the default: scipy's DOP853 run in compiled code with the
            events, :mod:`.compiled`; planes with a Python bounds function fall back to
            ``"dop853"``), ``"dop853"`` (scipy's ``solve_ivp`` DOP853, adaptive 8th-order
            Runge-Kutta in time, as rewritten in :mod:`redundant_toc.integration`) or
            ``"bulirsch_stoer"`` (the source's rational extrapolation of the inverse-Euler step
            [4.13], for comparison).
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_duration_s: float = 1e4
    max_evaluations: int = 200_000
    integrator: str = "compiled"


@dataclass(frozen=True)
class Segment:
    """A piece of the profile between two switches, driven by one curve.

    The curve's time is tau = tau0 + sign * (t - t_start).
    """

    t_start: float
    t_end: float
    curve: Curve | BridgeCurve
    tau0: float

    def tau(self, t: _T) -> _T:
        out: _T = self.tau0 + self.curve.sign * (t - self.t_start)
        return out


@dataclass(frozen=True)
class PhasePlaneSolution:
    """Time-optimal profile s(t), sd(t), sdd(t) along the path.

    Attributes:
        duration_s: t_f, s.
        switches: the switches in time order.
        segments: the profile's pieces, in time order.
        plane: the phase plane the profile was computed on.
        curves: every integrated curve (for plots), with its label.
        grid_points: number of grid points the path coefficients were evaluated on.
        sd_start, sd_end: the path speeds it starts and ends at, m/s.
    """

    duration_s: float
    switches: tuple[Switch, ...]
    segments: tuple[Segment, ...]
    plane: PhasePlane
    curves: tuple[tuple[str, Curve], ...] = field(default=())
    grid_points: int = 0
    sd_start: float = 0.0
    sd_end: float = 0.0

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (m), sd (m/s), sdd (m/s^2) at times t (K,) in s, clipped to [0, t_f]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        s = np.empty_like(t)
        sd = np.empty_like(t)
        sdd = np.empty_like(t)
        for k, seg in enumerate(self.segments):
            last = k == len(self.segments) - 1
            mask = (t >= seg.t_start) & ((t <= seg.t_end) if last else (t < seg.t_end))
            if not mask.any():
                continue
            y = seg.curve.state(seg.tau(t[mask]))
            s[mask] = np.clip(y[0], 0.0, self.plane.length)
            sd[mask] = np.maximum(y[1], 0.0)
            if seg.curve.accel == "bridge":
                sdd[mask] = cast("BridgeCurve", seg.curve).sdd
                continue
            if seg.curve.accel == "slide":
                sd[mask], sdd[mask] = self.plane.vlc_slope(s[mask])
                continue
            f, g, _ = self.plane.limits(s[mask], sd[mask])
            sdd[mask] = g if seg.curve.accel == "max" else f
        return s, sd, sdd


@dataclass(frozen=True)
class CurveRun:
    """What integrating one phase-plane curve gives.

    Attributes:
        curve: the integrated curve (a :class:`PhaseCurve` or an object with its interface:
            ``sign``, ``accel``, ``tau_end``, ``s_range``, ``state(tau)``, ``tau_at(s)``,
            ``sd_at(s)``, ``points()``).
        hits: for each event, ``(tau, (s, sd))`` where it first fired, or None.
        finished: True when a terminal event stopped the curve (False: time limit or failure).
        message: the integrator's message.
    """

    curve: Curve
    hits: tuple[tuple[float, tuple[float, ...]] | None, ...]
    finished: bool
    message: str
