"""Third-order limits on the Panda and the reference arm: feasibility as a 1 kHz controller sees
it, durations against the second-order bound and against toppra, solve times.

For every shipped Panda example (panda_waypoints with curvature-continuous blends: its circular
ones cannot be passed at speed under a jerk limit), under

- ``franka``: libfranka's documented limits (models/limits/franka_panda.yaml: position,
  velocity, acceleration, jerk, torque, torque rate);
- ``franka jerk``: the same without the torque-rate limit (the jerk target);
- ``moveit``: a MoveIt-style file (models/limits/panda_moveit.yaml: a quarter of libfranka's
  accelerations, jerk 300 rad/s^3; URDF torques);

the third-order solution's duration, the second-order optimum under the same velocity,
acceleration and torque limits (the bound) and their ratio, and the largest ratio of every
limit as the controller sees the 1 kHz stream (finite differences of the streamed positions,
RNEA torques and their differences). Beside it: toppra on the same joint path under MoveIt's
accelerations (what a MoveIt user gets today), and the bang-bang second-order motion's jerk and
torque-rate ratios against libfranka's limits (what the package gave before). Then the solve
time of panda_line under the libfranka file (the whole ``time_optimal`` call: second-order
bound, path dynamics, SLP, checks; median of ``--repeats`` in this process) and its scaling
with the grid (figure), and the reference arm's example 1 with a torque-rate limit (figure of
the torques beside the bang-bang ones).

    python scripts/third_order_results.py [--repeats 5] [--grids 100 300 1000 3000 10000]
        [--out docs/figures]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import redundant_toc as rt
from redundant_toc.errors import RedundantTocError
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve
from redundant_toc.resources import models_dir
from redundant_toc.stream import controller_check

EXAMPLES = ["panda_line", "panda_arc", "panda_waypoints", "panda_pose", "panda_joint_waypoints",
            "panda_obstacle"]
FRANKA = models_dir() / "limits" / "franka_panda.yaml"
MOVEIT = models_dir() / "limits" / "panda_moveit.yaml"
#: libfranka's limits, for the bang-bang motion's ratios
FRANKA_ACC = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
FRANKA_JERK = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
FRANKA_RATE = np.full(7, 1000.0)
KINDS = ("joint_velocity", "joint_acceleration", "joint_jerk", "torque", "torque_rate")
SHORT = {"joint_velocity": "vel", "joint_acceleration": "acc", "joint_jerk": "jerk",
         "torque": "tau", "torque_rate": "rate"}


def variant(name: str, limits: Path, torque_rate: bool = True):
    """The shipped example under a limits file (clothoid blends for a waypoints path)."""
    problem = load_problem(name)
    path = problem.path
    if path.kind == "waypoints":
        path = replace(path, blend="clothoid")
    problem = replace(problem, joint_limits=limits, path=path)
    parts = build(problem)
    if not torque_rate:
        parts = replace(parts, constraints=tuple(c for c in parts.constraints
                                                 if not isinstance(c, rt.TorqueRateLimits)))
    return problem, parts


def ratios_cell(ratios: dict) -> str:
    return ", ".join(f"{SHORT[k]} {ratios[k]:.4f}" for k in KINDS if k in ratios)


def feasibility_table(names, grid_points: int) -> None:
    print("| example | limits | t_f (s) | second-order bound (s) | t_f / bound | "
          "max ratios at 1 kHz, as the controller sees them |")
    print("|---|---|---:|---:|---:|---|")
    for name in names:
        for label, limits, rate in (("franka", FRANKA, True), ("franka jerk", FRANKA, False),
                                    ("moveit", MOVEIT, True)):
            try:
                problem, parts = variant(name, limits, rate)
                sol = solve(problem, grid_points=grid_points, parts=parts)
            except RedundantTocError as exc:   # a refusal is a result too
                print(f"| {name} | {label} | refused: {type(exc).__name__}: {str(exc)[:160]}"
                      f"... | | | |", flush=True)
                continue
            r = sol.report
            cc = sol.result.controller
            bound = r.second_order_bound_s
            print(f"| {name} | {label} | {r.duration_s:.6f} | {bound:.6f} | "
                  f"{r.duration_s / bound:.4f} | {ratios_cell(cc.ratios)} |", flush=True)


def peer_table(names, grid_points: int, toppra_grid: int) -> None:
    print("\n| example | bang-bang t_f (s) | its acc / jerk / torque-rate ratio (libfranka) | "
          "ours, franka (s) | toppra, MoveIt accelerations (s) | ours / toppra |")
    print("|---|---:|---|---:|---:|---:|")
    for name in names:
        try:
            peer_row(name, grid_points, toppra_grid)
        except RedundantTocError as exc:
            print(f"| {name} | refused under third-order limits ({type(exc).__name__}) | | | | |",
                  flush=True)


def peer_row(name: str, grid_points: int, toppra_grid: int) -> None:
    """One row of the table of :func:`peer_table`."""
    plain = load_problem(name)
    if plain.path.kind == "waypoints":
        plain = replace(plain, path=replace(plain.path, blend="clothoid"))
    base = solve(plain, grid_points=grid_points)
    probe = [rt.JointAccelerationLimits(FRANKA_ACC), rt.JointJerkLimits(FRANKA_JERK),
             rt.TorqueRateLimits(FRANKA_RATE)]
    seen = controller_check(base.trajectory, 1000.0, probe).ratios
    problem, parts = variant(name, FRANKA)
    ours = solve(problem, grid_points=grid_points, parts=parts).report.duration_s
    _, moveit = variant(name, MOVEIT)
    second = [c for c in moveit.constraints if c.order < 3]
    peer = rt.time_optimal(moveit.robot, moveit.joint_path, second, grid_points=toppra_grid,
                           solver="toppra").duration_s
    print(f"| {name} | {base.report.duration_s:.6f} | "
          f"{seen['joint_acceleration']:.1f} / {seen['joint_jerk']:.1f} / "
          f"{seen['torque_rate']:.0f} | {ours:.6f} | {peer:.6f} | {ours / peer:.3f} |",
          flush=True)


def machine_speed(repeats: int = 5) -> float:
    """Median wall time of ``python -c "import numpy, pinocchio"`` in a new process, s: what the
    solve times of this machine are to be read against."""
    import subprocess
    import sys

    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, pinocchio"], check=True)
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def solve_times(grids, repeats: int, out: Path | None) -> None:
    problem, parts = variant("panda_line", FRANKA)
    cons = parts.constraints
    print(f"\nthis machine: python -c \"import numpy, pinocchio\" takes {machine_speed():.2f} s "
          f"(median of 5)")
    print("\n| grid points | nodes | t_f (s) | t_f / bound | solve (ms, median) | LP solves |")
    print("|---:|---:|---:|---:|---:|---:|")
    rows = []
    for n in grids:
        times, result = [], None
        for _ in range(repeats + 1):   # the first run warms caches up, and is dropped
            t0 = time.perf_counter()
            result = rt.time_optimal(parts.robot, parts.joint_path, cons, grid_points=n)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times[1:])
        rows.append((n, med))
        prof = result.profile
        print(f"| {n} | {prof.grid_points} | {result.duration_s:.6f} | "
              f"{result.duration_s / result.lower_bound_s:.5f} | {1e3 * med:.0f} | "
              f"{prof.lp_solves} |", flush=True)
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        g, t = zip(*rows)
        ax.loglog(g, t, "o-", label="third-order solve (libfranka limits)")
        ax.loglog(g, [t[0] * n / g[0] for n in g], ":", color="gray", label="linear in the grid")
        ax.set_xlabel("grid points")
        ax.set_ylabel("wall time of time_optimal (s)")
        ax.set_title("panda_line, third-order solve, one process (median)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "third_order_scaling.png", dpi=120)
        plt.close(fig)


def reference_arm(out: Path | None) -> None:
    bang = solve(load_problem("example1"))
    ramp = solve(load_problem("example1_torque_rate"))
    cc = ramp.result.controller
    print(f"\nexample 1: bang-bang {bang.report.duration_s:.6f} s; with |d tau/dt| <= 500 N*m/s "
          f"{ramp.report.duration_s:.6f} s ({ramp.report.duration_s / bang.report.duration_s:.4f}"
          f" x; second-order bound {ramp.report.second_order_bound_s:.6f} s); at 1 kHz: "
          f"{ratios_cell(cc.ratios)}")
    if out is None:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, sol, title in ((axes[0], bang, "bang-bang (second order)"),
                           (axes[1], ramp, "torque rate <= 500 N*m/s (third order)")):
        s = sol.trajectory.resample(2000.0)
        for j in range(s.tau.shape[1]):
            line, = ax.plot(s.t, s.tau[:, j], label=f"joint {j + 1}")
            ax.plot(s.t, s.tau_min[:, j], ":", color=line.get_color(), lw=0.8)
            ax.plot(s.t, s.tau_max[:, j], ":", color=line.get_color(), lw=0.8)
        ax.set_title(f"example 1, {title}: {sol.report.duration_s:.4f} s")
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("tau (N*m); dotted: k qd -/+ T")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / "example1_torque_rate.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--grid-points", type=int, default=1000)
    parser.add_argument("--toppra-grid", type=int, default=4000)
    parser.add_argument("--grids", type=int, nargs="+", default=[100, 300, 1000, 3000, 10000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for the figures (none by default)")
    parser.add_argument("--skip", nargs="*", default=[],
                        choices=["feasibility", "peers", "times", "reference"])
    args = parser.parse_args(argv)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    if "feasibility" not in args.skip:
        feasibility_table(args.examples, args.grid_points)
    if "peers" not in args.skip:
        peer_table(args.examples, args.grid_points, args.toppra_grid)
    if "times" not in args.skip:
        solve_times(args.grids, args.repeats, args.out)
    if "reference" not in args.skip:
        reference_arm(args.out)


if __name__ == "__main__":
    main()
