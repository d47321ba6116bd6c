r"""Verification by simulation (docs/theory.md §11; the source's Ch. 6).

Drive a simulated arm with the planned torques and compare its motion with the plan:

.. math::
    \ddot q = M^{-1}(q)\,(\tau(t) - h(q, \dot q))      [6.4]

evaluated with Pinocchio's ABA, from q0 at rest. Two torque laws:

* **open loop** (the source's check): tau(t) is the plan's torque, exactly
  ``trajectory.sample(t).tau``;
* **feedback**: computed-torque feedback on top of the planned feedforward,

  .. math::
      \tau = \tau_{plan}(t) + M(q)\,(K_p\,e + K_d\,\dot e),\qquad e = q_{plan}(t) - q,

  with K_p = omega_n^2 and K_d = 2 zeta omega_n for every joint, so that each joint's error
  behaves (near the plan) like a critically damped second-order system of natural frequency
  omega_n.

The planned torques jump at the switches of the bang-bang control, so the motion is integrated
piecewise between switch times; inside a piece the torque is smooth and an adaptive high-order
integrator (scipy's DOP853 by default, tight tolerances) is accurate. Within a piece the plan is
always evaluated on that piece's own side of the switch (the left limit at the piece's end).

**Torque saturation.** The physical arm cannot exceed its torque limits, so the commanded torque
(plan, plus the feedback correction) is clipped at the bounds that every torque constraint of the
trajectory allows at the *simulated* state (the tightest of them,
:func:`~.constraints.torque.torque_bounds`; they depend on qd for velocity-dependent limits). Open
loop the command is the plan's torque, within its bounds by construction (up to the plan's check
tolerance, 0.1 % of the half-width), so the clipping changes it by at most that much. Each run
reports how long it saturated (the command beyond a bound by more than :data:`SATURATION_RTOL` of
the half-width, measured on the recorded samples) and the largest excess of the unsaturated command
over a bound, per joint. A time-optimal plan keeps some joint at a bound at every instant, so it
leaves no margin for a correction in that direction: from a perturbed start that joint saturates
for most of the motion and the computed-torque feedback, deprived of the correction it asks for,
can end farther from the path than open loop. ``SimulationOptions(saturate=False)`` shows what the
law does with unlimited torque.

**Bounded work.** The cost is about half a millisecond per right-hand-side evaluation (the plan is
sampled at every one), and feedback needs about a thousand (a slow motion) to six thousand (the
reference examples) evaluations per second of motion; unbounded, a valid 1212 s motion ran
past ten minutes. A motion longer than :data:`MAX_DURATION_S` (120 s) is refused before
integrating (:class:`~.errors.OptionError`, exit code 2), and a run that needs more than
:data:`MAX_EVALUATIONS` evaluations (a long fast motion, or a stiff feedback such as a very high
omega_n) is stopped with the same error, so one ``simulate`` (two runs) stays within a few
minutes (a 110 s motion: 52 s). Both caps are fields of :class:`SimulationOptions`.

Notation: t in s; q (K, n) rad, qd rad/s, tau N*m; task points (K, m) m.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .constants import CONTROLLER_RATE_HZ
from .constraints.base import of_type
from .constraints.torque import TorqueLimits, torque_bounds
from .errors import OptionError, SolverError
from .trajectory import Trajectory

#: longest motion simulated, s (a documented cap on the work: about 0.5 ms per evaluation)
MAX_DURATION_S = 120.0

#: right-hand-side evaluations one run may take before it is stopped
MAX_EVALUATIONS = 300_000

#: a command beyond a bound by more than this fraction of the bound's half-width counts as
#: saturated (the plan's own check tolerance, so the open-loop clipping of a bang-bang plan
#: does not count)
SATURATION_RTOL = 1e-3


class SimulationMode(str, enum.Enum):
    """Which torque law drives the simulated arm."""

    #: the planned torques alone (the source's check)
    OPEN_LOOP = "open_loop"
    #: planned torques plus computed-torque PD feedback on the joint error
    FEEDBACK = "feedback"


@dataclass(frozen=True)
class FeedbackGains:
    r"""Gains of the computed-torque feedback, the same for every joint.

    Attributes:
        natural_frequency_rad_s: omega_n of the closed-loop joint error, rad/s.
        damping_ratio: zeta (1 = critically damped).
    """

    natural_frequency_rad_s: float = 30.0
    damping_ratio: float = 1.0

    @property
    def kp(self) -> float:
        """K_p = omega_n^2, in 1/s^2."""
        return self.natural_frequency_rad_s**2

    @property
    def kd(self) -> float:
        """K_d = 2 zeta omega_n, in 1/s."""
        return 2.0 * self.damping_ratio * self.natural_frequency_rad_s


@dataclass(frozen=True)
class SimulationOptions:
    """How the simulation integrates and what it records.

    Attributes:
        method: scipy ``solve_ivp`` method ("DOP853" or "Radau" are the accurate ones).
        rtol: relative tolerance of the integration.
        atol: absolute tolerance, in rad and rad/s.
        output_rate_hz: rate of the recorded samples, Hz (switch times and the end are added).
        gains: feedback gains (feedback mode only).
        initial_offset_rad: (n,) or (1,) added to q0 at the start of the simulated motion, rad
            (empty: none). A perturbation shows what the feedback does: open loop the error
            persists and grows; with unlimited torque the feedback removes it at the rate
            omega_n, within the torque limits it saturates (see the module docstring).
        saturate: clip the command at the torque bounds at the simulated state (the physical
            arm); False applies it unclipped, an arm without torque limits, to study the law
            itself (the saturation figures are still measured).
        max_duration_s: longest motion simulated, s; a longer one is refused.
        max_evaluations: right-hand-side evaluations one run may take; beyond, it is stopped.
    """

    method: str = "DOP853"
    rtol: float = 1e-11
    atol: float = 1e-12
    output_rate_hz: float = CONTROLLER_RATE_HZ
    gains: FeedbackGains = field(default_factory=FeedbackGains)
    initial_offset_rad: tuple[float, ...] = ()
    saturate: bool = True
    max_duration_s: float = MAX_DURATION_S
    max_evaluations: int = MAX_EVALUATIONS


@dataclass(frozen=True)
class TorqueSaturation:
    """How long and how far a run's commanded torque went beyond its bounds.

    Attributes:
        saturated_time_s: time during which some joint's command was beyond a bound by more
            than :data:`SATURATION_RTOL` of its half-width (trapezoid on the recorded samples), s.
        saturated_fraction: ``saturated_time_s`` over the motion's duration.
        max_excess_nm: (n,) per joint, the largest excess of the unsaturated command over a
            bound, N*m (0 where it never went beyond).
        clipped: whether the command was clipped at the bounds (``SimulationOptions.saturate``).
    """

    saturated_time_s: float
    saturated_fraction: float
    max_excess_nm: tuple[float, ...]
    clipped: bool = True

    def to_dict(self) -> dict:
        return {
            "clipped": self.clipped,
            "saturated_time_s": self.saturated_time_s,
            "saturated_fraction": self.saturated_fraction,
            "max_excess_nm": list(self.max_excess_nm),
        }


@dataclass(frozen=True)
class SimulationResult:
    """One simulated run against its plan.

    Attributes:
        mode: the torque law.
        t: (K,) sample times, s (uniform at the output rate, plus switch times and t_f).
        q, qd: (K, n) simulated joint angles (rad) and velocities (rad/s).
        tau: (K, n) torques applied to the simulated arm at ``t``: the command clipped at the
            bounds at the simulated state, N*m (at a switch time the torque after the switch).
        tau_commanded: (K, n) the torque law's command before saturation, N*m (open loop
            exactly the plan's).
        tau_plan: (K, n) the plan's torque at ``t``, N*m.
        tau_min, tau_max: (K, n) the torque bounds at the simulated (q, qd), N*m; None when the
            trajectory has no torque constraint (then nothing is clipped).
        q_plan: (K, n) planned joint angles, rad.
        task_point_m: (K, m) simulated end-effector position fk(q), m.
        planned_point_m: (K, m) planned task point r(s(t)), m (fk(q_plan(t)) for a joint path,
            which has no task path).
        max_joint_error_rad: max over t and joints of |q - q_plan|, rad.
        max_path_deviation_m: max over t of |fk(q(t)) - r(s(t))|, m.
        final_position_error_m: |fk(q(t_f)) - r(s_f)|, m.
        final_speed_rad_s: max over joints of |qd(t_f)|, rad/s (the plan ends at rest).
        max_feedback_torque_nm: max over t and joints of the commanded correction
            |tau_commanded - tau_plan|, before saturation, N*m (0 open loop).
        evaluations: number of right-hand-side evaluations of the integrator.
        saturation: how long and how far the command went beyond the bounds; None without a
            torque constraint.
        gains: the feedback gains, or None in open loop.
    """

    mode: SimulationMode
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tau_commanded: np.ndarray
    tau_plan: np.ndarray
    tau_min: np.ndarray | None
    tau_max: np.ndarray | None
    q_plan: np.ndarray
    task_point_m: np.ndarray
    planned_point_m: np.ndarray
    max_joint_error_rad: float
    max_path_deviation_m: float
    final_position_error_m: float
    final_speed_rad_s: float
    max_feedback_torque_nm: float
    evaluations: int
    saturation: TorqueSaturation | None = None
    gains: FeedbackGains | None = None

    @property
    def path_deviation_m(self) -> np.ndarray:
        """(K,) |fk(q(t)) - r(s(t))| in m."""
        return np.linalg.norm(self.task_point_m - self.planned_point_m, axis=1)

    def summary(self) -> dict:
        """The figures that ``simulate --json`` writes for this mode."""
        d = {
            "max_joint_error_rad": self.max_joint_error_rad,
            "max_path_deviation_m": self.max_path_deviation_m,
            "final_position_error_m": self.final_position_error_m,
            "final_speed_rad_s": self.final_speed_rad_s,
            "max_feedback_torque_nm": self.max_feedback_torque_nm,
            "evaluations": self.evaluations,
            "torque_saturation": None if self.saturation is None else self.saturation.to_dict(),
        }
        if self.gains is not None:
            d["natural_frequency_rad_s"] = self.gains.natural_frequency_rad_s
            d["damping_ratio"] = self.gains.damping_ratio
        return d


@dataclass(frozen=True)
class SimulationReport:
    """Both runs of one problem.

    Attributes:
        name: the problem's name.
        duration_s: the plan's t_f, s.
        switch_times_s: where the integration was split (switches and segment joints), s.
        method: integrator used.
        open_loop: the open-loop run.
        feedback: the feedback run.
        initial_offset_rad: the perturbation of q0 both runs started from, rad (empty: none;
            written as null in the JSON).
    """

    name: str
    duration_s: float
    switch_times_s: tuple[float, ...]
    method: str
    open_loop: SimulationResult
    feedback: SimulationResult
    initial_offset_rad: tuple[float, ...] = ()

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "duration_s": self.duration_s,
            "switch_times_s": list(self.switch_times_s),
            "method": self.method,
            "initial_offset_rad": list(self.initial_offset_rad) or None,
            SimulationMode.OPEN_LOOP.value: self.open_loop.summary(),
            SimulationMode.FEEDBACK.value: self.feedback.summary(),
        }


class TorqueLaw:
    r"""The torque applied to the simulated arm at time t and state (q, qd), (n,) in N*m.

    The command (:meth:`command`) is open loop the plan's torque, ``trajectory.sample(t).tau``;
    with feedback the computed-torque term M(q)(K_p e + K_d e') is added. The applied torque
    (:meth:`torque`) is the command clipped at the torque bounds at the simulated (q, qd), the
    tightest that all of the trajectory's torque constraints allow. The integrator calls
    :meth:`torque` and the recorded result :meth:`commands` (the same law on many samples at
    once), so what the result reports is what drove the arm.

    Args:
        trajectory: the plan.
        mode: open loop or feedback.
        gains: feedback gains (ignored in open loop).
        saturate: clip at the bounds (nothing to clip without a torque constraint).
    """

    def __init__(
        self, trajectory: Trajectory, mode: SimulationMode, gains: FeedbackGains,
        saturate: bool = True,
    ) -> None:
        self.trajectory = trajectory
        self.robot = trajectory.robot
        self.mode = SimulationMode(mode)
        self.gains = gains
        self.limits = of_type(trajectory.constraints, TorqueLimits)
        self.saturate = saturate and bool(self.limits)

    def command(
        self, t: float, q: np.ndarray, qd: np.ndarray, t_cap: float | None = None
    ) -> np.ndarray:
        """Commanded torque (n,) in N*m, before saturation, at time t (s) and state q, qd.

        Args:
            t: time, s.
            q, qd: simulated joint angles (rad) and velocities (rad/s), (n,).
            t_cap: the plan is sampled at min(t, t_cap): the integrator of a piece that ends at
                a switch passes the time just before it, so it never sees the next piece's torque.
        """
        plan = self.trajectory.sample(t if t_cap is None else min(t, t_cap), measure=False)
        return self._law(plan.tau, plan.q, plan.qd, q[None, :], qd[None, :])[0]

    def torque(
        self, t: float, q: np.ndarray, qd: np.ndarray, t_cap: float | None = None
    ) -> np.ndarray:
        """Applied torque (n,) in N*m: :meth:`command` clipped at the bounds at (q, qd)."""
        tau = self.command(t, q, qd, t_cap)
        if not self.saturate:
            return tau
        return np.clip(tau, *torque_bounds(self.limits, q, qd))

    def commands(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray):
        """The law on K samples at once (the plan after a switch at a switch time).

        Args:
            t: (K,) times, s.
            q, qd: (K, n) simulated joint angles (rad) and velocities (rad/s).

        Returns:
            (plan, command, lo, hi): the plan's :class:`~.trajectory.TrajectorySample` at t,
            the (K, n) command before saturation, and the (K, n) bounds at (q, qd) in N*m
            (None, None without a torque constraint).
        """
        plan = self.trajectory.sample(t)
        command = self._law(plan.tau, plan.q, plan.qd, q, qd)
        if not self.limits:
            return plan, command, None, None
        return (plan, command, *torque_bounds(self.limits, q, qd))

    def _law(self, tau_plan, q_plan, qd_plan, q, qd) -> np.ndarray:
        """(K, n) command from the plan's tau, q, qd and the simulated q, qd, all (K, n)."""
        if self.mode is SimulationMode.OPEN_LOOP:
            return tau_plan
        accel = self.gains.kp * (q_plan - q) + self.gains.kd * (qd_plan - qd)  # rad/s^2
        return tau_plan + np.array(
            [self.robot.mass_matrix(qk) @ ak for qk, ak in zip(q, accel)])


def torque_saturation(
    t: np.ndarray, command: np.ndarray, lo: np.ndarray, hi: np.ndarray, clipped: bool = True
) -> TorqueSaturation:
    """How long and how far the command (K, n) went beyond the bounds lo, hi (K, n), N*m.

    Args:
        t: (K,) sample times, s (increasing).
        command: (K, n) torque before saturation, N*m.
        lo, hi: (K, n) bounds, N*m.
        clipped: whether the simulation clipped the command (recorded in the result).
    """
    excess = np.maximum(command - hi, lo - command).clip(min=0.0)  # N*m, 0 inside
    tolerance = SATURATION_RTOL * 0.5 * (hi - lo)
    saturated = np.any(excess > tolerance, axis=1).astype(float)
    time_s = float(np.sum(np.diff(t) * 0.5 * (saturated[1:] + saturated[:-1])))
    span = float(t[-1] - t[0])
    return TorqueSaturation(
        saturated_time_s=time_s,
        saturated_fraction=time_s / span if span > 0.0 else 0.0,
        max_excess_nm=tuple(float(x) for x in excess.max(axis=0)),
        clipped=clipped,
    )


class _OverBudget(Exception):
    """Raised inside the right-hand side when a run has used its evaluations."""

    def __init__(self, t_s: float) -> None:
        super().__init__(t_s)
        self.t_s = float(t_s)


def switch_times(trajectory: Trajectory) -> tuple[float, ...]:
    """Times strictly inside (0, t_f) where the planned torques may jump, s (sorted).

    The switches of the bang-bang control, and the joints between the profile's segments
    where the profile has them (a multiple-switching profile also changes curve there).
    """
    t_f = trajectory.duration_s
    times = {float(sw.t_s) for sw in trajectory.switches}
    times |= {float(seg.t_start) for seg in getattr(trajectory.profile, "segments", ())}
    # a boundary closer than this to another, or to an end, is the same instant
    tiny = 1e-12 * max(t_f, 1.0)
    out: list[float] = []
    for t in sorted(times):
        if tiny < t < t_f - tiny and (not out or t - out[-1] > tiny):
            out.append(t)
    return tuple(out)


def _output_times(t0: float, t1: float, rate_hz: float, last: bool) -> np.ndarray:
    """Uniform samples in [t0, t1) (t1 included for the last piece)."""
    grid = np.arange(np.ceil(t0 * rate_hz - 1e-9), np.floor(t1 * rate_hz + 1e-9) + 1) / rate_hz
    grid = grid[(grid >= t0) & (grid < t1)]
    grid = np.union1d(grid, [t0])
    return np.append(grid, t1) if last else grid


def simulate(
    trajectory: Trajectory,
    task_path,
    mode: SimulationMode | str = SimulationMode.OPEN_LOOP,
    options: SimulationOptions = SimulationOptions(),
) -> SimulationResult:
    """Simulate the arm driven by the plan's torques (open loop) or with feedback.

    Args:
        trajectory: the plan (robot, joint path and timing).
        task_path: r(s), the path the end effector should follow; None for a joint path (the
            tip is then measured against fk of the planned q).
        mode: "open_loop" or "feedback".
        options: integrator, tolerances, output rate, gains.

    Returns:
        The simulated motion and its errors against the plan.

    Raises:
        OptionError: the motion is longer than ``options.max_duration_s``, or the run needs more
            than ``options.max_evaluations`` right-hand-side evaluations.
        SolverError: the integrator fails in a piece (message names the piece and time).
    """
    mode = SimulationMode(mode)
    robot = trajectory.robot
    law = TorqueLaw(trajectory, mode, options.gains, options.saturate)
    t_f = trajectory.duration_s
    if t_f > options.max_duration_s:
        raise OptionError(
            f"the motion lasts {t_f:.1f} s; the simulation covers motions up to "
            f"{options.max_duration_s:g} s (SimulationOptions.max_duration_s; about 0.5 ms per "
            f"evaluation, thousands per second of motion): simulate a shorter or faster motion, "
            f"or do without the simulation", parameters=("max_duration_s",),
        )
    bounds = (0.0, *switch_times(trajectory), t_f)
    n = robot.nq
    q0 = np.array(trajectory.path.q_start, dtype=float)
    if len(options.initial_offset_rad):
        offset = np.broadcast_to(np.asarray(options.initial_offset_rad, dtype=float), (n,))
        q0 = q0 + offset
    qd0 = np.atleast_2d(trajectory.sample(np.array([0.0])).qd)[0]   # 0 for a start at rest
    y = np.concatenate((q0, qd0))
    t_parts, y_parts = [], []
    calls = 0  # right-hand-side evaluations so far, against options.max_evaluations
    pieces = len(bounds) - 1
    for k in range(pieces):
        t0, t1 = bounds[k], bounds[k + 1]
        last = k == pieces - 1
        # the plan on this piece's side of the switch: never past the left limit at t1
        t_cap = t1 if last else float(np.nextafter(t1, -np.inf))

        def rhs(t, x, t_cap=t_cap):
            nonlocal calls
            calls += 1
            if calls > options.max_evaluations:
                raise _OverBudget(t)
            q, qd = x[:n], x[n:]
            return np.concatenate((qd, robot.aba(q, qd, law.torque(t, q, qd, t_cap))))

        try:
            sol = solve_ivp(
                rhs,
                (t0, t1),
                y,
                method=options.method,
                rtol=options.rtol,
                atol=options.atol,
                dense_output=True,
            )
        except _OverBudget as stop:
            raise OptionError(
                f"the {mode.value} simulation needed more than {options.max_evaluations} "
                f"evaluations (SimulationOptions.max_evaluations) and was stopped at "
                f"t = {stop.t_s:.4f} s of {t_f:.4f} s; a lower feedback natural frequency "
                f"(FeedbackGains.natural_frequency_rad_s) or a shorter motion needs fewer",
                parameters=("natural_frequency_rad_s",),
            ) from None
        if sol.status != 0:
            raise SolverError(
                f"the simulation failed in piece {k + 1} of {pieces} (t = {t0:.6f} .. "
                f"{t1:.6f} s) near t = {sol.t[-1]:.6f} s: {sol.message}"
            )
        ts = _output_times(t0, t1, options.output_rate_hz, last)
        t_parts.append(ts)
        y_parts.append(sol.sol(ts).T)
        y = sol.y[:, -1]
    t = np.concatenate(t_parts)
    Y = np.vstack(y_parts)
    q, qd = Y[:, :n], Y[:, n:]
    plan, command, lo, hi = law.commands(t, q, qd)
    tau = np.clip(command, lo, hi) if law.saturate else command
    task = robot.fk_many(q)
    if task_path is None:  # a joint path: the tip is measured against the plan's own tip
        planned = robot.fk_many(plan.q)
        planned_end = planned[-1]
    else:
        planned = task_path.position(plan.s)
        planned_end = task_path.position(np.array([task_path.length]))[0]
    deviation = np.linalg.norm(task - planned, axis=1)
    return SimulationResult(
        mode=mode,
        t=t,
        q=q,
        qd=qd,
        tau=tau,
        tau_commanded=command,
        tau_plan=plan.tau,
        tau_min=lo,
        tau_max=hi,
        q_plan=plan.q,
        task_point_m=task,
        planned_point_m=planned,
        max_joint_error_rad=float(np.abs(q - plan.q).max()),
        max_path_deviation_m=float(deviation.max()),
        final_position_error_m=float(np.linalg.norm(task[-1] - planned_end)),
        final_speed_rad_s=float(np.abs(qd[-1]).max()),
        max_feedback_torque_nm=float(np.abs(command - plan.tau).max()),
        evaluations=calls,
        saturation=None if lo is None else torque_saturation(t, command, lo, hi, law.saturate),
        gains=options.gains if mode is SimulationMode.FEEDBACK else None,
    )


def simulate_solution(
    solution, options: SimulationOptions = SimulationOptions()
) -> SimulationReport:
    """Open-loop and feedback runs of a solved problem (:class:`~.pipeline.Solution`)."""
    trajectory, task_path = solution.trajectory, solution.parts.task_path
    runs = {
        mode: simulate(trajectory, task_path, mode, options)
        for mode in (SimulationMode.OPEN_LOOP, SimulationMode.FEEDBACK)
    }
    return SimulationReport(
        name=solution.parts.problem.name,
        duration_s=trajectory.duration_s,
        switch_times_s=switch_times(trajectory),
        method=options.method,
        open_loop=runs[SimulationMode.OPEN_LOOP],
        feedback=runs[SimulationMode.FEEDBACK],
        initial_offset_rad=tuple(float(x) for x in options.initial_offset_rad),
    )
