"""The time-optimal redundancy search (``redundant-toc optimize``, issue 12).

Real parts throughout: Pinocchio, our solver, toppra for the winner's check, a local process pool
and a Dask ``LocalCluster`` on 127.0.0.1 started here. The spaces' promises are checked on the
reference examples: the start search finds the faster starts on the self-motion, the null-space
search never loses to the pseudoinverse it contains, a refused candidate is never the winner, the
winner's problem file reproduces it, and the seed alone fixes the result.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.errors import JointLimitError, OptionError, ProblemFileError
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve
from redundant_toc.search.evaluate import evaluate
from redundant_toc.search.executors import (
    ProcessExecutor,
    SerialExecutor,
    make_executor,
)
from redundant_toc.search.optimize import search
from redundant_toc.search.report import verify_winner, winner_toml
from redundant_toc.search.settings import SearchSettings
from redundant_toc.search.spaces import make_space
from redundant_toc.search.start import StartManifold

REPO = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "redundant_toc.cli"]


def _space(name: str, settings: SearchSettings):
    problem = load_problem(name)
    parts = build(problem)
    return make_space(problem, parts.robot, parts.task_path, settings), parts


def _search(name: str, settings: SearchSettings, executor=None):
    space, _ = _space(name, settings)
    return search(space, settings, executor)


# ------------------------------------------------------------------ the start manifold
@pytest.mark.parametrize("name", ["example1", "example2"])
def test_self_motion_of_the_start_point_is_a_loop_on_the_start_point(name):
    problem = load_problem(name)
    parts = build(problem)
    robot, q0 = parts.robot, np.array(problem.joint_angles)
    manifold = StartManifold(robot, parts.task_path, q0, 0.01)
    assert manifold.closed and manifold.dim == 1
    tip = robot.fk_many(manifold.nodes)
    assert np.abs(tip - robot.fk(q0)).max() < 1e-10
    np.testing.assert_allclose(manifold.configuration([0.0], robot), q0, atol=1e-12)
    # periodic: a whole period further is the same configuration
    u = 0.3 * manifold.upper[0]
    try:
        a = manifold.configuration([u], robot)
    except JointLimitError:  # outside the joint ranges there: the given start's neighbourhood
        u = 0.05
        a = manifold.configuration([u], robot)
    np.testing.assert_allclose(manifold.configuration([u + manifold.period], robot), a,
                               atol=1e-9)
    # different u, different configurations: the coordinate moves along the curve
    assert np.linalg.norm(manifold.configuration([0.2], robot) - q0) > 0.1


def test_a_start_outside_the_joint_ranges_is_refused_by_name():
    settings = SearchSettings(space="start_configuration")
    space, _ = _space("example2", settings)
    tried = [evaluate(space, settings, [u])
             for u in np.linspace(space.lower[0], space.upper[0], 25)]
    at_start = [e for e in tried if e.message.startswith("the start configuration")]
    assert at_start, "example 2's self-motion leaves the joint ranges on most of its loop"
    assert all(e.refusal == "JointLimitError" and "outside its range" in e.message
               for e in at_start)
    assert all(math.isnan(e.duration_s) for e in tried if not e.feasible)
    assert any(e.feasible for e in tried)


# ------------------------------------------------------------------ the searches
@pytest.mark.parametrize("name, at_least", [("example1", 0.20), ("example2", 0.10)])
def test_free_start_is_much_faster_and_toppra_agrees(name, at_least):
    settings = SearchSettings(space="start_configuration", budget=120, seed=0)
    result = _search(name, settings)
    best = result.best
    assert best.feasible and result.best_index > 0
    check = verify_winner(result)
    given, won = check.baseline.report.duration_s, check.winner.report.duration_s
    assert won <= (1.0 - at_least) * given, (won, given)
    assert check.toppra_difference < 3e-3
    assert check.winner.report.max_torque_ratio <= 1.001
    assert check.simulation.max_path_deviation_m < 1e-6
    # the winner starts on the same point, inside the joint ranges
    q = np.array(check.problem.joint_angles)
    robot = check.winner.parts.robot
    np.testing.assert_allclose(robot.fk(q), robot.fk(np.array(result.space.base.joint_angles)),
                               atol=1e-10)
    assert np.all((q >= robot.joints.lower_rad) & (q <= robot.joints.upper_rad))


def test_refused_candidates_are_never_the_winner():
    result = _search("example2", SearchSettings(space="start_configuration", budget=60))
    refused = [e for e in result.evaluations if not e.feasible]
    assert refused and all(e.refusal for e in refused)
    assert result.best.feasible
    feasible = [e.duration_s for e in result.evaluations if e.feasible]
    assert result.best.duration_s == min(feasible)


def test_null_space_search_never_loses_to_the_pseudoinverse_and_improves_it():
    settings = SearchSettings(space="null_space", budget=100, seed=1, control_points=4)
    result = _search("example1", settings)
    base = result.baseline
    assert base.x == (0.0,) * 4 and base.feasible  # 4 control points, one null direction
    assert result.best.duration_s <= base.duration_s
    assert result.best.duration_s < 0.95 * base.duration_s  # it does find a faster motion
    pinv = solve(load_problem("example1")).report.duration_s
    assert abs(base.duration_s - solve(load_problem("example1"), grid_points=200)
               .report.duration_s) < 1e-9 * pinv  # C = 0 is the pseudoinverse


def test_obstacle_constants_keep_the_clearance_margin():
    margin = 0.10
    settings = SearchSettings(space="obstacle_constants", budget=40, seed=0,
                              clearance_margin=margin)
    result = _search("example3", settings)
    close = [e for e in result.evaluations if e.refusal == "ClearanceMarginError"]
    assert all(e.min_clearance_m < margin for e in close)
    assert result.best.feasible and result.best.min_clearance_m >= margin
    assert result.best.duration_s <= result.baseline.duration_s


# ------------------------------------------------------------------ same seed, any executor
@pytest.mark.parametrize("space, budget", [("null_space", 20), ("start_configuration", 16)])
def test_same_seed_same_search_on_one_and_two_workers_and_dask(space, budget):
    """CMA-ES (null space) and differential evolution (the start, with refused candidates)."""
    from distributed import LocalCluster

    settings = SearchSettings(space=space, budget=budget, seed=3)
    serial = _search("example2", settings, SerialExecutor())
    with ProcessExecutor(2) as pool:
        two = _search("example2", settings, pool)
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster:
        with make_executor(scheduler=cluster.scheduler_address) as dask:
            assert dask.workers == 2
            on_dask = _search("example2", settings, dask)
    assert serial.trace() == two.trace() == on_dask.trace()
    assert len(serial.evaluations) > 10
    if space == "start_configuration":
        assert any(not e.feasible for e in serial.evaluations)
    other = _search("example2", replace(settings, seed=4))
    assert other.trace() != serial.trace()


# ------------------------------------------------------------------ the files
def test_the_winner_file_reproduces_the_winner(tmp_path):
    settings = SearchSettings(space="null_space", budget=20, seed=0)
    result = _search("example1", settings)
    check = verify_winner(result, simulate=False)
    path = tmp_path / "winner.toml"
    path.write_text(winner_toml(result, check.problem))
    again = solve(load_problem(path))
    assert again.report.duration_s == check.winner.report.duration_s
    assert load_problem(path).resolution_method == "null_space_spline"


def test_a_winner_file_written_elsewhere_finds_the_files_the_problem_names(tmp_path):
    given = tmp_path / "given"
    given.mkdir()
    (given / "limits.yaml").write_text(
        "joint_limits:\n" + "".join(f"  joint{k}:\n    has_velocity_limits: true\n"
                                    f"    max_velocity: 3.0\n" for k in (1, 2, 3)))
    text = (REPO / "examples" / "example1.toml").read_text(encoding="utf-8")
    problem = given / "p.toml"
    problem.write_text(text.replace('urdf = "three_link_planar"',
                                    'urdf = "three_link_planar"\njoint_limits = "limits.yaml"'))
    base = load_problem(problem)
    parts = build(base)
    settings = SearchSettings(space="null_space", budget=20, seed=0)
    result = search(make_space(base, parts.robot, parts.task_path, settings), settings)
    check = verify_winner(result, simulate=False)
    elsewhere = tmp_path / "elsewhere" / "winner.toml"  # the limits file is not beside it
    elsewhere.parent.mkdir()
    elsewhere.write_text(winner_toml(result, check.problem))
    again = load_problem(elsewhere)
    assert again.joint_limits == (given / "limits.yaml").resolve()
    assert solve(again).report.duration_s == check.winner.report.duration_s


def test_optimize_command_writes_winner_table_and_json(tmp_path):
    out = tmp_path / "out"
    run = subprocess.run(CLI + ["optimize", "example1_search", "--budget", "30", "--out",
                                str(out), "--json", str(tmp_path / "s.json")],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "start_configuration search" in run.stdout and "% shorter" in run.stdout
    data = json.loads((tmp_path / "s.json").read_text())
    rows = list(csv.DictReader((out / "example1_search_evaluations.csv").open()))
    assert len(rows) == data["evaluations"] <= 30
    assert rows[0]["u0_rad"] == "0.0" and rows[0]["feasible"] == "1"
    assert data["best_duration_s"] < data["given_duration_s"]
    assert data["check_constant_limits"]["relative_difference"] < 3e-3
    solved = subprocess.run(CLI + ["solve", str(out / "example1_search_optimized.toml")],
                            capture_output=True, text=True, timeout=300)
    assert solved.returncode == 0, solved.stderr
    assert f"duration          {data['best_duration_s']:.6f} s" in solved.stdout


@pytest.mark.parametrize("args, words", [
    (["--workers", "0"], "--workers must be an integer"),
    (["--scheduler", "localhost:1"], "tcp://HOST:PORT"),
    (["--scheduler", "tcp://127.0.0.1:9"], "no Dask scheduler answers"),
    (["--budget", "0"], "--budget must be in"),
    (["--space", "obstacle_constants"], "obstacle_constants"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, args, words):
    run = subprocess.run(CLI + ["optimize", "example1", "--out", str(tmp_path / "o")] + args,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], run.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


@pytest.mark.parametrize("table, words", [
    ("space = \"everything\"", "search.space must be one of"),
    ("budget = -3", "search.budget must be an integer"),
    ("seed = 1.5", "search.seed must be an integer"),
    ("control_points = 2", "search.control_points"),
    ("clearance_margin = -1.0", "search.clearance_margin"),
    ("spaec = \"null_space\"", "spaec"),
])
def test_bad_search_tables_are_refused_by_key(tmp_path, table, words):
    text = (REPO / "examples" / "example1.toml").read_text() + f"\n[search]\n{table}\n"
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ProblemFileError, match=words.replace(".", r"\.")):
        load_problem(path)


def test_command_line_pool_and_dask_scheduler_give_the_same_winner(tmp_path):
    from distributed import LocalCluster

    def run(*extra, tag):
        out = tmp_path / tag
        done = subprocess.run(CLI + ["optimize", "example1_search", "--space", "null_space",
                                     "--budget", "10", "--seed", "5", "--out", str(out),
                                     "--json", str(out / "s.json"), *extra],
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        return json.loads((out / "s.json").read_text()), done.stdout

    pool, text = run("--workers", "2", tag="pool")
    assert "processes, 2 worker(s)" in text
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster:
        dask, text = run("--scheduler", cluster.scheduler_address, tag="dask")
    assert f"dask at {cluster.scheduler_address}" in text
    assert pool["best_x"] == dask["best_x"] and pool["evaluations"] == dask["evaluations"]
    assert pool["best_duration_s"] == dask["best_duration_s"]


def test_the_readme_search_block_runs_as_written(tmp_path):
    """The Python API page's third block (rt.optimize) runs and prints what it says."""
    import re

    from readme_blocks import run_doc_block

    out = run_doc_block("python-api.md", 2, tmp_path)
    assert re.search(r"^start: 1\.212 s -> 0\.8\d\d s, toppra agrees to 0\.\d\d %$", out, re.M), out
    found = re.search(r"^null space: (\d\.\d{3}) s after (\d+) candidates$", out, re.M)
    assert found and float(found.group(1)) < 1.212 and int(found.group(2)) <= 100


