"""Trajectory files (``solve --trajectory``): the sampled motion against independent sources.

The written q must lie on the task path (forward kinematics), the written tau must be what a fresh
Pinocchio RNEA gives for the written (q, qd, qdd), and the written qd must be the time derivative
of the written q (finite differences): the file is checked against physics, not against the code
that wrote it. Refusals (extension, rate, size) must come before the work and leave no file.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from redundant_toc.cli import main
from redundant_toc.errors import EXIT_BAD_INPUT, OptionError, OutputError
from redundant_toc.io import trajectory_file
from redundant_toc.io.problem import load_problem
from redundant_toc.io.trajectory_file import (
    MAX_ROWS,
    read_trajectory,
    sample_count,
    write_trajectory,
)
from redundant_toc.pipeline import solve

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

HEADER = "t,s,sd,sdd,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau1,tau2,tau3"
GROUPS = ("t", "s", "sd", "sdd", "q", "qd", "qdd", "tau")


@pytest.fixture(scope="module")
def solution():
    """Example 1 on a coarse grid (the file checks do not need the fine one)."""
    return solve(load_problem(EXAMPLES / "example1.toml"), grid_points=300)


@pytest.fixture(scope="module")
def written(solution, tmp_path_factory):
    """``rate -> (csv path, rows)``, each file written once for the module."""
    folder = tmp_path_factory.mktemp("trajectory")
    out = {}
    for rate in (1000.0, 250.0):
        path = folder / f"ex1_{rate:g}.csv"
        out[rate] = (path, write_trajectory(solution.trajectory, path, rate_hz=rate))
    return out


def all_files(folder: Path) -> list[str]:
    """Every entry of ``folder``, hidden temporaries included."""
    return sorted(p.name for p in folder.iterdir())


# ------------------------------------------------------------------------------ (a) CSV content
@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_csv_rows_are_at_the_controllers_period(solution, written, rate):
    """t_k = k / rate exactly, one row per period, the last at rest at ceil(t_f rate) / rate:
    the motion slowed by the time scale kappa = ceil(t_f rate) / (t_f rate) to end on a period."""
    path, rows = written[rate]
    t_f = solution.trajectory.duration_s
    data = read_trajectory(path)
    t = data["t"]
    assert rows == len(t) == math.ceil(t_f * rate) + 1
    assert np.array_equal(t, np.arange(rows) / rate)
    assert t_f <= t[-1] < t_f + 1.0 / rate
    kappa = t[-1] / t_f
    # the rows are the solved motion at t / kappa, its velocities / kappa, accelerations / kappa^2
    base = solution.trajectory.sample(t / kappa)
    assert np.allclose(data["s"], base.s, rtol=0, atol=1e-12)
    assert np.allclose(data["qd"], base.qd / kappa, rtol=1e-9, atol=1e-12)
    assert np.allclose(data["qdd"], base.qdd / kappa ** 2, rtol=1e-9, atol=1e-9)
    assert data["s"][-1] == pytest.approx(solution.parts.task_path.length, rel=1e-12)
    assert np.abs(data["qd"][[0, -1]]).max() <= 1e-12  # at rest (to rounding) at both ends


def test_csv_header_is_exact_and_plain(written):
    path, rows = written[1000.0]
    lines = path.read_text(encoding="ascii").splitlines()
    assert lines[0] == HEADER
    assert len(lines) == rows + 1
    assert not any(line.startswith("#") for line in lines)
    assert all(line.count(",") == HEADER.count(",") for line in lines)


@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_csv_keeps_full_precision(solution, written, rate):
    """Every value reads back to the same double as the stream sampled at that t."""
    from redundant_toc.stream import on_period

    data = read_trajectory(written[rate][0])
    sample = on_period(solution.trajectory, rate).sample(data["t"])
    for name in GROUPS:
        assert np.array_equal(data[name], getattr(sample, name)), name


@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_csv_q_is_on_the_task_path(solution, written, rate):
    data = read_trajectory(written[rate][0])
    parts = solution.parts
    error = np.linalg.norm(parts.robot.fk_many(data["q"]) - parts.task_path.position(data["s"]),
                           axis=1)
    assert error.max() < 1e-6  # m


@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_csv_tau_is_an_independent_rnea(solution, written, rate):
    data = read_trajectory(written[rate][0])
    model = solution.parts.robot.model
    fresh = model.createData()  # not the robot's own data object
    tau = np.array([pin.rnea(model, fresh, q, qd, qdd)
                    for q, qd, qdd in zip(data["q"], data["qd"], data["qdd"])])
    assert np.abs(tau - data["tau"]).max() < 1e-6  # N*m


@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_csv_qd_is_the_time_derivative_of_q(written, rate):
    """qd = q' sd against finite differences of the written q over the written t."""
    data = read_trajectory(written[rate][0])
    t, q, qd, qdd = data["t"], data["q"], data["qd"], data["qdd"]
    h = t[1] - t[0]
    fd = np.gradient(q, t, axis=0)  # central inside, one-sided at the two ends
    # the one-sided end differences err by about h/2 |qdd| and the central ones by h^2 |q'''|/6;
    # 2 h max|qdd| bounds both with margin (about 5e-3 rad/s at 1 kHz, 2e-2 rad/s at 250 Hz)
    assert np.abs(fd - qd).max() < 2.0 * h * np.abs(qdd).max()
    sd_fd = np.gradient(data["s"], t)
    assert np.abs(sd_fd - data["sd"]).max() < 2.0 * h * np.abs(data["sdd"]).max()


