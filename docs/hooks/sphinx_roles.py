"""A griffe extension for the API reference: the docstrings' Sphinx roles as Markdown.

The package's docstrings are Google style (``Args:``, ``Returns:``, ``Raises:``) but name other
objects with Sphinx roles, ``:func:`solve_time_optimal```, ``:class:`~redundant_toc.trajectory.Trajectory```,
and set formulas in ``.. math::`` blocks, which Markdown would print as they are. On the site a
role becomes a code span of its target (``~`` keeps the last component, as in Sphinx) and a
``.. math::`` block a code block. Only the rendering changes; the docstrings stay as written.
mkdocs.yml loads this file (mkdocstrings' ``extensions`` option); it is not a page of the site.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: ``:role:`target``` or ``:role:`~target```
ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|mod|data|exc|obj|const):`(~?)([^`]+)`")
MATH = re.compile(r"^([ \t]*)\.\. math::[ \t]*\n", re.M)


def markdown(text: str) -> str:
    """``text`` with its roles as code spans and its ``.. math::`` lines dropped (the formula,
    indented below them after a blank line, reads as a code block)."""
    text = ROLE.sub(lambda m: f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`", text)
    return MATH.sub(lambda m: f"{m.group(1)}\n", text)


class SphinxRoles(griffe.Extension):
    """Rewrite the docstrings of every object of a loaded package (see the module docstring)."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        stack: list[griffe.Object] = [pkg]
        while stack:
            obj = stack.pop()
            if obj.docstring is not None:
                obj.docstring.value = markdown(obj.docstring.value)
            stack.extend(member for member in obj.members.values() if not member.is_alias)
