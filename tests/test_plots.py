"""The figures: every one written by ``plot`` and ``demo``, as PNG of the documented size and SVG;
matplotlib and meshcat stay out of the solver core."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from marks import robot_data

from redundant_toc.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: figure -> PNG size in pixels (width, height): FIGURE_SIZES_IN times DPI = 100 in plots.py
EXPECTED_PX = {
    "strobe": (800, 700),
    "phase_plane": (800, 800),
    "joints": (800, 700),
    "torques": (800, 800),
    "rates": (800, 800),
    "tracking": (800, 900),
}

#: example 1 always; an obstacle example (example 3) when it is shipped
PLOT_EXAMPLES = ["example1"] + (["example3"] if (EXAMPLES / "example3.toml").exists() else [])


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the PNG signature and IHDR chunk."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def check_figures(folder: Path, prefix: str, figures=EXPECTED_PX) -> None:
    for name, size in figures.items():
        png = folder / f"{prefix}_{name}.png"
        svg = folder / f"{prefix}_{name}.svg"
        assert png.stat().st_size > 10_000, f"{png} is (nearly) empty"
        assert png_size(png) == size, name
        text = svg.read_text(encoding="utf-8")
        assert "<svg" in text[:2000] and text.rstrip().endswith("</svg>")
    assert not list(folder.glob(".*.tmp")), "an atomic write left a temporary file"


@pytest.mark.parametrize("example", PLOT_EXAMPLES)
def test_plot_command_writes_every_figure(tmp_path, capsys, example):
    out = tmp_path / "figures"
    code = main(["plot", str(EXAMPLES / f"{example}.toml"), "--out", str(out),
                 "--grid-points", "400"])
    assert code == 0, capsys.readouterr().err
    check_figures(out, example)
    assert len(list(out.iterdir())) == 2 * len(EXPECTED_PX)


def test_plot_command_writes_the_rates_figure_of_a_third_order_profile(tmp_path, capsys):
    out = tmp_path / "figures"
    code = main(["plot", "example1_torque_rate", "--out", str(out), "--no-simulation"])
    assert code == 0, capsys.readouterr().err
    figures = {k: v for k, v in EXPECTED_PX.items() if k != "tracking"}
    check_figures(out, "example1_torque_rate", figures)
    assert len(list(out.iterdir())) == 2 * len(figures)


def test_figure_files_list_the_rates_figure_after_the_torques():
    from redundant_toc.io.problem import load_problem
    from redundant_toc.viz.plots import figure_files

    for simulation in (False, True):
        files = figure_files(load_problem(EXAMPLES / "example1.toml"), simulation)
        stems = list(dict.fromkeys(f.rsplit(".", 1)[0] for f in files))
        assert stems[stems.index("example1_torques") + 1] == "example1_rates"
        assert {"example1_rates.png", "example1_rates.svg"} <= set(files)


def test_plot_without_simulation_skips_the_tracking_figure(tmp_path):
    out = tmp_path / "figures"
    out.mkdir()
    stale = out / "example2_strobe.png"
    stale.write_bytes(b"old")  # replaced whole by the atomic write
    assert main(["plot", str(EXAMPLES / "example2.toml"), "--out", str(out), "--grid-points",
                 "300", "--no-simulation"]) == 0
    figures = {k: v for k, v in EXPECTED_PX.items() if k != "tracking"}
    check_figures(out, "example2", figures)
    assert not (out / "example2_tracking.png").exists()


def test_demo_writes_figures_and_replay(tmp_path):
    """The main job as a user runs it: ``python -m redundant_toc.cli demo`` in a fresh folder
    (the default output folder), once for the whole suite (it takes half a minute)."""
    run = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "demo"],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    out = tmp_path / "redundant_toc_output"
    check_figures(out, "example1")
    html = out / "example1_replay.html"
    assert html.stat().st_size > 500_000  # meshcat's viewer is embedded
    text = run.stdout
    assert "example 1" in text and "duration" in text and "toppra" in text
    assert str(out.resolve()) in text and html.resolve().as_uri() in text


def test_core_imports_neither_matplotlib_nor_meshcat():
    code = (
        "import sys\n"
        "import redundant_toc.pipeline, redundant_toc.simulation, redundant_toc.cli\n"
        "import redundant_toc.viz.plots, redundant_toc.viz.replay\n"
        "bad = [m for m in ('matplotlib', 'meshcat') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_matplotlib_is_one_line_with_a_hint(tmp_path):
    # a real interpreter in which `import matplotlib` fails, as on an install without [plots]
    code = (
        "import sys\n"
        "sys.modules['matplotlib'] = None\n"
        "from redundant_toc.cli import main\n"
        f"sys.exit(main(['plot', {str(EXAMPLES / 'example1.toml')!r}, '--out', "
        f"{str(tmp_path / 'x')!r}, '--grid-points', '200', '--no-simulation']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1
    assert "pip install" in proc.stderr and "matplotlib" in proc.stderr
    assert "Traceback" not in proc.stderr


# --------------------------------------------------------------------- figure contents


@pytest.fixture(scope="module")
def plt():
    from redundant_toc.viz.plots import _pyplot

    return _pyplot()


@pytest.fixture(scope="module")
def velocity_solution():
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve

    return solve(load_problem(EXAMPLES / "example1_velocity.toml"), grid_points=300)


def _zoom_windows(fig):
    """(xlim, ylim) of the zoom panels (every axes after the overview)."""
    return [(ax.get_xlim(), ax.get_ylim()) for ax in fig.axes[1:]]


def test_phase_plane_zooms_on_the_switch_points(plt, velocity_solution):
    from redundant_toc.viz.plots import ZOOM_HALF_WIDTH, phase_plane_figure

    sol = velocity_solution
    switches = sol.result.profile.switches
    assert len(switches) == 2  # onto the velocity limit, then the crossing
    fig = phase_plane_figure(plt, sol)
    try:
        overview = fig.axes[0]
        labels = [line.get_label() for line in overview.get_lines()]
        assert "velocity-limit curve (VLC)" in labels
        windows = _zoom_windows(fig)
        assert len(windows) == 2  # the two switches are 0.34 m apart: one zoom each
        length = sol.result.profile.plane.length
        top = overview.get_ylim()[1]
        for sw, ((x0, x1), (y0, y1)) in zip(sorted(switches, key=lambda w: w.s_m), windows):
            assert x0 <= sw.s_m <= x1 and y0 <= sw.sd_m_per_s <= y1
            assert x1 - x0 <= 2.0 * ZOOM_HALF_WIDTH * length + 1e-12  # a real zoom in s ...
            assert y1 - y0 < 0.1 * top  # ... and in sd (the MVC is ~10 times the profile)
        for ax in fig.axes[1:]:  # the VLC is drawn in the zooms too
            assert any(line.get_linestyle() == "-." for line in ax.get_lines())
    finally:
        plt.close(fig)


def test_phase_plane_zooms_cover_every_switch(plt):
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve
    from redundant_toc.viz.plots import MAX_ZOOMS, phase_plane_figure

    sol = solve(load_problem(EXAMPLES / "multi_circle.toml"), grid_points=300)
    fig = phase_plane_figure(plt, sol)
    try:
        windows = _zoom_windows(fig)
        assert 1 < len(windows) <= MAX_ZOOMS
        for sw in sol.result.profile.switches:
            assert any(x0 <= sw.s_m <= x1 and y0 <= sw.sd_m_per_s <= y1
                       for (x0, x1), (y0, y1) in windows), sw
        # no MVC-high panel any more: every zoom is lower than the overview
        assert all(y1 - y0 < fig.axes[0].get_ylim()[1] for _, (y0, y1) in windows)
    finally:
        plt.close(fig)


def test_phase_plane_without_switches_has_no_zoom(plt, velocity_solution):
    from types import SimpleNamespace

    from redundant_toc.viz.plots import phase_plane_figure

    profile = velocity_solution.result.profile
    bare = SimpleNamespace(duration_s=profile.duration_s, plane=profile.plane,
                           curves=profile.curves, switches=(), sample=profile.sample)
    fig = phase_plane_figure(plt, SimpleNamespace(
        parts=velocity_solution.parts,
        result=SimpleNamespace(profile=bare, solver="bobrow", grid_points=300)))
    try:
        assert len(fig.axes) == 1
    finally:
        plt.close(fig)


def test_torques_figure_without_torque_bounds(plt, velocity_solution):
    """A trajectory with no torque constraint (here: velocity limits only) has no band."""
    from types import SimpleNamespace

    from redundant_toc.constraints.torque import TorqueLimits
    from redundant_toc.trajectory import Trajectory
    from redundant_toc.viz.plots import torques_figure

    traj = velocity_solution.trajectory
    others = [c for c in traj.constraints if not isinstance(c, TorqueLimits)]
    bare = Trajectory(traj.robot, traj.path, others, traj.profile)
    assert bare.sample([0.0]).tau_min is None
    fig = torques_figure(plt, SimpleNamespace(result=SimpleNamespace(trajectory=bare),
                                              parts=velocity_solution.parts))
    try:
        assert len(fig.axes) == traj.robot.nq
        assert not any(ax.collections for ax in fig.axes)  # no fill_between band
        assert "no torque constraint" in fig._suptitle.get_text()
    finally:
        plt.close(fig)


def test_tracking_figure_shows_torques_against_the_bounds(plt):
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve
    from redundant_toc.simulation import SimulationOptions, simulate_solution
    from redundant_toc.viz.plots import tracking_figure

    sol = solve(load_problem(EXAMPLES / "example2.toml"), grid_points=300)
    sim = simulate_solution(sol, SimulationOptions(initial_offset_rad=(1e-3,)))
    fig = tracking_figure(plt, sol, sim)
    try:
        assert len(fig.axes) == 1 + sol.parts.robot.nq
        labels = {t.get_text() for legend in fig.legends for t in legend.get_texts()}
        assert {"saturated", "feedback command (before saturation)",
                "feedback torque applied"} <= labels
        # the applied torque drawn on joint 1 stays inside the dashed bounds drawn there
        ax = fig.axes[1]
        applied = next(l for l in ax.get_lines() if l.get_label() == "feedback torque applied")
        hi = next(l for l in ax.get_lines() if l.get_label().startswith("bounds"))
        assert (applied.get_ydata() <= hi.get_ydata() + 1e-9).all()
    finally:
        plt.close(fig)


# --------------------------------------------------------------- limits drawn against time


@pytest.fixture(scope="module")
def franka_solution():
    """panda_line_franka: velocity, acceleration, jerk, torque and torque-rate limits (third
    order); solved once for the module (a few seconds)."""
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve

    return solve(load_problem(EXAMPLES / "panda_line_franka.toml"))


@pytest.fixture(scope="module")
def bang_bang_solution():
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve

    return solve(load_problem(EXAMPLES / "example1.toml"), grid_points=300)


def _limits_of(traj, kind: str):
    """The limits (n,) of the trajectory's constraint of ``kind``, found by its kind string."""
    return next(c.limits for c in traj.constraints if c.kind == kind)


