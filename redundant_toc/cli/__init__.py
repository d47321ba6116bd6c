"""Command line: ``redundant-toc demo | solve | stop | compare | simulate | plot | replay |
optimize | examples | inspect``.

Bad input never shows a traceback: a :class:`RedundantTocError` is printed as one line
(``error: ...``) and the process exits with the error's code (2 bad input, 3 infeasible); an
operating-system error on an input or output is bad input too (exit code 2, with the path); any
other exception is an internal error (one line, exit code 4). Every message goes through
:func:`one_line`: control characters and newlines escaped, very long messages cut.

Output options are checked before any work (:mod:`redundant_toc.output`): a target that is
not a regular file, that is an input of the run (the problem file, its URDF), or whose folder
cannot be written is refused with exit code 2 before the problem is solved. ``--json -`` writes
the JSON to standard output (the human summary then goes to standard error). SIGTERM and SIGHUP
are turned into an exception so that temporary files, staged folders and the live viewer's
server are cleaned up; the exit code is then 128 + the signal number.
"""

from __future__ import annotations

from .run import main

__all__ = ["main"]
