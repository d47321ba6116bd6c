r"""Verification by simulation (SPEC section 8; the source's Ch. 6).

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

Notation: t in s; q (K, n) rad, qd rad/s, tau N*m; task points (K, m) m.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from scipy.integrate import solve_ivp

from .errors import SolverError
from .trajectory import Trajectory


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
        initial_offset_rad: (n,) added to q0 at the start of the simulated motion, rad (empty:
            none). A perturbation shows what the feedback does: open loop the error persists
            and grows, with feedback it decays at the rate omega_n.
    """

    method: str = "DOP853"
    rtol: float = 1e-11
    atol: float = 1e-12
    output_rate_hz: float = 1000.0
    gains: FeedbackGains = field(default_factory=FeedbackGains)
    initial_offset_rad: tuple[float, ...] = ()


@dataclass(frozen=True)
class SimulationResult:
    """One simulated run against its plan.

    Attributes:
        mode: the torque law.
        t: (K,) sample times, s (uniform at the output rate, plus switch times and t_f).
        q, qd: (K, n) simulated joint angles (rad) and velocities (rad/s).
        tau: (K, n) torques applied to the simulated arm at ``t``, N*m (in open loop exactly the
            plan's; at a switch time the torque after the switch).
        q_plan: (K, n) planned joint angles, rad.
        task_point_m: (K, m) simulated end-effector position fk(q), m.
        planned_point_m: (K, m) planned task point r(s(t)), m.
        max_joint_error_rad: max over t and joints of |q - q_plan|, rad.
        max_path_deviation_m: max over t of |fk(q(t)) - r(s(t))|, m.
        final_position_error_m: |fk(q(t_f)) - r(s_f)|, m.
        final_speed_rad_s: max over joints of |qd(t_f)|, rad/s (the plan ends at rest).
        max_feedback_torque_nm: max over t and joints of |tau - tau_plan|, N*m (0 open loop).
        evaluations: number of right-hand-side evaluations of the integrator.
        gains: the feedback gains, or None in open loop.
    """

    mode: SimulationMode
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    q_plan: np.ndarray
    task_point_m: np.ndarray
    planned_point_m: np.ndarray
    max_joint_error_rad: float
    max_path_deviation_m: float
    final_position_error_m: float
    final_speed_rad_s: float
    max_feedback_torque_nm: float
    evaluations: int
    gains: Optional[FeedbackGains] = None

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
        initial_offset_rad: the perturbation of q0 both runs started from, rad (empty: none).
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
            "initial_offset_rad": list(self.initial_offset_rad),
            SimulationMode.OPEN_LOOP.value: self.open_loop.summary(),
            SimulationMode.FEEDBACK.value: self.feedback.summary(),
        }


class TorqueLaw:
    r"""The torque applied to the simulated arm at time t and state (q, qd), (n,) in N*m.

    Open loop it is the plan's torque, ``trajectory.sample(t).tau``; with feedback the
    computed-torque term M(q)(K_p e + K_d e') is added. Both the integrator and the recorded
    result call :meth:`torque`, so what the result reports is what drove the arm.

    Args:
        trajectory: the plan.
        mode: open loop or feedback.
        gains: feedback gains (ignored in open loop).
    """

    def __init__(self, trajectory: Trajectory, mode: SimulationMode, gains: FeedbackGains) -> None:
        self.trajectory = trajectory
        self.robot = trajectory.robot
        self.mode = SimulationMode(mode)
        self.gains = gains

    def torque(
        self, t: float, q: np.ndarray, qd: np.ndarray, t_cap: Optional[float] = None
    ) -> np.ndarray:
        """Torque (n,) in N*m at time t (s) for the simulated state q (rad), qd (rad/s).

        Args:
            t: time, s.
            q, qd: simulated joint angles and velocities, (n,).
            t_cap: the plan is sampled at min(t, t_cap): the integrator of a piece that ends at
                a switch passes the time just before it, so it never sees the next piece's torque.
        """
        plan = self.trajectory.sample(t if t_cap is None else min(t, t_cap))
        tau = plan.tau[0]
        if self.mode is SimulationMode.OPEN_LOOP:
            return tau
        e = plan.q[0] - q
        ed = plan.qd[0] - qd
        return tau + self.robot.mass_matrix(q) @ (self.gains.kp * e + self.gains.kd * ed)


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
        task_path: r(s), the path the end effector should follow.
        mode: "open_loop" or "feedback".
        options: integrator, tolerances, output rate, gains.

    Returns:
        The simulated motion and its errors against the plan.

    Raises:
        SolverError: the integrator fails in a piece (message names the piece and time).
    """
    mode = SimulationMode(mode)
    robot = trajectory.robot
    law = TorqueLaw(trajectory, mode, options.gains)
    t_f = trajectory.duration_s
    bounds = (0.0, *switch_times(trajectory), t_f)
    n = robot.nq
    q0 = np.array(trajectory.path.q_start, dtype=float)
    if len(options.initial_offset_rad):
        offset = np.broadcast_to(np.asarray(options.initial_offset_rad, dtype=float), (n,))
        q0 = q0 + offset
    y = np.concatenate((q0, np.zeros(n)))  # at rest
    t_parts, y_parts = [], []
    evaluations = 0
    pieces = len(bounds) - 1
    for k in range(pieces):
        t0, t1 = bounds[k], bounds[k + 1]
        last = k == pieces - 1
        # the plan on this piece's side of the switch: never past the left limit at t1
        t_cap = t1 if last else float(np.nextafter(t1, -np.inf))

        def rhs(t, x, t_cap=t_cap):
            q, qd = x[:n], x[n:]
            return np.concatenate((qd, robot.aba(q, qd, law.torque(t, q, qd, t_cap))))

        sol = solve_ivp(
            rhs,
            (t0, t1),
            y,
            method=options.method,
            rtol=options.rtol,
            atol=options.atol,
            dense_output=True,
        )
        if sol.status != 0:
            raise SolverError(
                f"the simulation failed in piece {k + 1} of {pieces} (t = {t0:.6f} .. "
                f"{t1:.6f} s) near t = {sol.t[-1]:.6f} s: {sol.message}"
            )
        evaluations += int(sol.nfev)
        ts = _output_times(t0, t1, options.output_rate_hz, last)
        t_parts.append(ts)
        y_parts.append(sol.sol(ts).T)
        y = sol.y[:, -1]
    t = np.concatenate(t_parts)
    Y = np.vstack(y_parts)
    q, qd = Y[:, :n], Y[:, n:]
    plan = trajectory.sample(t)
    tau = np.array([law.torque(tk, qk, qdk) for tk, qk, qdk in zip(t, q, qd)])
    task = robot.fk_many(q)
    planned = task_path.position(plan.s)
    deviation = np.linalg.norm(task - planned, axis=1)
    return SimulationResult(
        mode=mode,
        t=t,
        q=q,
        qd=qd,
        tau=tau,
        q_plan=plan.q,
        task_point_m=task,
        planned_point_m=planned,
        max_joint_error_rad=float(np.abs(q - plan.q).max()),
        max_path_deviation_m=float(deviation.max()),
        final_position_error_m=float(
            np.linalg.norm(task[-1] - task_path.position(np.array([task_path.length]))[0])
        ),
        final_speed_rad_s=float(np.abs(qd[-1]).max()),
        max_feedback_torque_nm=float(np.abs(tau - plan.tau).max()),
        evaluations=evaluations,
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