def _limit_lines(ax) -> list:
    """The horizontal dashed lines of ``ax`` (axhline: x from 0 to 1 in axes coordinates)."""
    return [line for line in ax.get_lines() if line.get_linestyle() == "--"
            and list(line.get_xdata()) == [0, 1] and len(set(line.get_ydata())) == 1]


def _check_limit_lines(ax, limits: np.ndarray) -> None:
    """A dashed line at +limit and one at -limit for every finite limit, in the joint's colour
    when no other joint has that limit, and none elsewhere."""
    from matplotlib.colors import to_rgba

    from redundant_toc.viz.plots import _color

    lines = _limit_lines(ax)
    finite = limits[np.isfinite(limits)]
    drawn = sorted(line.get_ydata()[0] for line in lines)
    expected = sorted(np.concatenate((np.unique(finite), -np.unique(finite))))
    np.testing.assert_array_equal(drawn, expected)
    for j, value in enumerate(limits):
        if np.isfinite(value) and np.count_nonzero(limits == value) == 1:
            at = [line for line in lines if abs(line.get_ydata()[0]) == value]
            assert all(to_rgba(line.get_color()) == to_rgba(_color(j)) for line in at), j


def _joint_curves(ax, names) -> list:
    by_label = {line.get_label(): line for line in ax.get_lines()}
    return [by_label[name] for name in names]


