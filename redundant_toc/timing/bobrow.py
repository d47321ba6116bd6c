r"""Bobrow's phase-plane time-optimal parameterization (docs/theory.md §8; Bobrow et al. 1985).

Single switching [Section 4.4]: integrate sdd = g(s, sd) (full acceleration) forward in time
from (0, 0), and sdd = f(s, sd) (full deceleration) backward in time from (s_f, 0); where the two
curves cross is the switch. All integrations are in the time domain with state (s, sd), so the
duration t_f = int ds / sd [4.12.1] is the integration time itself and does not lose accuracy at
the zero-speed ends. A crossing is an integration event of the backward curve (the curves it may
cross are inverted from s to their time by safeguarded Newton iterations on their dense output),
and reaching the maximum velocity curve (MVC) is an event of every curve.

Multiple switching [Section 4.7]: when the acceleration curve reaches the MVC at s_hit, the
profile must decelerate before it and touch the MVC at a switch point beyond s_hit
(:mod:`.switch_points`: tangent, discontinuity and singular points). From the first switch point
whose deceleration curve, integrated backward, crosses the profile built so far, the profile
continues by deceleration up to that point and by acceleration after it; the process repeats
until an acceleration curve reaches s_f, and the deceleration curve from (s_f, 0) closes it.
Every curve integrated from an MVC point (or from rest at the ends) bounds the feasible speed
from above, and the assembled profile is feasible, so it is the time-optimal one.

Units: s in m, sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from ..errors import (
    BoundarySpeedError,
    NeedsMultipleSwitchingError,
    OptionError,
    SolverError,
    TorqueInfeasibleError,
)
from .curves import BridgeCurve, integrate_curve, integrate_slide
from .events import (
    EV_END,
    EV_LEAVE,
    EV_MVC,
    EV_PROFILE,
    EV_STALL,
    EV_START,
    EV_STUCK,
    EV_UNDER,
    EV_VLC,
    Event,
    ProfileEvent,
    VlcEvent,
)
from .phase_plane import PhasePlane
from .result import (
    BobrowOptions,
    Curve,
    PhasePlaneSolution,
    Segment,
    Switch,
    SwitchKind,
)
from .switch_points import SwitchPoint, find_switch_points


@dataclass
class _Piece:
    curve: Curve | BridgeCurve
    s_lo: float
    s_hi: float
    kind: SwitchKind | None = None  # switch kind at the piece's start (None: not a switch)

class _Profile:
    """Pieces of curves covering [0, reach] contiguously, in increasing s."""

    def __init__(self) -> None:
        self.pieces: list[_Piece] = []

    @property
    def reach(self) -> float:
        return self.pieces[-1].s_hi if self.pieces else 0.0

    def sd_at(self, s: float) -> float:
        for piece in reversed(self.pieces):
            if s >= piece.s_lo:
                return float(piece.curve.sd_at(min(s, piece.s_hi))[0])
        return float(self.pieces[0].curve.sd_at(s)[0])

    def cut(self, s: float) -> None:
        """Keep the profile on [0, s] only."""
        self.pieces = [p for p in self.pieces if p.s_lo < s]
        self.pieces[-1].s_hi = s

    def crossing_event(self) -> ProfileEvent:
        reach, sd_reach = self.reach, self.sd_at(self.reach)

        def event(tau: float, y: np.ndarray) -> float:
            if y[0] > reach:  # beyond the profile: keep the function negative and continuous
                out: float = min(y[1] - sd_reach, 0.0) - (y[0] - reach)
                return out
            out1: float = y[1] - self.sd_at(max(y[0], 0.0))
            return out1

        ev = cast(ProfileEvent, event)
        ev.terminal, ev.direction, ev.code = True, 1, EV_PROFILE
        ev.profile = self
        return ev

def reach_end_event(plane: PhasePlane) -> Event:
    """The curve reaches the path's end s_f (terminal)."""
    s_f = plane.length

    def event(tau: float, y: np.ndarray) -> float:
        out: float = y[0] - s_f
        return out

    ev = cast(Event, event)
    ev.terminal, ev.direction, ev.code = True, 1, EV_END
    return ev


def stall_event() -> Event:
    """The curve's speed falls back to zero (terminal)."""
    def event(tau: float, y: np.ndarray) -> float:
        return y[1] if tau > 0.0 else 1.0

    ev = cast(Event, event)
    ev.terminal, ev.direction, ev.code = True, -1, EV_STALL
    return ev


