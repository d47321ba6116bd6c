"""Reading a problem file: its path (or a shipped example's name), at most
:data:`MAX_FILE_BYTES` of UTF-8 TOML nested at most :data:`MAX_NESTING` deep.
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ...errors import ProblemFileError
from ...resources import examples_dir
from ...user_path import expand_user
from .checks import _show


def _stat_input(path: Path, text: str) -> os.stat_result | None:
    """``os.stat`` of a problem file (symlinks followed), None if nothing is there.

    Raises:
        ProblemFileError: the file system refuses to look (no permission on a folder above it,
            a name too long, a symbolic-link loop).
    """
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:
        raise ProblemFileError(
            f"problem file {_show(text)}: cannot read: {exc.strerror or exc}"
        ) from None


def resolve_problem_path(name_or_path: str | Path) -> Path:
    """A problem file path, or the name of a shipped example (``example1``).

    Raises:
        ProblemFileError: neither is there; the path is a folder, a device, a FIFO or a socket
            (which would block or never end); the file system refuses to look.
    """
    from ...output import file_kind

    text = str(name_or_path)
    path = expand_user(text)
    st = _stat_input(path, text) if text else None
    if st is not None and stat.S_ISREG(st.st_mode):
        return path
    if text and "/" not in text:
        shipped = examples_dir() / (text if text.endswith(".toml") else f"{text}.toml")
        shipped_st = _stat_input(shipped, text)
        if shipped_st is not None and stat.S_ISREG(shipped_st.st_mode):
            return shipped
    if st is not None:
        raise ProblemFileError(
            f"problem file {_show(text)} is {file_kind(st)}, not a regular file; give a .toml file"
        )
    names = ", ".join(sorted(p.stem for p in examples_dir().glob("*.toml")))
    raise ProblemFileError(
        f"problem file {_show(text)} not found (shipped examples: {names or 'none'})"
    )


#: largest problem file read, bytes (the shipped ones are under 2 kB; 1 MiB holds some 30000
#: joint waypoints)
MAX_FILE_BYTES = 1 << 20
#: deepest nesting of arrays and tables (a problem file needs 4: [path] waypoints [[...]])
MAX_NESTING = 16


def _nesting(data) -> int:
    """Deepest nesting of lists and dicts in ``data`` (a parsed TOML document), iteratively."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth <= MAX_NESTING:
            children = value.values() if isinstance(value, dict) else value
            stack.extend((v, depth + 1) for v in children if isinstance(v, (dict, list)))
    return deepest


def _parse(path: Path, raw: bytes) -> dict:
    """Decode and parse a problem file's bytes.

    Raises:
        ProblemFileError: not UTF-8, not valid TOML, nested too deeply, an integer with more
            digits than Python converts.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); save "
            f"it as UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        data = None
    except ValueError as exc:  # an integer beyond Python's int/str conversion limit
        digits = "digits" in str(exc)
        raise ProblemFileError(
            f"{path}: " + ("an integer has more digits than can be read (4300); write numbers "
                           "with at most 17 significant digits" if digits else
                           f"a value cannot be read: {exc}")
        ) from None
    if data is None or _nesting(data) > MAX_NESTING:
        raise ProblemFileError(
            f"{path}: arrays or tables nested more than {MAX_NESTING} deep; a problem file needs "
            f"at most 4 levels (a list of waypoints)"
        )
    return data


def _read_regular(path: Path) -> bytes:
    """At most :data:`MAX_FILE_BYTES` + 1 bytes of the regular file ``path``, read once.

    The file is opened without blocking and checked again on the open descriptor, so a FIFO or
    a device put in its place after :func:`resolve_problem_path` looked is refused, not waited
    on.

    Raises:
        ProblemFileError: it cannot be opened or read, or it is not a regular file (any more).
    """
    from ...output import file_kind

    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as handle:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ProblemFileError(f"problem file {_show(str(path))} is {file_kind(st)}, not a "
                                   f"regular file; give a .toml file")
        try:
            return handle.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise ProblemFileError(f"{path}: cannot read: {exc.strerror or exc}") from None


def read_problem_file(name_or_path: str | Path) -> tuple[dict, Path]:
    """The parsed TOML of a problem file (or a shipped example by name) and its resolved path.

    Raises:
        ProblemFileError: the file is missing, not a regular file, unreadable, too large, not
            UTF-8, not valid TOML or nested too deeply.
    """
    path = resolve_problem_path(name_or_path)
    raw = _read_regular(path)
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemFileError(
            f"{path}: larger than {MAX_FILE_BYTES // 1024} KiB; a problem file is a few hundred "
            f"bytes of TOML"
        )
    return _parse(path, raw), path.resolve()
