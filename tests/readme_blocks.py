"""The README's ```python blocks under "Python API", run as a user would: a script, a new process."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def python_block(index: int) -> str:
    """The ``index``-th (0-based) ```python block under the README's "Python API" heading."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    return re.findall(r"```python\n(.*?)```", section, re.S)[index]


def run_block(index: int, folder: Path, timeout: float = 600) -> str:
    """Run block ``index`` as a script in ``folder``; its standard output (asserts success)."""
    script = folder / f"readme_block_{index}.py"
    script.write_text(python_block(index), encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         cwd=folder, timeout=timeout)
    assert run.returncode == 0, run.stderr[-3000:]
    return run.stdout
