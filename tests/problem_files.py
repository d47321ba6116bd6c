"""A one-line problem file on the reference arm, for tests that need to write their own."""

from __future__ import annotations

from pathlib import Path

BASE = """\
name = "catalogue"
[robot]
urdf = "{urdf}"
task_axes = "{axes}"
[path]
kind = "line"
{start}
direction = {direction}
length = {length}
[initial]
joint_angles = {q0}
[torque_limits]
kind = "velocity_dependent"
limits = {limits}
coefficient = {coefficient}
[solver]
method = "bobrow"
grid_points = 200
{extra}
"""

DEFAULTS = dict(urdf="three_link_planar", axes="xy", start="", direction="[0.0, -1.0]",
                length="0.5", q0="[0.12, 0.406, 0.659]", limits="[50.0, 30.0, 10.0]",
                coefficient="1.0", extra="")


def write_problem(folder: Path, text: str | None = None, **fields) -> Path:
    path = folder / "problem.toml"
    path.write_text(text if text is not None else BASE.format(**{**DEFAULTS, **fields}))
    return path
