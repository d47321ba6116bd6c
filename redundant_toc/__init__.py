"""redundant_toc: time-optimal motion of kinematically redundant arms along Cartesian paths.

The package's stages, in the order data flows (one subpackage or module each):

- ``model``: the arm from its URDF (Pinocchio; any serial chain, a shipped model, a file or a robot
  of example-robot-data, with joints locked): kinematics of a position or pose task, RNEA, joint
  ranges and limits;
- ``paths``: task paths r(s) (lines, arcs, Cartesian waypoints with circular blends, in the plane
  or in space; pose paths with an orientation) and joint paths q(s) (the :class:`JointPath`
  contract, waypoint splines, any callable);
- ``redundancy``: task path -> joint path (pseudoinverse, null-space obstacle avoidance, the
  inverse-kinematic function, a self-motion prescribed by a B-spline); ``obstacles``: obstacle
  circles and clearance;
- ``dynamics``: the path coefficients a(s), b(s), c(s) on a grid;
- ``constraints``: torque, joint-velocity, -acceleration and -jerk and torque-rate limits (also
  from a MoveIt-style joint-limits file), and the base class of a user's own, each turning the
  path into rows of the first, second or third order;
- ``timing``: the phase plane, switch points, Bobrow's solver and its integrators, the
  third-order solver (sequential linear programming) and the toppra boundary; ``solver`` and
  ``jerk_limited``: solve and check (:func:`time_optimal`);
- ``retiming``: the rest of a motion re-timed from the state the arm is in, and the fastest stop
  along the path;
- ``trajectory``, ``stream`` (the motion as a controller receives it at its period, and what it
  sees by differencing), ``simulation``, ``viz`` (plots, meshcat replay), ``io`` (problem files,
  outputs: CSV, NPZ, ROS JointTrajectory YAML), ``pipeline`` and ``cli`` at the edge.

The names below are the public API; they are imported on first use, so ``import redundant_toc``
stays cheap and the optional parts (matplotlib, meshcat) are never imported by the solver.
"""

from __future__ import annotations

import importlib

from ._version import __version__

_EXPORTS = {
    # robot and paths
    "RobotModel": "model.robot",
    "TaskPath": "paths.task",
    "LinePath": "paths.task",
    "ArcPath": "paths.task",
    "BlendedWaypointPath": "paths.spatial",
    "PosePath": "paths.spatial",
    "JointPath": "paths.joint",
    "WaypointJointPath": "paths.joint",
    "CallableJointPath": "paths.joint",
    # redundancy resolution
    "resolve": "redundancy.resolve",
    "resolve_null_space_spline": "redundancy.null_space_spline",
    "NullSpaceSpline": "redundancy.null_space_spline",
    "ResolutionOptions": "redundancy.base",
    "Obstacle": "obstacles.obstacle",
    # constraints
    "Constraint": "constraints.base",
    "ConstraintRows": "constraints.base",
    "VelocityRows": "constraints.base",
    "TorqueLimits": "constraints.torque",
    "ConstantTorqueLimits": "constraints.torque",
    "VelocityDependentTorqueLimits": "constraints.torque",
    "CallableTorqueLimits": "constraints.torque",
    "JointVelocityLimits": "constraints.joint_limits",
    "JointAccelerationLimits": "constraints.joint_limits",
    "JointJerkLimits": "constraints.third_order",
    "TorqueRateLimits": "constraints.third_order",
    "ThirdOrderRows": "constraints.base",
    "load_joint_limits": "constraints.limit_set",
    # the time-optimal solve and its result
    "time_optimal": "solver",
    "TimeOptimalResult": "solver",
    "BobrowOptions": "timing.result",
    "ThirdOrderOptions": "timing.third_order",
    "JerkProfile": "timing.third_order",
    "Switch": "timing.result",
    "SwitchKind": "timing.result",
    "Trajectory": "trajectory",
    "TrajectorySample": "trajectory",
    "write_trajectory": "io.trajectory_file",
    "read_trajectory": "io.trajectory_file",
    "controller_check": "stream",
    "ControllerCheck": "stream",
    # re-timing from a state, and the fastest stop along the path
    "retime": "retiming",
    "stop_along_path": "retiming",
    "state_at": "retiming",
    "State": "retiming",
    "StopResult": "retiming",
    "TailJointPath": "paths.joint",
    # problem files, end to end
    "load_problem": "io.problem",
    "solve": "pipeline",
    # the time-optimal redundancy search
    "optimize": "search.optimize",
    "verify_winner": "search.report",
    "SearchSettings": "search.settings",
    "make_executor": "search.executors",
    # errors
    "RedundantTocError": "errors",
    "ConstraintError": "errors",
    "PathGeometryError": "errors",
    "InfeasibleError": "errors",
    "SolverError": "errors",
    "LimitsExceededError": "errors",
    "BoundarySpeedError": "errors",
    "OptionError": "errors",
    "ClusterError": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'redundant_toc' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