def mvc_event(plane: PhasePlane, s_start: float) -> Event:
    """The curve leaves the feasible set (reaches the MVC), ignoring its first 1e-9 of the path."""
    skip = 1e-9 * plane.length

    def event(tau: float, y: np.ndarray) -> float:
        if abs(y[0] - s_start) < skip:
            return 1.0
        return plane.margin_at(y[0], max(y[1], 0.0))

    ev = cast(Event, event)
    ev.terminal, ev.direction, ev.code = True, -1, EV_MVC
    return ev


#: what goes wrong at a path end, and what it means for the motion
REST_FAILURES = {
    "hold": ("cannot hold the arm at rest", "no motion along the path can {verb} there"),
    "start": ("allow no forward acceleration from rest", "the motion cannot start"),
    "stop": ("allow no deceleration into rest", "the motion cannot stop there"),
}

def _rest_error(plane: PhasePlane, s: float, what: str, failure: str) -> TorqueInfeasibleError:
    """The error for a path end that the limits make impossible at rest, naming the worst row.

    The error carries ``s_m``, ``failure`` (a key of :data:`REST_FAILURES`), ``row`` (0-based,
    the row whose torque at rest is farthest outside its bounds), ``holding`` (that torque, the
    row's c at rest) and ``bounds`` (its lo, hi there), so that a caller who knows the robot can
    name the joint.
    """
    _, _, _, c, lo, hi = plane.coefficients(s)
    if not plane.affine:
        assert plane.rows.bounds_fn is not None  # not affine: the bounds are a function
        lo, hi = plane.rows.bounds_fn(np.array([s]), np.array([0.0]))
    c, lo, hi = c[0], np.asarray(lo)[0], np.asarray(hi)[0]
    excess = np.maximum(lo - c, c - hi)  # > 0: the holding term alone is outside the bounds
    j = int(np.argmax(excess))
    detail = (
        f"row {j + 1} needs {c[j]:.4g} at rest, outside its bounds [{lo[j]:.4g}, {hi[j]:.4g}]"
        if excess[j] > 0.0 else "no acceleration satisfies every row at once"
    )
    problem, consequence = REST_FAILURES[failure]
    verb = "start" if what == "start" else "end"
    err = TorqueInfeasibleError(
        f"the torque limits {problem} at the path {what} (s = {s:.4f} m): {detail}, so "
        f"{consequence.format(verb=verb)}; raise the limits",
        s_m=s, failure=failure, row=j, holding=float(c[j]), bounds=(float(lo[j]), float(hi[j])),
    )
    return err

def _check_rest_ends(plane: PhasePlane, sd_start: float = 0.0, sd_end: float = 0.0) -> None:
    """Refuse path ends that the limits make impossible: at rest, an end where the arm cannot be
    held, started or stopped; moving, a speed above the speed limit (MVC or VLC) there."""
    s_f = plane.length
    at_rest = {}
    for s_check, what, sd in ((0.0, "start", sd_start), (s_f, "end", sd_end)):
        if sd > 0.0:
            check_moving_end(plane, s_check, what, sd)
            continue
        f, g, z = at_rest[what] = plane.limits_at(s_check, 0.0)
        if z < 0.0 or f > g:
            raise _rest_error(plane, s_check, what, "hold")
    if "start" in at_rest and at_rest["start"][1] <= 0.0:
        raise _rest_error(plane, 0.0, "start", "start")
    if "end" in at_rest and at_rest["end"][0] >= 0.0:
        raise _rest_error(plane, s_f, "end", "stop")


def check_moving_end(plane: PhasePlane, s: float, what: str, sd: float) -> None:
    """Refuse a boundary speed ``sd`` at the path end ``s`` above the speed limit there."""
    vlc = plane.vlc_at(s)[0]
    if sd <= vlc * (1.0 + 1e-9) and plane.margin_at(s, sd) >= 0.0:
        return
    mvc = float(plane.mvc(np.array([s]))[0])
    limit, name = (vlc, "velocity limits") if vlc < mvc else (mvc, "maximum velocity curve")
    raise BoundarySpeedError(
        f"the {what} speed {sd:.6g} m/s lies above the {name} at the path {what} "
        f"(s = {s:.4f} m: at most {limit:.6g} m/s), so no admissible motion passes there "
        f"at that speed; lower it to at most {limit:.6g} m/s",
        s_m=s, sd_m_per_s=sd, limit_m_per_s=limit, end=what, reason="above_limit",
    )


