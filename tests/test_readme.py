"""The README's Python block runs as written, and the public API is what ``__all__`` says."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import redundant_toc

README = Path(__file__).resolve().parent.parent / "README.md"


def python_block() -> str:
    """The first ```python block under the README's "Python API" heading."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_python_block_runs_as_written(tmp_path):
    script = tmp_path / "readme_block.py"
    script.write_text(python_block(), encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         cwd=tmp_path, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert re.search(r"^\d\.\d{4} s \(toppra \d\.\d{4} s\)$", run.stdout, re.M), run.stdout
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
