"""Python subprocesses that import nothing from the working folder.

``python -m module`` and ``python -c code`` put the current folder first on ``sys.path``, so a
``tornado.py`` or ``pickle.py`` lying there would run in the subprocess instead of the real one
(multiprocessing's "spawn" starts its workers with ``python -c``, and hands them the parent's
``sys.path``, which holds the working folder when the parent was started with ``python -m``).
The subprocesses of this package are started isolated (``python -I``: no current folder, no
``PYTHON*`` variables) and given the parent's ``sys.path`` without the working folder, plus the
folder that holds this package, so that they import the same ``redundant_toc`` as the parent
(a checkout on ``PYTHONPATH``, an editable install or an installed wheel alike).
"""

from __future__ import annotations

import io
import os
import sys
from multiprocessing import context, popen_spawn_posix, reduction, spawn
from multiprocessing import util as _util
from pathlib import Path
from typing import Any

#: multiprocessing's helpers, private ones among them (typeshed has no stubs for those)
util: Any = _util

#: interpreter flags the isolated child gets instead (``-I`` implies ``-E``, ``-s`` and ``-P``)
_PATH_FLAGS = ("-I", "-E", "-s", "-P")
#: this interpreter's flags as a child gets them (:func:`_start_resource_tracker` replaces the
#: name in ``multiprocessing.util`` for a moment)
_interpreter_flags = util._args_from_interpreter_flags


def package_root() -> str:
    """The folder that holds the imported ``redundant_toc`` package."""
    return str(Path(__file__).resolve().parent.parent)


def child_sys_path() -> list[str]:
    """This process's ``sys.path`` without the working folder (``""`` or its absolute path),
    with :func:`package_root` at the end if it is not on it (an editable install finds the
    package through an import hook instead)."""
    cwd = os.path.realpath(os.getcwd())
    path = [entry for entry in sys.path
            if entry and os.path.realpath(entry) != cwd]
    root = package_root()
    if root not in path:
        path.append(root)
    return path


def _flags() -> list[str]:
    """This interpreter's flags (warnings, -X options, optimization) for a child, isolated."""
    return ["-I"] + [flag for flag in _interpreter_flags()
                     if flag not in _PATH_FLAGS]


def _with_path(code: str) -> str:
    """``code`` run after ``sys.path`` is set to :func:`child_sys_path`."""
    return f"import sys; sys.path[:] = {child_sys_path()!r}\n{code}"


def python_module_command(module: str, *args: str, unbuffered: bool = False) -> list[str]:
    """The command line that runs ``python -m module args`` isolated from the working folder."""
    code = _with_path(f"import runpy; runpy.run_module({module!r}, run_name='__main__', "
                      "alter_sys=True)")
    return [sys.executable, *_flags(), *(["-u"] if unbuffered else []), "-c", code, *args]


def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (one per process; it unlinks the pool's
    semaphores) isolated too, unless it runs: it is a ``python -c`` of its own, started with
    the flags ``util._args_from_interpreter_flags`` gives, which are made :func:`_flags` for
    that one call."""
    from multiprocessing import resource_tracker

    given = util._args_from_interpreter_flags
    util._args_from_interpreter_flags = _flags
    try:
        resource_tracker.ensure_running()
    finally:
        util._args_from_interpreter_flags = given


class _IsolatedPopen(popen_spawn_posix.Popen):
    """multiprocessing's spawn start, with the child isolated: ``python -I``, and the parent's
    ``sys.path`` without the working folder (:func:`child_sys_path`). The body is
    ``popen_spawn_posix.Popen._launch`` of CPython 3.10-3.13 with those two changes."""

    def _launch(self, process_obj):  # untyped: the base class's private fields
        from multiprocessing import resource_tracker

        _start_resource_tracker()
        tracker_fd = resource_tracker.getfd()
        self._fds.append(tracker_fd)
        prep_data = spawn.get_preparation_data(process_obj._name)
        prep_data["sys_path"] = child_sys_path()
        fp = io.BytesIO()
        context.set_spawning_popen(self)
        try:
            reduction.dump(prep_data, fp)
            reduction.dump(process_obj, fp)
        finally:
            context.set_spawning_popen(None)

        parent_r = child_w = child_r = parent_w = None
        try:
            parent_r, child_w = os.pipe()
            child_r, parent_w = os.pipe()
            prog = (f"from multiprocessing.spawn import spawn_main; "
                    f"spawn_main(tracker_fd={tracker_fd}, pipe_handle={child_r})")
            cmd = [spawn.get_executable(), *_flags(), "-c", prog, "--multiprocessing-fork"]
            self._fds.extend([child_r, child_w])
            self.pid = util.spawnv_passfds(spawn.get_executable(), cmd, self._fds)
            self.sentinel = parent_r
            with open(parent_w, "wb", closefd=False) as f:
                f.write(fp.getbuffer())
        finally:
            self.finalizer = util.Finalize(
                self, util.close_fds, [fd for fd in (parent_r, parent_w) if fd is not None])
            for fd in (child_r, child_w):
                if fd is not None:
                    os.close(fd)


class _IsolatedProcess(context.SpawnProcess):
    _start_method = "spawn"

    @staticmethod
    def _Popen(process_obj):
        return _IsolatedPopen(process_obj)


class IsolatedSpawnContext(context.SpawnContext):
    """The "spawn" start method with children isolated from the working folder
    (:class:`_IsolatedPopen`); for ``ProcessPoolExecutor(mp_context=...)``."""

    Process = _IsolatedProcess

    def __init__(self) -> None:
        super().__init__()
        _start_resource_tracker()  # before the pool's queues register their semaphores