def boundary_speed(sd: Any, what: str) -> float:
    """``sd`` as a path speed (m/s) at the path ``what`` ("start", "end").

    Raises:
        OptionError: not a finite number >= 0.
    """
    try:
        value = float(sd)
    except (TypeError, ValueError):
        value = float("nan")
    if isinstance(sd, bool) or not (np.isfinite(value) and value >= 0.0):
        raise OptionError(f"the {what} speed must be a finite number >= 0 (the path speed sd "
                          f"at the path {what}, m/s); got {sd!r}")
    return value


def _accelerate(plane: PhasePlane, s0: float, sd0: float, options: BobrowOptions
                ) -> tuple[Curve, str]:
    """Acceleration curve from (s0, sd0) to s_f, the MVC, the VLC or a stall.

    Returns:
        (curve, stop) with stop "end" (reached s_f), "mvc" or "vlc" (the point where it stopped is
        the curve's end).
    """
    events = [reach_end_event(plane), mvc_event(plane, s0), stall_event()]
    if plane.has_velocity_limits:
        events.append(vlc_event(plane, s0))
    run = integrate_curve(plane, [s0, sd0], +1, "max", events, options)
    if run.hits[2] is not None:
        raise SolverError(
            f"the acceleration curve from s = {s0:.4f} m stalls at s = {run.hits[2][1][0]:.4f} m "
            f"(speed back to zero); the torque limits cannot move the arm along the path",
            s_m=run.hits[2][1][0],
        )
    if not run.finished:
        raise SolverError(f"the acceleration curve from s = {s0:.4f} m did not finish: "
                          f"{run.message}", s_m=s0)
    if run.hits[0] is not None:
        return run.curve, "end"
    if len(run.hits) > 3 and run.hits[3] is not None:
        return run.curve, "vlc"
    return run.curve, "mvc"


def _slide(plane: PhasePlane, s0: float, options: BobrowOptions) -> tuple[Curve | None, str]:
    """Slide along the VLC from s0 while the limits allow it.

    Returns:
        (curve, stop) with stop "end" (reached s_f), "leave" (sliding needs more acceleration than
        g: the profile drops below the VLC on full acceleration) or "stuck" (sliding needs more
        deceleration than f, or the torque MVC dips below the VLC: a switch point lies ahead);
        curve is None when the slide is not admissible from its start.
    """
    s_f = plane.length
    skip = 1e-9 * s_f
    # where sliding is not admissible right away, a step of the integration could jump over the
    # short stretch that says so: decide it here, at the start
    v0, p0 = plane.vlc_at(s0 + 2.0 * skip)
    f0, g0, _ = plane.limits_at(s0 + 2.0 * skip, v0 * (1.0 - 1e-9))
    if f0 - p0 > 0.0 or plane.margin_at(s0 + 2.0 * skip, v0) < 0.0:
        return None, "stuck"
    if p0 - g0 > 0.0:
        return None, "leave"

    def reach_end(tau: float, y: np.ndarray) -> float:
        out: float = y[0] - s_f
        return out

    reach_end_ev = cast(Event, reach_end)
    reach_end_ev.terminal, reach_end_ev.direction, reach_end_ev.code = True, 1, EV_END

    def leave(tau: float, y: np.ndarray) -> float:  # > 0: the VLC climbs faster than full acceleration allows
        if y[0] - s0 < skip:
            return -1.0
        v, p = plane.vlc_at(y[0])
        return p - plane.limits_at(y[0], v * (1.0 - 1e-9))[1]

    leave_ev = cast(Event, leave)
    leave_ev.terminal, leave_ev.direction, leave_ev.code = True, 1, EV_LEAVE

    def stuck(tau: float, y: np.ndarray) -> float:  # > 0: the VLC falls faster than full deceleration allows
        if y[0] - s0 < skip:
            return -1.0
        v, p = plane.vlc_at(y[0])
        return plane.limits_at(y[0], v * (1.0 - 1e-9))[0] - p

    stuck_ev = cast(Event, stuck)
    stuck_ev.terminal, stuck_ev.direction, stuck_ev.code = True, 1, EV_STUCK

    def under_mvc(tau: float, y: np.ndarray) -> float:  # < 0: the torque MVC is below the VLC
        if y[0] - s0 < skip:
            return 1.0
        v, _ = plane.vlc_at(y[0])
        return plane.margin_at(y[0], v)

    under_mvc_ev = cast(Event, under_mvc)
    under_mvc_ev.terminal, under_mvc_ev.direction, under_mvc_ev.code = True, -1, EV_UNDER
    run = integrate_slide(plane, s0, (reach_end_ev, leave_ev, stuck_ev, under_mvc_ev), options)
    if not run.finished:
        raise SolverError(f"sliding along the velocity limits from s = {s0:.4f} m did not "
                          f"finish: {run.message}", s_m=s0)
    if run.hits[0] is not None:
        return run.curve, "end"
    if run.hits[1] is not None:
        return run.curve, "leave"
    return run.curve, "stuck"


