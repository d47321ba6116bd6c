"""The documentation site builds with every warning an error, and the links of the README resolve.

``python -m mkdocs build --strict`` (mkdocs.yml) fails on a broken link or anchor between the
pages, a page left out of the nav, a missing snippet of the README or the changelog, an API
reference cross-reference that does not resolve and a docstring griffe cannot read. The README is
not part of the site: its relative links are checked here.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import redundant_toc

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parent.parent

#: a Markdown link or image ``[text](target)`` / ``![alt](target "title")``
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once from the repository root into a temporary folder."""
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, (
        "mkdocs build --strict failed (pip install -e \".[docs]\" installs the tools):\n"
        + run.stderr[-5000:])
    assert "WARNING" not in run.stderr, run.stderr[-5000:]
    return out


def test_the_site_builds_strict_with_the_api_reference_and_the_catalogue(site):
    solver = (site / "reference" / "solver" / "index.html").read_text(encoding="utf-8")
    assert 'id="redundant_toc.solver.time_optimal"' in solver
    pipeline = (site / "reference" / "pipeline" / "index.html").read_text(encoding="utf-8")
    assert 'id="redundant_toc.pipeline.solve"' in pipeline
    # the reference index links every public name to where it is documented
    index = (site / "reference" / "index.html").read_text(encoding="utf-8")
    assert 'href="solver/#redundant_toc.solver.time_optimal"' in index
    assert 'href="pipeline/#redundant_toc.pipeline.solve"' in index
    catalogue = (site / "errors" / "index.html").read_text(encoding="utf-8")
    assert "BoundarySpeedError" in catalogue and 'id="catalogue"' in catalogue


def test_the_site_includes_the_readme_and_the_changelog_instead_of_copies(site):
    home = (site / "index.html").read_text(encoding="utf-8")
    assert "Two commands" in home and "What the demo prints" in home
    api = (site / "python-api" / "index.html").read_text(encoding="utf-8")
    assert "three_link_planar" in api          # the README's first block, included
    changelog = (site / "changelog" / "index.html").read_text(encoding="utf-8")
    assert "Unreleased" in changelog
    for page in (home, api, changelog):
        assert "--8&lt;--" not in page and "--8<--" not in page    # every snippet expanded


def test_the_api_reference_lists_every_public_name():
    """docs/reference/index.md names each entry of ``redundant_toc.__all__`` with the module
    that defines it (the build checks that the cross-reference resolves)."""
    text = (REPO / "docs" / "reference" / "index.md").read_text(encoding="utf-8")
    exports = redundant_toc._EXPORTS
    assert set(exports) | {"__version__"} == set(redundant_toc.__all__)
    missing = [name for name, module in exports.items()
               if f"[`{name}`][redundant_toc.{module}.{name}]" not in text]
    assert not missing, f"docs/reference/index.md does not list {missing}"


def relative_links(path: Path) -> list[str]:
    """The link targets of a Markdown file that are neither URLs nor anchors of the page itself,
    outside fenced code blocks."""
    text = re.sub(r"^```.*?^```", "", path.read_text(encoding="utf-8"), flags=re.S | re.M)
    targets = [m.group(1) for m in LINK.finditer(text)]
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t) and not t.startswith("#")]


def test_every_relative_link_of_the_readme_resolves():
    links = relative_links(REPO / "README.md")
    assert "docs/python-api.md" in links and "docs/index.md" in links   # the parser sees them
    broken = [t for t in links if not (REPO / t.split("#")[0]).exists()]
    assert not broken, f"README.md links to missing files: {broken}"


def test_every_relative_link_of_the_pages_resolves():
    """mkdocs checks the links between pages; this also sees a page outside the nav and a link
    that leaves docs/ (which works on GitHub but not on the site)."""
    docs = REPO / "docs"
    broken = []
    for page in sorted(docs.rglob("*.md")):
        for target in relative_links(page):
            resolved = (page.parent / target.split("#")[0]).resolve()
            if not resolved.exists() or docs.resolve() not in resolved.parents:
                broken.append(f"{page.relative_to(REPO)}: {target}")
    assert not broken, broken


def test_the_test_extra_installs_the_docs_extra():
    """The README's test line installs the test extra: it must bring the tools this file runs."""
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert extras["docs"] and set(extras["docs"]) <= set(extras["test"])
