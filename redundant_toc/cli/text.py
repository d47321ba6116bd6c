"""Text for the terminal: numbers, rates, and any user-given text made one printable line."""

from __future__ import annotations

import os
import re


def _fmt_vec(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def _fmt_rate(rate_hz: float) -> str:
    return f"{rate_hz / 1e3:g} kHz" if rate_hz >= 1e3 else f"{rate_hz:.4g} Hz"


# ------------------------------------------------------------------ messages and user text
#: longest message printed whole, characters; a longer one keeps its start and its end
MESSAGE_CHARS = 1000
#: longest user value (a name, a path) printed whole in a summary, characters
SHOWN_CHARS = 200

#: characters that would break a line or reach the terminal as controls: C0 and C1 controls,
#: DEL, line and paragraph separators, zero-width and bidirectional controls, and the surrogates
#: that stand for undecodable bytes of a file name
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069"
                          "\ud800-\udfff]")
_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(match: re.Match) -> str:
    ch = match.group()
    code = ord(ch)
    if ch in _ESCAPES:
        return _ESCAPES[ch]
    if 0xDC80 <= code <= 0xDCFF:  # a byte that was not UTF-8 (surrogateescape)
        return f"\\x{code - 0xDC00:02x}"
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def one_line(text, limit: int = MESSAGE_CHARS) -> str:
    """``text`` as one printable line.

    Newlines, carriage returns and tabs become ``\\n``, ``\\r``, ``\\t``; other control
    characters (terminal escape sequences among them), bidirectional controls and undecodable
    bytes become ``\\xNN`` or ``\\uNNNN``. Beyond ``limit`` characters the middle is cut and
    replaced by ``…(N characters cut)…``.
    """
    text = _UNPRINTABLE.sub(_escape, str(text))
    if len(text) > limit:
        tail = limit // 4
        head = limit - tail
        text = f"{text[:head]}…({len(text) - head - tail} characters cut)…{text[-tail:]}"
    return text


def _text(value) -> str:
    """A user value (a problem's name, a path) for a summary line: one line, at most
    :data:`SHOWN_CHARS` characters."""
    text = one_line(value, limit=10 * SHOWN_CHARS)
    if len(text) > SHOWN_CHARS:
        text = f"{text[:SHOWN_CHARS]}…({len(str(value))} characters)"
    return text


def _os_error(exc: OSError) -> str:
    """An operating-system error as a message: what failed, on which path."""
    why = exc.strerror or type(exc).__name__
    if exc.filename is None:
        return why
    name = exc.filename
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    return f"{name}: {why}" + (f" -> {exc.filename2}" if exc.filename2 is not None else "")