@robot_data
def test_rates_figure_of_a_third_order_profile(plt, franka_solution):
    from redundant_toc.viz.plots import CURVE_RATE_HZ, rates_figure

    traj = franka_solution.trajectory
    names = traj.robot.joints.names
    sample = traj.resample(CURVE_RATE_HZ)
    assert sample.qddd is not None and sample.tau_rate is not None
    fig = rates_figure(plt, franka_solution)
    try:
        assert len(fig.axes) == 3  # acceleration, jerk, torque rate
        panels = zip(fig.axes, (sample.qdd, sample.qddd, sample.tau_rate),
                     ("joint_acceleration", "joint_jerk", "torque_rate"),
                     ("rad/s²", "rad/s³", "N·m/s"))
        for ax, values, kind, unit in panels:
            assert unit in ax.get_ylabel()
            for j, line in enumerate(_joint_curves(ax, names)):
                np.testing.assert_array_equal(line.get_xdata(), sample.t)
                np.testing.assert_array_equal(line.get_ydata(), values[:, j])
            _check_limit_lines(ax, _limits_of(traj, kind))
            assert "peak" in ax.get_title()
        # the limits hold on the plotted curves (the solver's check, seen from the figure)
        for ax, kind in zip(fig.axes, ("joint_acceleration", "joint_jerk", "torque_rate")):
            worst = np.max([np.abs(line.get_ydata()) for line in _joint_curves(ax, names)],
                           axis=1) / _limits_of(traj, kind)
            assert worst.max() <= 1.0 + 1e-3, kind  # 0.1 % over a limit at most
        labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
        for what in ("acceleration", "jerk", "torque-rate"):
            assert labels.count(f"{what} limits") == 1  # one legend below (7 joints)
        assert "third-order profile" in fig._suptitle.get_text()
    finally:
        plt.close(fig)


