"""Reading an input file once, bounded: a regular file (never a FIFO or a device, which would
block or never end) of at most a given size, judged from its ``stat`` before a byte is read and
again on the open descriptor. The readers of the limits file and of the URDF use it."""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path

from .output import file_kind


def _name(path) -> str:
    """A path for a one-line message (control characters escaped)."""
    text = str(path)
    return text if text.isprintable() else repr(text)[1:-1]


def read_file_bytes(path: str | Path, what: str, limit: int,
                    error: Callable[[str], Exception],
                    too_large: Callable[[int], Exception] | None = None) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them, read once.

    The file is looked at with ``os.stat`` first (missing, not a regular file, too large) and
    opened without blocking, then checked again on the open descriptor, so a FIFO or a device put
    in its place in between is refused instead of read from.

    Args:
        path: the file.
        what: what the file is, for messages ("joint-limits file").
        limit: the largest size accepted, bytes.
        error: ``error(message) -> Exception`` for a refusal.
        too_large: ``too_large(size) -> Exception`` for a file above ``limit`` (by its ``stat``
            or by what it yields), when the caller words that refusal itself.

    Raises:
        whatever ``error`` makes: a missing or unreadable file, not a regular file, too large.
    """
    where = _name(path)

    def oversize(size: int) -> Exception:
        if too_large is not None:
            return too_large(size)
        return error(f"{where}: the {what} is {size} bytes, more than the {limit} bytes "
                     f"allowed; is this the right file?")

    def check(st: os.stat_result) -> None:
        if not stat.S_ISREG(st.st_mode):  # a FIFO or a device is never read from
            kind = file_kind(st)
            kind = "not a regular file" if kind in (None, "not a regular file") else \
                f"{kind}, not a regular file"
            raise error(f"{where}: the {what} is {kind}; give a file")
        if st.st_size > limit:
            raise oversize(st.st_size)

    try:
        check(os.stat(path))
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise error(f"{where}: no such {what}; check the path") from None
    except OSError as exc:
        raise error(f"{where}: cannot read the {what} ({exc.strerror or exc}); "
                    f"check the path and its permissions") from None
    try:
        check(os.fstat(fd))
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, limit + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise error(f"{where}: cannot read the {what} ({exc.strerror or exc}); "
                    f"check the file") from None
    finally:
        os.close(fd)
    if size > limit:
        if too_large is not None:
            raise too_large(size)
        raise error(f"{where}: the {what} grew past the {limit} bytes allowed while it was read")
    return b"".join(chunks)