def test_chunked_sampling_matches_one_block(solution, tmp_path, monkeypatch):
    """Chunk boundaries (here every 7 rows) change nothing, to the last bit."""
    whole = tmp_path / "whole.csv"
    write_trajectory(solution.trajectory, whole, rate_hz=100.0)
    monkeypatch.setattr(trajectory_file, "CHUNK_ROWS", 7)
    chunked = tmp_path / "chunked.csv"
    write_trajectory(solution.trajectory, chunked, rate_hz=100.0)
    assert chunked.read_bytes() == whole.read_bytes()


# ------------------------------------------------------------------------------ (b) NPZ
def test_npz_round_trip_equals_csv(solution, written, tmp_path):
    csv_path, rows = written[1000.0]
    npz_path = tmp_path / "ex1.npz"
    assert write_trajectory(solution.trajectory, npz_path) == rows  # default rate: 1000 Hz
    csv, npz = read_trajectory(csv_path), read_trajectory(npz_path)
    assert set(npz) == set(GROUPS) | {"joint_names"}
    n = len(solution.parts.robot.joints.names)
    for name in GROUPS:
        assert npz[name].shape == ((rows,) if name in GROUPS[:4] else (rows, n)), name
        assert np.array_equal(npz[name], csv[name]), name
    assert tuple(npz["joint_names"]) == solution.parts.robot.joints.names
    with np.load(npz_path, allow_pickle=False) as raw:  # plain arrays: no pickle needed
        assert set(raw.files) == set(npz)


# ------------------------------------------------------------------------------ (c) refusals
@pytest.mark.parametrize("name", ["x.txt", "x.json", "x", "x.csv.gz"])
def test_cli_refuses_an_unsupported_extension_before_solving(tmp_path, capsys, name):
    out = tmp_path / name
    assert main(["solve", "example1", "--trajectory", str(out)]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1
    assert "Traceback" not in captured.err
    assert "unsupported extension" in captured.err and ".csv, .npz or .yaml" in captured.err
    assert captured.out == ""  # refused before the solve printed its report
    assert all_files(tmp_path) == []


@pytest.mark.parametrize("rate", ["0", "-200", "nan", "inf"])
def test_cli_refuses_a_bad_rate_before_solving(tmp_path, capsys, rate):
    out = tmp_path / "x.csv"
    assert main(["solve", "example1", "--trajectory", str(out), "--rate", rate]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1
    assert "positive and finite" in captured.err
    assert captured.out == ""
    assert all_files(tmp_path) == []


def test_cli_refuses_a_folder_and_a_rate_without_trajectory(tmp_path, capsys):
    folder = tmp_path / "x.csv"
    folder.mkdir()
    assert main(["solve", "example1", "--trajectory", str(folder)]) == EXIT_BAD_INPUT
    assert "it is a folder" in capsys.readouterr().err
    assert main(["solve", "example1", "--rate", "200"]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert "--rate applies only with --trajectory" in captured.err and captured.out == ""
    assert all_files(folder) == []


def test_too_many_rows_refused_with_a_rate_that_fits(solution, tmp_path):
    out = tmp_path / "big.csv"
    with pytest.raises(OptionError, match="lower the rate") as info:
        write_trajectory(solution.trajectory, out, rate_hz=1e7)
    assert all_files(tmp_path) == []
    suggested = float(re.search(r"at most ([0-9.e+]+) Hz", str(info.value)).group(1))
    assert sample_count(solution.trajectory.duration_s, suggested) <= MAX_ROWS


@pytest.mark.parametrize("rate", [0.0, -1.0, float("nan"), float("-inf")])
def test_library_refuses_a_bad_rate(solution, tmp_path, rate):
    with pytest.raises(OptionError, match="positive and finite"):
        write_trajectory(solution.trajectory, tmp_path / "x.npz", rate_hz=rate)
    assert all_files(tmp_path) == []


def test_library_refuses_an_unsupported_extension(solution, tmp_path):
    with pytest.raises(OutputError, match=r"use \.csv, \.npz or \.yaml"):
        write_trajectory(solution.trajectory, tmp_path / "x.mat")
    with pytest.raises(OutputError, match=r"use \.csv, \.npz or \.yaml"):
        read_trajectory(tmp_path / "x.mat")
    assert all_files(tmp_path) == []


# ------------------------------------------------------------------------------ (d) CLI writes
def test_cli_solve_writes_the_trajectory(tmp_path, capsys):
    out = tmp_path / "x.csv"
    assert main(["solve", "example1", "--trajectory", str(out), "--rate", "200"]) == 0
    data = read_trajectory(out)
    printed = capsys.readouterr().out
    t_f = float(re.search(r"duration          ([0-9.]+) s", printed).group(1))
    rows = math.ceil(t_f * 200.0) + 1
    assert len(data["t"]) == rows and data["t"][0] == 0.0
    # the file ends on the first period at or after the reported t_f
    assert data["t"][-1] == (rows - 1) / 200.0 and t_f <= data["t"][-1] < t_f + 1 / 200.0
    assert printed.rstrip("\n").splitlines()[-1] == (
        f"  wrote             {out} ({rows} samples at 200 Hz)"
    )
    assert all_files(tmp_path) == ["x.csv"]  # no temporary left beside it