def _advance(plane: PhasePlane, s0: float, sd0: float, kind: SwitchKind | None, profile: _Profile,
             tried: list[tuple[str, Curve]], label: str, options: BobrowOptions,
             slide_first: bool = False) -> bool:
    """Extend ``profile`` from (s0, sd0) by full acceleration and slides along the VLC.

    Returns:
        True when the profile reached s_f, False when it stopped on the MVC or on the VLC where
        no admissible motion follows it (``profile.reach`` is that point).
    """
    s, sd = s0, sd0
    for _ in range(10_000):
        if slide_first:
            curve, stop = _slide(plane, s, options)
            s_end = s
            if curve is not None:  # None: not admissible from its very start
                tried.append((f"velocity limit from s = {s:.4f} m", curve))
                s_end = curve.s_range[1]
                profile.pieces.append(_Piece(curve, s, s_end, kind))
            if stop != "leave":
                return stop == "end"
            s, sd = s_end, float(plane.vlc(s_end)[0]) * (1.0 - 1e-9)
            kind = SwitchKind.VELOCITY_LIMIT_EXIT
            label = f"acceleration from the velocity limit at s = {s_end:.4f} m"
        curve, stop = _accelerate(plane, s, sd, options)
        tried.append((label, curve))
        profile.pieces.append(_Piece(curve, s, curve.s_range[1], kind))
        if stop != "vlc":
            return stop == "end"
        s = curve.s_range[1]
        kind, slide_first = SwitchKind.VELOCITY_LIMIT, True
    raise SolverError(f"the profile switches between the velocity limits and full acceleration "
                      f"more than 10000 times before s = {s:.4f} m; check the velocity limits",
                      s_m=s)


def vlc_event(plane: PhasePlane, s_start: float, ahead_of: float | None = None) -> VlcEvent:
    """The curve reaches the velocity-limit curve, ignoring its first 1e-9 of the path and,
    with ``ahead_of``, everything at or behind that s (a profile there is crossed first)."""
    skip = 1e-9 * plane.length

    def event(tau: float, y: np.ndarray) -> float:
        if abs(y[0] - s_start) < skip or (ahead_of is not None and y[0] <= ahead_of):
            return 1.0
        out: float = plane.vlc_at(y[0])[0] - y[1]
        return out

    ev = cast(VlcEvent, event)
    ev.terminal, ev.direction, ev.code = True, -1, EV_VLC
    ev.ahead_of = -np.inf if ahead_of is None else float(ahead_of)
    return ev


def _decelerate(plane: PhasePlane, s0: float, sd0: float, profile: _Profile, options: BobrowOptions
                ) -> tuple[Curve, float | None]:
    """Deceleration curve integrated backward from (s0, sd0) until it crosses ``profile``.

    Returns:
        (curve, s_cross); s_cross None when it met the MVC or s = 0 first, ``_BELOW_START``
        when it reached s = 0 below a moving start's speed.
    """

    def reach_start(tau: float, y: np.ndarray) -> float:
        out: float = y[0]
        return out

    reach_start_ev = cast(Event, reach_start)
    reach_start_ev.terminal, reach_start_ev.direction, reach_start_ev.code = True, -1, EV_START
    events: list[Event] = [reach_start_ev, mvc_event(plane, s0), profile.crossing_event()]
    if plane.has_velocity_limits:
        events.append(vlc_event(plane, s0, ahead_of=profile.reach))
    run = integrate_curve(plane, [s0, sd0], -1, "min", events, options)
    if run.hits[2] is not None:
        return run.curve, run.hits[2][1][0]
    if run.hits[0] is not None and profile.pieces and profile.sd_at(0.0) > 0.0:
        # back at the start, below a moving start: braking from sd_start cannot reach this curve
        return run.curve, _BELOW_START
    return run.curve, None


