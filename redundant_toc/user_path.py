"""A path as the user typed it, with ``~`` and ``~user`` expanded the way a shell does."""

from __future__ import annotations

from pathlib import Path


def expand_user(text: str | Path) -> Path:
    """``text`` as a path, ``~`` or ``~user`` at its start replaced by that home folder.

    A home that cannot be found (no such user, no ``HOME`` and no entry in the password
    database) leaves the path as written, as the shell leaves ``~nosuchuser/p.toml``: the file
    is then looked up under that literal name (and not found), instead of
    :meth:`pathlib.Path.expanduser` raising a RuntimeError.
    """
    path = Path(text)
    try:
        return path.expanduser()
    except RuntimeError:  # "Could not determine home directory."
        return path