def test_a_refused_given_problem_is_searched_and_colliding_candidates_never_win(tmp_path):
    """Example 1's start collides with a small obstacle on the pseudoinverse's way: the given
    problem is refused (CollisionError), other starts clear it."""
    text = (REPO / "examples" / "example1_search.toml").read_text()
    path = tmp_path / "hit.toml"
    path.write_text(text + "\n[[obstacles]]\ncenter = [0.65, -0.235]\nradius = 0.02\n")
    problem = load_problem(path)
    with pytest.raises(Exception) as refused:
        build(problem)
    assert type(refused.value).__name__ == "CollisionError"
    from redundant_toc.search.optimize import optimize

    result = optimize(problem, replace(problem.search, budget=36))
    assert result.baseline.given and result.baseline.refusal == "CollisionError"
    assert any(e.refusal == "CollisionError" for e in result.evaluations[1:])
    best = result.best
    assert best.feasible and not best.given and best.min_clearance_m > 0.0
    check = verify_winner(result, simulate=False)
    assert check.baseline is None and check.baseline_refusal.startswith("CollisionError")
    assert check.winner.report.min_clearance_m > 0.0
    winner = tmp_path / "winner.toml"
    winner.write_text(winner_toml(result, check.problem))
    assert solve(load_problem(winner)).report.duration_s == check.winner.report.duration_s