#: :func:`_decelerate` reached s = 0 below the start speed
_BELOW_START = -1.0

#: a moving start within this relative distance below the braking curve into the end lies on it
START_RTOL = 1e-6

def solve_bobrow(plane: PhasePlane, options: BobrowOptions = BobrowOptions(),
                 sd_start: float = 0.0, sd_end: float = 0.0) -> PhasePlaneSolution:
    """Time-optimal profile along a path, with as many switches as it needs.

    Args:
        plane: phase plane of the path (grid from 0 to s_f).
        options: integration tolerances.
        sd_start: path speed at s = 0, m/s (0: the motion starts at rest).
        sd_end: path speed at s_f, m/s (0: it ends at rest).

    Returns:
        The profile, its duration and its switches; it starts at (0, sd_start) and ends at
        (s_f, sd_end).

    Raises:
        OptionError: a boundary speed is not a finite number >= 0.
        BoundarySpeedError: a boundary speed lies above the speed limit at its end, or the arm
            cannot slow from sd_start to sd_end within the path.
        TorqueInfeasibleError: the limits cannot start the motion from rest at s = 0, stop it at
            s_f, or hold the arm at rest at an end that is at rest.
        SolverError: a curve stalls inside the path, or no switch point lets the profile continue
            past a point where it meets the MVC.
    """
    sd_start, sd_end = boundary_speed(sd_start, "start"), boundary_speed(sd_end, "end")
    _check_rest_ends(plane, sd_start, sd_end)
    s_f = plane.length
    tried: list[tuple[str, Curve]] = []
    profile = _Profile()
    on_vlc = sd_start > 0.0 and sd_start >= plane.vlc_at(0.0)[0] * (1.0 - 1e-9)
    label = "acceleration from rest" if sd_start == 0.0 else (
        f"acceleration from sd = {sd_start:.4g} m/s")
    done = _advance(plane, 0.0, sd_start, None, profile, tried, label, options,
                    slide_first=on_vlc)
    candidates: list[SwitchPoint] | None = None
    end_label = "deceleration to rest" if sd_end == 0.0 else (
        f"deceleration to sd = {sd_end:.4g} m/s")
    while True:
        # can the deceleration curve into the end state close the profile built so far?
        backward, s_cross = _decelerate(plane, s_f, sd_end, profile, options)
        if s_cross == _BELOW_START:
            if float(backward.sd_at(0.0)[0]) < sd_start * (1.0 - START_RTOL):
                raise _cannot_slow(plane, sd_start, sd_end, backward)
            # the start lies on the braking curve into the end (to the integration's accuracy):
            # the whole profile is that curve
            profile.pieces = []
            tried.append((end_label, backward))
            profile.pieces.append(_Piece(backward, 0.0, s_f, None))
            return replace(_assemble(plane, profile, tried), sd_start=sd_start, sd_end=sd_end)
        if s_cross is not None:
            tried.append((end_label, backward))
            break
        if done and sd_end > 0.0 and profile.sd_at(s_f) < sd_end:
            reach = profile.sd_at(s_f)
            raise BoundarySpeedError(
                f"the end speed {sd_end:.6g} m/s cannot be reached within the path "
                f"({s_f:.4f} m long): accelerating as hard as the limits allow from the start "
                f"speed {sd_start:.6g} m/s, the arm reaches only {reach:.6g} m/s at its end; "
                f"lower the end speed, raise the start speed or lengthen the path",
                s_m=s_f, end="end", sd_m_per_s=sd_end, limit_m_per_s=reach,
                reason="cannot_reach",
            )
        if done:
            raise SolverError(
                f"the deceleration curve from (s_f = {s_f:.4f} m, sd = {sd_end:.4g} m/s) never "
                f"crossed the acceleration profile (it stopped at s = "
                f"{backward.s_range[0]:.4f} m)", s_m=backward.s_range[0],
            )
        s_hit = profile.reach
        if candidates is None:
            candidates = find_switch_points(plane)
        # a point counts when it lies ahead of the hit, or when the hit lies inside its gap (a
        # singular point's, or the break interval of a jump in the rows)
        ahead = [p for p in candidates if p.s_left_m > s_hit + 1e-9 * s_f
                 or p.s_left_m < p.s_right_m and p.s_left_m <= s_hit < p.s_right_m]
        below_start = False
        for point in ahead:
            dec, s_dec = _decelerate(plane, point.s_left_m, point.sd_start_m_per_s, profile, options)
            if s_dec == _BELOW_START:
                below_start = True
                continue
            if s_dec is not None:
                break
        else:
            sd_hit = profile.sd_at(s_hit)
            if below_start:
                raise BoundarySpeedError(
                    f"from the start speed {sd_start:.6g} m/s the profile meets the maximum "
                    f"velocity curve at s = {s_hit:.4f} m (sd = {sd_hit:.4f} m/s), and no "
                    f"braking curve from a switch point beyond it stays above the start: the "
                    f"arm cannot slow down in time; lower the start speed",
                    s_m=s_hit, end="start", sd_m_per_s=sd_start, reason="cannot_slow",
                )
            raise NeedsMultipleSwitchingError(
                f"the profile meets the maximum velocity curve at s = {s_hit:.4f} m, "
                f"sd = {sd_hit:.4f} m/s, and no switch point beyond it lets it continue "
                f"({len(candidates)} candidates on the MVC); the path may be infeasible or need a "
                f"finer grid (grid_points)", s_m=s_hit,
            )
        tried.append((f"deceleration to {point.kind} switch s = {point.s_m:.4f} m", dec))
        profile.cut(s_dec)
        profile.pieces.append(_Piece(dec, s_dec, point.s_left_m, SwitchKind.CROSSING))
        kind: SwitchKind | None = SwitchKind(point.kind)
        if point.s_right_m > point.s_left_m:
            bridge = BridgeCurve(point.s_left_m, point.sd_start_m_per_s,
                                 point.s_right_m, point.sd_start_m_per_s)
            profile.pieces.append(_Piece(bridge, point.s_left_m, point.s_right_m, kind))
            kind = None
        done = _advance(
            plane, point.s_right_m, point.sd_start_m_per_s, kind, profile, tried,
            f"acceleration from {point.kind} switch s = {point.s_m:.4f} m", options,
            slide_first=point.kind == "velocity_limit",
        )

    profile.cut(s_cross)
    profile.pieces.append(_Piece(backward, s_cross, s_f, SwitchKind.CROSSING))
    return replace(_assemble(plane, profile, tried), sd_start=sd_start, sd_end=sd_end)


