"""The README's Python block runs as written, and the public API is what ``__all__`` says."""

from __future__ import annotations

import re
import subprocess
import sys

from readme_blocks import run_block

import redundant_toc


def test_the_readme_python_block_runs_as_written(tmp_path):
    out = run_block(0, tmp_path)
    assert re.search(r"^\d\.\d{4} s \(toppra \d\.\d{4} s\)$", out, re.M), out
    assert (tmp_path / "trajectory.csv").is_file()


def test_every_name_in_all_exists():
    for name in redundant_toc.__all__:
        assert getattr(redundant_toc, name) is not None, name


def test_import_is_cheap_and_optional_parts_stay_out():
    code = ("import sys, redundant_toc as rt; rt.time_optimal; rt.RobotModel; rt.solve; "
            "print(any(m in sys.modules for m in ('matplotlib', 'meshcat', 'toppra')))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "False"
