"""Hypothesis strategies that fuzz the problem-file loader and the whole pipeline, and the
classification of how a case ends: *solved* (a finite report, a positive duration, a torque and
velocity ratio within 1.001 for bobrow, a path error below 1e-6 m), *refused* (a
``RedundantTocError`` with a one-line message) or *failed* (anything else, or a run past the
bound).

The kinds of cases: ``perturbed`` (a shipped example with one to three mutations: a key dropped,
NaN, inf, negative, zero, huge or tiny numbers, booleans, strings, dates, wrong lengths, tables for
scalars, typos of keys, scaled values), ``valid_odd`` (a problem drawn from scratch within the
schema; most reach the solver), ``toml_text`` (an example's TOML text with a line deleted,
duplicated or garbled, read from a file) and ``hostile_urdf`` (the reference arm's URDF with
hostile values, mesh paths and names). Every case goes through ``problem_from_dict`` (or
``load_problem``) and ``pipeline.solve`` on a 50-200 point grid (a valid grid above 2000 is clamped
to 2000, a search budget above 16 to 8: large valid sizes are slow by request, not hangs).

The package's tests run these strategies derandomized; ``scripts/fuzz.py`` runs them longer and
reports the counts. Needs hypothesis (the ``test`` extra).
"""

from __future__ import annotations

import copy
import math
import signal
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from datetime import date, datetime
from datetime import time as clock
from functools import lru_cache
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

try:
    from hypothesis import strategies as st
except ImportError as exc:  # pragma: no cover
    raise ImportError("redundant_toc.testing.fuzz needs hypothesis: pip install hypothesis "
                      "(or pip install -e '.[test]')") from exc

import numpy as np

from ..errors import RedundantTocError
from ..io.problem import load_problem, problem_from_dict
from ..pipeline import solve
from ..resources import examples_dir, models_dir

#: a case must end within this, s of CPU time (tests assert it; a case still running after HANG_S
#: s of CPU time is stopped). CPU time, not wall time: a loaded machine slows every case alike,
#: and the bound is about runaway cases (a crawl, a loop), not speed: the slowest legitimate case
#: (a null-space resolution around two obstacles refined to 10 432 grid points against a torque
#: limit of 1.0000001 N*m) takes 29-34 s
BOUND_S = 60.0
HANG_S = 90

GRID = (50, 200)
MAX_FUZZ_GRID = 2000
MAX_FUZZ_BUDGET = 16

EXAMPLES = {p.stem: p.read_text(encoding="utf-8") for p in sorted(examples_dir().glob("*.toml"))}
BASES = {name: tomllib.loads(text) for name, text in EXAMPLES.items()}

#: every key of the problem-file schema (docs/problem-files.md and docs/obstacles.md)
KEY_PATHS = [
    ("name",), ("description",),
    ("robot",), ("robot", "urdf"), ("robot", "tip_frame"), ("robot", "task_axes"),
    ("robot", "task"), ("robot", "locked_joints"), ("robot", "link_radii"),
    ("path",), ("path", "kind"), ("path", "start"), ("path", "direction"), ("path", "length"),
    ("path", "center"), ("path", "angle"), ("path", "axis"), ("path", "points"),
    ("path", "blend_radius"), ("path", "orientation"), ("path", "rotation"),
    ("initial",), ("initial", "joint_angles"),
    ("torque_limits",), ("torque_limits", "kind"), ("torque_limits", "limits"),
    ("torque_limits", "coefficient"),
    ("velocity_limits",), ("velocity_limits", "limits"),
    ("path", "waypoints"), ("path", "parameter"),
    ("solver",), ("solver", "method"), ("solver", "grid_points"),
    ("redundancy",), ("redundancy", "method"), ("redundancy", "singularity_threshold"),
    ("redundancy", "correction_gain"), ("redundancy", "acceleration"),
    ("redundancy", "null_space_gain"), ("redundancy", "conditioning_threshold"),
    ("redundancy", "search_budget"), ("redundancy", "objectives"),
    ("obstacles",), ("obstacles", 0), ("obstacles", 0, "center"), ("obstacles", 0, "radius"),
    ("obstacles", 0, "weights"), ("obstacles", 0, "powers"), ("obstacles", 0, "beta"),
]