def _cannot_slow(plane: PhasePlane, sd_start: float, sd_end: float, braking: Curve
                 ) -> BoundarySpeedError:
    """The error for a start speed the arm cannot brake from to ``sd_end`` within the path."""
    sd_max = float(braking.sd_at(0.0)[0])
    target = "rest" if sd_end == 0.0 else f"{sd_end:.6g} m/s"
    return BoundarySpeedError(
        f"from the start speed {sd_start:.6g} m/s the arm cannot slow to {target} within the "
        f"path ({plane.length:.4f} m long): braking as hard as the limits allow all the way, it "
        f"would have to start at most at {sd_max:.6g} m/s; lower the start speed, raise the end "
        f"speed or lengthen the path",
        s_m=0.0, end="start", sd_m_per_s=sd_start, limit_m_per_s=sd_max, reason="cannot_slow",
    )


def _assemble(plane: PhasePlane, profile: _Profile, tried: list[tuple[str, Curve]]
              ) -> PhasePlaneSolution:
    segments, switches = [], []
    t = 0.0
    for piece in profile.pieces:
        curve = piece.curve
        tau_lo = float(curve.tau_at(piece.s_lo)[0])
        tau_hi = float(curve.tau_at(piece.s_hi)[0])
        duration = abs(tau_hi - tau_lo)
        if piece.kind is not None:
            sd = float(curve.sd_at(piece.s_lo)[0])
            switches.append(Switch(float(piece.s_lo), sd, t, piece.kind))
        segments.append(Segment(t, t + duration, curve, tau_lo))
        t += duration
    return PhasePlaneSolution(
        duration_s=t,
        switches=tuple(switches),
        segments=tuple(segments),
        plane=plane,
        curves=tuple(tried),
        grid_points=plane.s_grid.shape[0],
    )
