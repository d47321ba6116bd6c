"""What native libraries print: urdfdom (inside Pinocchio) writes its errors on file descriptor
2, past Python's ``sys.stderr``; capturing it lets the package fold those lines into its own
one-line errors.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def captured_stderr_fd() -> Iterator[list[str]]:
    """Send file descriptor 2 (where urdfdom's C++ code prints) into a temporary file.

    Yields a list that holds the captured lines once the block has ended; Python's own
    ``sys.stderr`` is flushed first so nothing of ours lands in the capture.
    """
    lines: list[str] = []
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 at all (a daemon): nothing to capture
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        try:
            os.dup2(tmp.fileno(), 2)
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())