NAMES_IN_USE = sorted({str(k) for path in KEY_PATHS for k in path if isinstance(k, str)})
CHOICES = ["line", "arc", "waypoints", "position", "pose", "fixed", "slerp", "joint_range",
           "clearance", "collision", "constant", "velocity_dependent", "bobrow", "toppra",
           "pseudoinverse", "inverse_function", "null_space", "consistent", "minimum_norm", "xy",
           "xyz", "tip",
           "three_link_planar"]

# ----------------------------------------------------------------------------- value strategies
ODD_FLOATS = st.sampled_from([
    math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -1e-3, 1e-300, 5e-324, 1e-9, 1e-7, 1e9,
    1.0000001e9, 1e10, -1e10, 1e300, 1.7e308, 2.0 * math.pi + 1e-9, 3.5,
])
ODD_INTS = st.sampled_from([0, -1, 1, 9, 10, 11, 199_999, 200_000, 200_001, 2**31, 2**63 - 1,
                            -(2**63), 10**400])
NUMBERS = ODD_FLOATS | ODD_INTS | st.floats(allow_nan=True, allow_infinity=True) | st.integers()
STRINGS = st.sampled_from(["", " ", "nan", "inf", "line ", "Line", "arcs", "bobrow2", "xy ",
                           "xx", "xw", "../nope.urdf", "three_link_planar.urdf", "/dev/null",
                           "tipp", "∞", "\x00", "a" * 300]) | st.text(max_size=12)
DATES = st.sampled_from([date(1979, 5, 27), datetime(1979, 5, 27, 7, 32), clock(7, 32)])
SCALARS = NUMBERS | STRINGS | st.booleans() | DATES
ODD_VALUES = (
    SCALARS
    | st.lists(NUMBERS, max_size=5)
    | st.lists(SCALARS, min_size=1, max_size=4)
    | st.lists(st.lists(NUMBERS, max_size=3), min_size=1, max_size=2)
    | st.dictionaries(st.sampled_from(NAMES_IN_USE + ["x", ""]), NUMBERS | STRINGS, max_size=3)
    | st.builds(list) | st.builds(dict)  # fresh each draw: _tame fills a drawn table in place
    | st.lists(st.dictionaries(st.sampled_from(["center", "radius", "x"]), NUMBERS, max_size=2),
               max_size=2)
)


def _get(data, path):
    node = data
    for key in path:
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                return None
        elif not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


def _parent(data, path):
    node = _get(data, path[:-1]) if len(path) > 1 else data
    return node if isinstance(node, (dict, list)) else None


def _times(value, factor: float) -> float:
    try:
        return value * factor
    except OverflowError:  # an integer beyond the float range (copysign would overflow too)
        return (math.inf if value > 0 else -math.inf) * factor


def _typo(name: str, k: int) -> str:
    if len(name) < 2:
        return name + "x"
    k %= len(name) - 1
    options = [name[:k] + name[k + 1] + name[k] + name[k + 2:],  # swapped letters
               name[:k] + name[k + 1:],                           # a letter dropped
               name + "s", name.upper(), name.replace("_", "-"), name.replace("_", "")]
    return options[k % len(options)]