@pytest.mark.parametrize("name, space", [("example3", "obstacle_constants"),
                                         ("two_obstacles", "obstacle_constants"),
                                         ("example3", "null_space")])
def test_winner_files_of_obstacle_problems_reproduce(tmp_path, name, space):
    """Constants spelled out (two_obstacles omits them: the search starts at the found ones),
    and a null-space winner of an inverse-function file (its keys dropped)."""
    from redundant_toc.search.optimize import optimize

    problem = load_problem(name)
    budget = 13 if name == "two_obstacles" else 20   # one generation on its 14 constants
    result = optimize(problem, SearchSettings(space=space, budget=budget, seed=0))
    assert result.baseline.feasible and result.best.feasible
    check = verify_winner(result, simulate=False)
    assert check.winner.report.duration_s <= check.baseline.report.duration_s * (1 + 1e-9)
    winner = tmp_path / "winner.toml"
    winner.write_text(winner_toml(result, check.problem))
    assert solve(load_problem(winner)).report.duration_s == check.winner.report.duration_s


def test_a_budget_below_one_generation_is_refused():
    from redundant_toc.search.optimize import optimize

    with pytest.raises(OptionError, match="give at least 10"):
        optimize(load_problem("example1"), SearchSettings(space="null_space", budget=5))
    with pytest.raises(OptionError, match="give at least 11"):
        optimize(load_problem("example1"), SearchSettings(space="start_configuration",
                                                          budget=10))


def test_an_arm_without_redundancy_has_nothing_to_search():
    """The Panda with one more joint locked: 6 joints for the 6 rows of a pose task."""
    from redundant_toc.search.optimize import optimize

    panda = load_problem("panda_pose")
    locked = replace(panda, locked_joints=(*panda.locked_joints, "panda_joint3"),
                     joint_angles=tuple(v for k, v in enumerate(panda.joint_angles) if k != 2))
    for space in ("null_space", "start_configuration"):
        with pytest.raises(ProblemFileError, match="no redundancy to search"):
            optimize(locked, SearchSettings(space=space, budget=50))
