"""The command line's parser: every command, its options and the function that runs it."""

from __future__ import annotations

import argparse

from .. import __version__
from ..constants import CONNECT_TIMEOUT_S, CONTROLLER_RATE_HZ, TASK_TIMEOUT_S
from ..problem import SOLVERS
from ..search.settings import SPACES
from .catalog import _cmd_examples, _cmd_inspect
from .compare import _cmd_compare
from .optimize import OPTIMIZE_OUTPUT_DIR, _cmd_optimize
from .replay import _cmd_replay
from .simulate import DEMO_OUTPUT_DIR, _cmd_demo, _cmd_plot, _cmd_simulate
from .solve import _cmd_solve, _cmd_stop


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="redundant-toc",
        description="Time-optimal motion of a redundant arm along a Cartesian path.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    # every command takes --quiet (no progress bars), before or after its own arguments
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true",
                        help="no progress bars (they are drawn on a terminal only anyway)")
    common.add_argument("--debug", action="store_true",
                        help="on an internal error (exit 4), print its traceback after the "
                             "one-line message; with optimize --scheduler, let Dask log")
    # every command that reads a problem file takes --package-dir (the URDF's package:// URIs)
    robot = argparse.ArgumentParser(add_help=False)
    robot.add_argument("--package-dir", action="append", metavar="DIR",
                       help="a folder holding the packages of the URDF's package:// URIs (or a "
                       "package itself), searched before [robot] package_dirs, ROS_PACKAGE_PATH "
                       "and AMENT_PREFIX_PATH; may be repeated")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", parents=[common],
        help="solve the reference example 1, check it against toppra, simulate it, write the "
        "figures and the HTML replay",
    )
    demo.add_argument("--out", metavar="DIR", default=DEMO_OUTPUT_DIR,
                      help="output folder for the figures and the replay "
                      f"(default ./{DEMO_OUTPUT_DIR})")
    demo.set_defaults(run=_cmd_demo)
    solve = sub.add_parser("solve", parents=[common, robot], help="solve a problem file")
    solve.add_argument("problem", help="problem file (TOML) or a shipped example name")
    solve.add_argument("--json", metavar="OUT.json", help="write the summary as JSON")
    solve.add_argument("--solver", choices=SOLVERS, help="override [solver] method")
    solve.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    solve.add_argument("--trajectory", metavar="OUT", help="write the trajectory sampled "
                       "uniformly in time: OUT.csv (columns t,s,sd,sdd,q1..,qd1..,qdd1..,tau1.., "
                       "SI units) or OUT.npz (one array per group, plus joint_names)")
    solve.add_argument("--rate", type=float, metavar="HZ",
                       help=f"samples per second of --trajectory (default {CONTROLLER_RATE_HZ:g}; "
                       "the last sample is at t_f)")
    solve.add_argument("--from-s", type=float, metavar="S",
                       help="re-time the rest of the path from this path position (with "
                       "--from-sd): the time-optimal motion from that state to the end")
    solve.add_argument("--from-sd", type=float, metavar="SD",
                       help="the path speed at --from-s (path units per second)")
    solve.set_defaults(run=_cmd_solve)
    stop = sub.add_parser("stop", parents=[common, robot], help="the fastest stop along the path from "
                          "the state of the planned motion at a time (a controlled stop that "
                          "keeps to the path)")
    stop.add_argument("problem", help="problem file (TOML) or a shipped example name")
    stop.add_argument("--at", type=float, required=True, metavar="T",
                      help="time on the planned motion at which the stop begins, s")
    stop.add_argument("--json", metavar="OUT.json", help="write the stop as JSON")
    stop.add_argument("--plot", metavar="OUT.png", help="write the braking curve in the phase "
                      "plane beside the planned profile (.png, .svg or .pdf)")
    stop.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    stop.set_defaults(run=_cmd_stop)
    comp = sub.add_parser("compare", parents=[common, robot],
                          help="time ours against toppra on the same joint path")
    comp.add_argument("problem", help="problem file (TOML) or a shipped example name")
    comp.add_argument("--json", metavar="OUT.json", help="write the comparison as JSON")
    comp.add_argument("--bobrow-grid", type=int, default=200, help="our grid size (default 200)")
    comp.add_argument("--toppra-grid", type=int, default=2000, help="toppra's grid (default 2000)")
    comp.add_argument("--repeats", type=int, default=5, help="repeats per solver (default 5)")
    comp.set_defaults(run=_cmd_compare)
    sim = sub.add_parser("simulate", parents=[common, robot],
                         help="drive a simulated arm with the planned torques (open loop and "
                         "with feedback, clipped at the torque limits) and "
                         "measure how it follows the plan; motions up to 120 s")
    sim.add_argument("problem", help="problem file (TOML) or a shipped example name")
    sim.add_argument("--json", metavar="OUT.json", help="write the measured numbers (errors, "
                     "torque saturation) as JSON")
    sim.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    sim.add_argument("--natural-frequency", type=float, default=30.0, metavar="RAD_S",
                     help="omega_n of the feedback, rad/s (default 30)")
    sim.add_argument("--damping", type=float, default=1.0, metavar="ZETA",
                     help="damping ratio of the feedback (default 1, critical)")
    sim.add_argument("--perturb", type=float, default=0.0, metavar="RAD",
                     help="start every joint this far from q0, rad (default 0)")
    sim.add_argument("--rtol", type=float, default=1e-11, metavar="R",
                     help="relative tolerance of the integration, in [1e-13, 1e-3] (default "
                     "1e-11; the absolute one is R/10 rad, rad/s); 1e-6 runs 4 to 8 times "
                     "faster, and errors below about R are then the integrator's")
    sim.set_defaults(run=_cmd_simulate)
    plot = sub.add_parser("plot", parents=[common, robot],
                          help="write the strobe, phase plane, joint, torque and rate figures "
                          "(PNG and SVG)")
    plot.add_argument("problem", help="problem file (TOML) or a shipped example name")
    plot.add_argument("--out", metavar="DIR", required=True, help="output folder")
    plot.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    plot.add_argument("--no-simulation", action="store_true",
                      help="skip the simulation and its tracking figure")
    plot.set_defaults(run=_cmd_plot)
    rep = sub.add_parser("replay", parents=[common, robot],
                         help="replay the motion in meshcat: a live viewer on 127.0.0.1 or a "
                         "standalone HTML file")
    rep.add_argument("problem", help="problem file (TOML) or a shipped example name")
    rep.add_argument("--serve", action="store_true", help="start a live viewer on 127.0.0.1")
    rep.add_argument("--html", metavar="FILE.html", help="write a standalone HTML replay")
    rep.add_argument("--port", type=int, help="HTTP port of the live viewer (default: from 7000)")
    rep.add_argument("--fps", type=float, default=60.0, help="frames per second (default 60)")
    rep.add_argument("--stop-after", type=float, metavar="SECONDS",
                     help="stop the live viewer after this long (default: at Ctrl-C)")
    rep.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    rep.add_argument("--foreign-assets", choices=("refuse", "primitive"), default="refuse",
                     help="a visual mesh or texture outside the model's own folder or package: "
                     "refuse the replay (default) or draw that link's primitive geometry instead")
    rep.set_defaults(run=_cmd_replay)
    opt = sub.add_parser("optimize", parents=[common, robot], help="search the redundancy resolution "
                         "for the shortest time-optimal motion")
    opt.add_argument("problem", help="problem file (TOML) or a shipped example name")
    opt.add_argument("--space", choices=SPACES,
                     help="override search.space (default: the file's, else null_space)")
    opt.add_argument("--budget", type=int, metavar="N", help="candidates to evaluate at most "
                     "(override search.budget, default 200)")
    opt.add_argument("--seed", type=int, help="the optimizer's seed (override search.seed)")
    where = opt.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="K", help="evaluate on K local processes "
                       "(default 1: in this process)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="evaluate on a Dask cluster through its scheduler (Dask's own "
                       "log lines are kept off standard error unless --debug)")
    opt.add_argument("--connect-timeout", type=float, metavar="S",
                     help=f"with --scheduler: seconds to connect, get Dask's handshake and find "
                     f"a worker, and how long the cluster may have no worker during the search "
                     f"(default {CONNECT_TIMEOUT_S:g})")
    opt.add_argument("--task-timeout", type=float, metavar="S",
                     help="with --scheduler: stop the search (exit 3) when no candidate has "
                     f"finished for S seconds (default {TASK_TIMEOUT_S:g}; a candidate of the "
                     "shipped examples takes under a second, a worker's first one also its "
                     "imports)")
    opt.add_argument("--json", metavar="OUT.json", help="write the search and its winner as JSON")
    opt.add_argument("--out", metavar="DIR", default=OPTIMIZE_OUTPUT_DIR,
                     help="folder of the winner's problem file and the evaluations table "
                     f"(default ./{OPTIMIZE_OUTPUT_DIR})")
    opt.add_argument("--trajectory", metavar="OUT", help="write the winner's trajectory "
                     "(.csv or .npz) at 1 kHz")
    opt.set_defaults(run=_cmd_optimize)

    examples = sub.add_parser("examples", parents=[common], help="list the shipped example problem files")
    examples.set_defaults(run=_cmd_examples)
    insp = sub.add_parser("inspect", parents=[common], help="print an arm's joints, links, "
                          "reach, fk(q) and sigma_min(J), and a problem's path ends and whether "
                          "they are in reach")
    insp.add_argument("target", metavar="ROBOT_OR_PROBLEM", help="shipped model name, URDF "
                      "path, shipped example name or problem file (a name that is both: the "
                      "example)")
    insp.add_argument("--q", nargs="+", metavar="RAD", help="joint angles in rad, one per joint, "
                      "space- or comma-separated (default: the problem's initial angles, or the "
                      "zero configuration)")
    insp.add_argument("--json", metavar="OUT.json", help="write the figures as JSON")
    insp.set_defaults(run=_cmd_inspect)
    return parser