@st.composite
def mutation(draw, data):
    """Apply one mutation to ``data`` in place; return a short description."""
    present = [p for p in KEY_PATHS if _get(data, p) is not None]
    op = draw(st.sampled_from(["drop", "odd", "odd", "scale", "length", "unknown", "scalar",
                               "nudge"]))
    path = draw(st.sampled_from(present or KEY_PATHS))
    parent = _parent(data, path)
    if parent is None:
        return "noop"
    key = path[-1]
    value = _get(data, path)
    if op == "drop" and value is not None:
        del parent[key]
        return f"drop {path}"
    if op == "scale" and isinstance(value, (int, float, list)) and not isinstance(value, bool):
        factor = draw(st.sampled_from([-1.0, 0.0, 1e-6, 1e-3, 0.5, 0.999, 1.001, 2.0, 10.0, 1e3,
                                       1e6]))
        if isinstance(value, list):
            i = draw(st.integers(0, max(len(value) - 1, 0)))
            if value and isinstance(value[i], (int, float)) and not isinstance(value[i], bool):
                value[i] = _times(value[i], factor)
        else:
            parent[key] = _times(value, factor)
        return f"scale {path} by {factor}"
    if op == "nudge" and isinstance(value, (int, float)) and not isinstance(value, bool):
        parent[key] = _times(value, 1.0) + draw(st.floats(-1.0, 1.0))
        return f"nudge {path}"
    if op == "length" and isinstance(value, list):
        if value and draw(st.booleans()):
            value.pop(draw(st.integers(0, len(value) - 1)))
        else:
            value.append(draw(st.floats(-2.0, 2.0) | NUMBERS))
        return f"length {path}"
    if op == "unknown" and isinstance(parent, dict):
        name = _typo(str(key), draw(st.integers(0, 50))) if isinstance(key, str) else "extra"
        parent[name] = draw(ODD_VALUES) if draw(st.booleans()) else value
        return f"unknown key {name!r} beside {path}"
    if op == "scalar" and isinstance(value, (dict, list)):
        parent[key] = draw(SCALARS)
        return f"scalar for {path}"
    if isinstance(key, str) and isinstance(parent, dict) and draw(st.integers(0, 4)) == 0:
        parent[key] = draw(st.sampled_from(CHOICES))
        return f"choice for {path}"
    parent[key] = draw(ODD_VALUES)
    return f"odd value for {path}"


def _tame(data) -> None:
    """Small grid and search budget unless the mutation made them invalid (see the docstring)."""
    solver = data.get("solver")
    if isinstance(solver, dict):
        grid = solver.get("grid_points")
        if grid is None or (type(grid) is int and 10 <= grid <= 200_000):
            solver["grid_points"] = min(grid, MAX_FUZZ_GRID) if grid is not None else 100
    elif "solver" not in data:
        data["solver"] = {"grid_points": 100}
    red = data.get("redundancy")
    if isinstance(red, dict):
        budget = red.get("search_budget")
        if type(budget) is int and MAX_FUZZ_BUDGET < budget <= 10_000:
            red["search_budget"] = 8
        elif budget is None and isinstance(data.get("obstacles"), list) and data["obstacles"]:
            red["search_budget"] = 8