def test_rates_figure_of_a_bang_bang_profile(plt, bang_bang_solution):
    from matplotlib.text import Text

    from redundant_toc.viz.plots import CURVE_RATE_HZ, rates_figure

    traj = bang_bang_solution.trajectory
    sample = traj.resample(CURVE_RATE_HZ)
    assert sample.qddd is None and sample.tau_rate is None
    fig = rates_figure(plt, bang_bang_solution)
    try:
        ax = fig.axes[0]
        assert "rad/s²" in ax.get_ylabel()
        for j, line in enumerate(_joint_curves(ax, traj.robot.joints.names)):
            np.testing.assert_array_equal(line.get_ydata(), sample.qdd[:, j])
        assert not _limit_lines(ax)  # example 1 has no acceleration limit
        assert ax.get_title() == "no acceleration limit"
        switch = [line for line in ax.get_lines() if line.get_label() == "switch"]
        assert [line.get_xdata()[0] for line in switch] == [traj.switches[0].t_s]
        plotted = [a for a in fig.axes if a.get_lines()]
        assert plotted == [ax]  # no jerk or torque-rate panel
        texts = [t.get_text() for t in fig.findobj(Text)]
        assert any("bang-bang profile: jerk and torque rate unbounded at the switches" in t
                   for t in texts)
    finally:
        plt.close(fig)


def test_joints_figure_draws_the_velocity_limits(plt, velocity_solution, bang_bang_solution):
    from redundant_toc.viz.plots import joints_figure

    limits = _limits_of(velocity_solution.trajectory, "joint_velocity")
    np.testing.assert_array_equal(limits, [0.6, 0.8, 1.2])  # example1_velocity.toml, rad/s
    fig = joints_figure(plt, velocity_solution)
    try:
        angles, velocities = fig.axes
        assert not _limit_lines(angles)
        _check_limit_lines(velocities, limits)
        labels = [t.get_text() for t in velocities.get_legend().get_texts()]
        assert labels.count("velocity limits") == 1
    finally:
        plt.close(fig)
    fig = joints_figure(plt, bang_bang_solution)  # example 1: no velocity limit
    try:
        assert not any(_limit_lines(ax) for ax in fig.axes)
        labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
        assert "velocity limits" not in labels
    finally:
        plt.close(fig)
