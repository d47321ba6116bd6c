"""Progress bars for long work (tqdm), shown on a terminal only.

A bar is drawn on stderr when stderr is a terminal and the CLI's ``--quiet`` is not given; in
scripts, tests and pipes nothing is drawn. tqdm is imported on first use only.
"""

from __future__ import annotations

import sys

_quiet = False


def set_quiet(quiet: bool) -> None:
    """Silence (True) or allow (False) every progress bar of the process."""
    global _quiet
    _quiet = bool(quiet)


def enabled(requested: bool | None = None) -> bool:
    """Whether a bar is drawn: ``requested`` if given, else when stderr is a terminal."""
    if _quiet:
        return False
    if requested is not None:
        return bool(requested)
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def progress_bar(total: int | None, desc: str, unit: str = "it",
                 requested: bool | None = None):
    """A tqdm bar on stderr (disabled, and so silent, unless :func:`enabled`).

    Args:
        total: number of steps, or None when unknown.
        desc: what is being done, e.g. "obstacle constants".
        unit: the unit of a step.
        requested: force it on or off (None: on a terminal only).
    """
    if not enabled(requested):  # nothing to draw: no tqdm import (40 ms) either
        return _Silent()
    from tqdm import tqdm

    # delay: work that ends within half a second draws nothing
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, delay=0.5,
                disable=not enabled(requested), dynamic_ncols=True)


class _Silent:
    """What :func:`progress_bar` returns when nothing is drawn: tqdm's calls, doing nothing."""

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, text: str = "", refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _Silent:
        return self

    def __exit__(self, *exc) -> None:
        pass