@st.composite
def perturbed(draw):
    """A shipped example with one to three mutations."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    data.setdefault("solver", {})["grid_points"] = draw(st.integers(*GRID))
    steps = [draw(mutation(data)) for _ in range(draw(st.integers(1, 3)))]
    _tame(data)
    return Case("perturbed", f"{name}: " + "; ".join(steps), data=data)


@lru_cache(maxsize=1)
def _robot():
    from redundant_toc.model.robot import RobotModel

    return RobotModel("three_link_planar")


def _log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0**x)


@st.composite
def valid_odd(draw):
    """A problem within the schema, often odd (tiny paths, weak or odd limits, obstacles)."""
    robot = _robot()
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    q0 = [draw(st.floats(0.97 * lo, 0.97 * hi)) for lo, hi in zip(lower, upper)]
    tip = robot.fk(np.array(q0))
    phi = draw(st.floats(-math.pi, math.pi))
    path: dict = {}
    if draw(st.integers(0, 3)) == 0:
        radius = draw(_log_uniform(2e-3, 1.0))
        center = (tip + radius * np.array([math.cos(phi), math.sin(phi)])).tolist()
        angle = draw(st.floats(-2.0 * math.pi, 2.0 * math.pi).filter(lambda a: abs(a) > 1e-3))
        path = {"kind": "arc", "center": center, "angle": angle}
    else:
        path = {"kind": "line", "direction": [math.cos(phi), math.sin(phi)],
                "length": draw(_log_uniform(1e-6, 1.2))}
    if draw(st.integers(0, 3)) == 0:
        offset = draw(st.floats(0.0, 8e-3))
        path["start"] = (tip + offset * np.array([1.0, 0.0])).tolist()
    limits_kind = draw(st.sampled_from(["constant", "velocity_dependent"]))
    T = [draw(_log_uniform(1e-3, 1e4)) for _ in range(3)]
    limits: dict = {"kind": limits_kind, "limits": T}
    if limits_kind == "velocity_dependent" and draw(st.booleans()):
        limits["coefficient"] = (draw(st.floats(-10.0, 10.0)) if draw(st.booleans())
                                 else [draw(st.floats(-5.0, 5.0)) for _ in range(3)])
    solver = "toppra" if limits_kind == "constant" and draw(st.integers(0, 4)) == 0 else "bobrow"
    data = {
        "name": draw(st.sampled_from(["odd", "ünïcode", "a b", "x" * 40])),
        "path": path,
        "initial": {"joint_angles": q0},
        "torque_limits": limits,
        "solver": {"method": solver, "grid_points": draw(st.integers(*GRID))},
    }
    redundancy: dict = {}
    if draw(st.integers(0, 3)) == 0:
        redundancy["singularity_threshold"] = draw(_log_uniform(1e-4, 0.2))
    if draw(st.integers(0, 3)) == 0:
        redundancy["correction_gain"] = draw(_log_uniform(1e-2, 1e3))
    if draw(st.integers(0, 5)) == 0:
        redundancy["acceleration"] = "minimum_norm"
    if draw(st.integers(0, 3)) == 0:
        method = draw(st.sampled_from(["pseudoinverse", "inverse_function", "null_space"]))
        obstacles = []
        for _ in range(draw(st.integers(1, 2))):
            obs = {"center": [draw(st.floats(-1.3, 1.3)), draw(st.floats(-1.3, 1.3))],
                   "radius": draw(st.sampled_from([0.0, 0.01, 0.05, 0.2]))}
            if method == "inverse_function" and draw(st.booleans()):
                obs["weights"] = [draw(st.floats(-1.0, 1.0)) for _ in range(3)]
                obs["powers"] = [draw(st.sampled_from([0.25, 0.5, 1.0, 2.0, 3.0, -1.0]))
                                 for _ in range(3)]
                obs["beta"] = [draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0))]
            obstacles.append(obs)
        data["obstacles"] = obstacles
        redundancy["method"] = method
        if method != "pseudoinverse" and redundancy.get("acceleration") == "minimum_norm":
            del redundancy["acceleration"]
        if method == "null_space" and draw(st.booleans()):
            redundancy["null_space_gain"] = draw(_log_uniform(0.1, 100.0))
        if method == "inverse_function":
            redundancy["search_budget"] = 8
            if draw(st.booleans()):
                redundancy["conditioning_threshold"] = draw(st.floats(1e-3, 0.5))
    if redundancy:
        data["redundancy"] = redundancy
    return Case("valid_odd", f"{path['kind']} from q0 = {np.round(q0, 3).tolist()}", data=data)


GARBAGE = st.sampled_from(["= 1", "[", "]]", "x = ", "length = nan", "length = inf",
                           "length = -inf", "grid_points = 1e3", "kind = 'line", "\"", "[[path]]",
                           "[path]", "joint_angles = [1, 2, 3", "limits = [nan, nan, nan]",
                           "center = {x = 1}", "angle = 0x10", "solver = 3", "é = 1",
                           "limits = [1e400]", "grid_points = 99999999999999999999"])


@st.composite
def toml_text(draw):
    """An example's TOML text with a line deleted, duplicated, garbled or added."""
    name = draw(st.sampled_from(sorted(EXAMPLES)))
    lines = EXAMPLES[name].splitlines()
    steps = []
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["delete", "duplicate", "garble", "insert", "truncate"]))
        if op == "delete":
            del lines[k]
        elif op == "duplicate":
            lines.insert(k, lines[k])
        elif op == "garble":
            lines[k] = lines[k].replace("=", draw(st.sampled_from(["==", ":", "= =", "=\"", "="
                                                                   " nan #"])), 1)
        elif op == "insert":
            lines.insert(k, draw(GARBAGE | st.text(max_size=20)))
        else:
            lines[k] = lines[k][: draw(st.integers(0, len(lines[k])))]
        steps.append(f"{op} line {k + 1}")
    text = "\n".join(lines) + "\n"
    text = text.replace("grid_points = 1000", f"grid_points = {draw(st.integers(*GRID))}")
    text = text.replace("search_budget = 80", "search_budget = 8")
    return Case("toml_text", f"{name}: " + "; ".join(steps), text=text)


