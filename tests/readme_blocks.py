"""The ```python blocks of the README's "Python API" and of the docs' pages, run as a user would:
a script, a new process.

The README keeps the first example (block 0); the rest live in ``docs/python-api.md``. A page's
blocks are counted as the site shows them, with its snippets (``--8<-- "README.md:python-api"``)
expanded: block 0 of ``python-api.md`` is the README's, blocks 1-4 the page's own.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
DOCS = REPO / "docs"

#: a line ``--8<-- "FILE"`` or ``--8<-- "FILE:SECTION"`` (pymdownx.snippets, base path the repository)
SNIPPET = re.compile(r'^--8<-- "([^":]+)(?::([\w-]+))?"$', re.M)


def python_block(index: int) -> str:
    """The ``index``-th (0-based) ```python block under the README's "Python API" heading."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    return re.findall(r"```python\n(.*?)```", section, re.S)[index]


def snippet(name: str, section: str | None) -> str:
    """What pymdownx.snippets includes for ``--8<-- "name:section"``: the whole file, or the lines
    between its ``--8<-- [start:section]`` and ``--8<-- [end:section]`` markers."""
    text = (REPO / name).read_text(encoding="utf-8")
    if section is None:
        return text
    found = re.search(rf"^[^\n]*--8<-- \[start:{section}\][^\n]*\n(.*?)^[^\n]*--8<-- \[end:{section}\]",
                      text, re.S | re.M)
    assert found, f"{name} has no snippet section {section!r}"
    return found.group(1)


def doc_block(page: str, index: int) -> str:
    """The ``index``-th (0-based) ```python block of ``docs/<page>``, snippets expanded."""
    text = (DOCS / page).read_text(encoding="utf-8")
    text = SNIPPET.sub(lambda m: snippet(m.group(1), m.group(2)), text)
    return re.findall(r"```python\n(.*?)```", text, re.S)[index]


def _run(code: str, name: str, folder: Path, timeout: float) -> str:
    script = folder / f"{name}.py"
    script.write_text(code, encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         cwd=folder, timeout=timeout)
    assert run.returncode == 0, run.stderr[-3000:]
    return run.stdout


def run_block(index: int, folder: Path, timeout: float = 600) -> str:
    """Run README block ``index`` as a script in ``folder``; its standard output (asserts success)."""
    return _run(python_block(index), f"readme_block_{index}", folder, timeout)


def run_doc_block(page: str, index: int, folder: Path, timeout: float = 600) -> str:
    """Run block ``index`` of ``docs/<page>`` as a script in ``folder``; its standard output
    (asserts success)."""
    return _run(doc_block(page, index), f"{Path(page).stem.replace('-', '_')}_block_{index}", folder, timeout)