#: the reference arm's URDF, the base of the hostile URDFs
URDF_TEXT = (models_dir() / "three_link_planar.urdf").read_text(encoding="utf-8")
HOSTILE_VALUES = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e300", "-1e-300", "abc", "",
                                  "1e-30", "12345678901234567890123"])
HOSTILE_MESHES = st.sampled_from(["/etc/passwd", "/dev/zero", "../../../etc/hostname",
                                  "package://nopkg/m.stl", "file:///etc/passwd", "x.stl",
                                  "meshes/\x00.dae", "a" * 300 + ".stl"])
HOSTILE_NAMES = st.sampled_from(["a\nerror: forged", "\x1b[31mred", "ünï", "a b", "", "x" * 500,
                                 "link1", "joint1"])


@st.composite
def hostile_urdf(draw):
    """Example 1 on a mutated copy of the reference arm's URDF: impossible masses or inertias,
    bad limits, missing or duplicated links, foreign mesh files, odd names, broken markup,
    entity declarations."""
    text = URDF_TEXT
    steps = []
    for _ in range(draw(st.integers(1, 2))):
        op = draw(st.sampled_from(["mass", "inertia", "limit", "parent", "mesh", "name",
                                   "truncate", "entity", "duplicate"]))
        if op in ("mass", "inertia", "limit"):
            attr = {"mass": 'value="', "inertia": 'izz="', "limit": 'effort="'}[op]
            count = text.count(attr)
            k = draw(st.integers(0, max(count - 1, 0)))
            value = draw(HOSTILE_VALUES)
            pieces = text.split(attr)
            if len(pieces) > k + 1:
                rest = pieces[k + 1]
                pieces[k + 1] = value + rest[rest.index('"'):]
                text = attr.join(pieces)
            steps.append(f"{op} {k} = {value!r}")
        elif op == "parent":
            text = text.replace('<parent link="link1"/>', '<parent link="nolink"/>', 1)
            steps.append("a joint's parent link missing")
        elif op == "mesh":
            mesh = draw(HOSTILE_MESHES)
            text = text.replace('<geometry><sphere radius="0.035"/></geometry>',
                                f'<geometry><mesh filename="{mesh}"/></geometry>', 1)
            steps.append(f"mesh {mesh!r}")
        elif op == "name":
            name = draw(HOSTILE_NAMES)
            text = text.replace('<robot name="three_link_planar">', f'<robot name="{name}">', 1)
            steps.append(f"robot name {name!r}")
        elif op == "truncate":
            k = draw(st.integers(0, len(text)))
            text = text[:k]
            steps.append(f"cut at {k}")
        elif op == "entity":
            text = text.replace("<robot ", '<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                                "\n<robot ", 1).replace("</robot>", "&x;</robot>", 1)
            steps.append("external entity")
        else:
            start = text.find('  <link name="link2">')
            end = text.find("</link>", max(start, 0))
            if start < 0 or end < 0:  # an earlier step cut it away
                continue
            end += len("</link>")
            text = text[:end] + "\n" + text[start:end] + text[end:]
            steps.append("link2 twice")
    problem = EXAMPLES["example1"].replace('urdf = "three_link_planar"', 'urdf = "arm.urdf"')
    problem = problem.replace("grid_points = 1000", f"grid_points = {draw(st.integers(*GRID))}")
    return Case("hostile_urdf", "; ".join(steps), text=problem, urdf=text)


CASES = st.one_of(perturbed(), valid_odd(), toml_text(), hostile_urdf())


# ----------------------------------------------------------------------------- running a case
@dataclass
class Case:
    """One fuzz case: its kind, a description, and the problem as a dictionary or TOML text."""

    kind: str
    description: str
    data: dict | None = None
    text: str | None = None
    #: with ``text``: the URDF the problem names (``arm.urdf`` beside it)
    urdf: str | None = None


@dataclass(frozen=True)
class Outcome:
    """How a case ended: ``"solved"``, ``"refused"`` or ``"failed"``, with the error class name,
    the message (or what failed), and the CPU time it took in s."""

    case: Case
    status: str
    error_class: str
    message: str
    seconds: float


class _Hang(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Hang()


def _check_solution(solution) -> str | None:
    """What is wrong with a solution, or None."""
    report = solution.report.to_dict()
    bad = [k for k, v in report.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        return f"non-finite {bad}"
    if not solution.report.duration_s > 0.0:
        return f"duration {solution.report.duration_s}"
    if solution.result.solver == "bobrow" and solution.report.max_torque_ratio > 1.001 + 1e-9:
        return f"torque ratio {solution.report.max_torque_ratio}"
    velocity = solution.report.max_velocity_ratio
    if solution.result.solver == "bobrow" and velocity is not None and velocity > 1.001 + 1e-9:
        return f"velocity ratio {velocity}"
    path_error = solution.report.max_path_error_m  # None on a joint-waypoint path
    if path_error is not None and path_error > 1e-6:
        return f"path error {path_error} m"
    sample = solution.trajectory.sample(np.linspace(0.0, solution.report.duration_s, 7))
    for name in ("s", "sd", "sdd", "q", "qd", "qdd", "tau"):
        if not np.all(np.isfinite(getattr(sample, name))):
            return f"non-finite trajectory {name}"
    return None


def run_case(case: Case, hang_s: int = HANG_S) -> Outcome:
    """Load and solve one case, and classify how it ended (``Outcome.seconds``: CPU time)."""
    use_alarm = hasattr(signal, "SIGPROF")
    previous = signal.signal(signal.SIGPROF, _on_alarm) if use_alarm else None
    t0 = time.process_time()
    status, cls, message = "solved", "", ""
    try:
        if use_alarm:   # after hang_s s of the process's CPU time
            signal.setitimer(signal.ITIMER_PROF, hang_s)
        if case.text is not None:
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "fuzz.toml"
                path.write_text(case.text, encoding="utf-8", errors="surrogatepass")
                if case.urdf is not None:
                    (Path(folder) / "arm.urdf").write_text(case.urdf, encoding="utf-8",
                                                            errors="surrogatepass")
                problem = load_problem(path)
                solution = solve(problem)  # while the URDF still exists
        else:
            assert case.data is not None  # a case is TOML text or a dictionary
            solution = solve(problem_from_dict(copy.deepcopy(case.data)))
        wrong = _check_solution(solution)
        if wrong:
            status, cls, message = "failed", "BadResult", wrong
    except RedundantTocError as exc:
        status, cls, message = "refused", type(exc).__name__, str(exc)
        if "\n" in message or not message.strip():
            status, message = "failed", f"message is not one line: {message!r}"
    except _Hang:
        status, cls, message = "failed", "Hang", f"still running after {hang_s} s of CPU time"
    except Exception as exc:  # noqa: BLE001 - that is what the fuzzing looks for
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        status, cls = "failed", type(exc).__name__
        message = f"{exc} (at {Path(tb.filename).name}:{tb.lineno})"
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.signal(signal.SIGPROF, previous)
    return Outcome(case, status, cls, message, time.process_time() - t0)
