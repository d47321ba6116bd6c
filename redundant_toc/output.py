"""Writing output files: checked before any work, and written all or nothing, inputs never touched.

* :func:`check_output_file` and :func:`check_output_folder` refuse an output path before the run
  does any work: a target that is not a regular file (a folder, a character or block device, a
  FIFO, a socket), a target that is one of the run's own inputs (the problem file, the URDF, the
  joint-limits file) or its standard output, a path whose folder cannot be created or written, a
  name too long for the file system. ``-`` is standard output where the option allows it
  (``--json -``). The :class:`OutputTarget` keeps the inputs it was checked against.
* :class:`OutputSet` is the one way files are written: every output of a command is written
  whole into a hidden temporary file beside its target and flushed to disk; only when all are
  written is every target checked again (still a regular file or absent, still leading where it
  led at the check, still none of the run's inputs: a symbolic link to an input swapped in
  meanwhile is refused) and every file renamed into place, with SIGINT, SIGTERM and SIGHUP held
  off. A failure before that (a full disk, no permission, an interruption) removes every
  temporary file and replaces no target. New files take the mode (and, where allowed, the
  owner) of the files they replace; a symbolic link is followed (the file it points to is
  replaced, the link stays).
* :func:`write_atomic`, :func:`write_json` and :func:`staged_folder` (``plot --out DIR``,
  ``demo``: files written into a hidden temporary folder) join the active set, or make a set of
  their own committed at once.

Missing parent folders of a target are created (like ``mkdir -p``) and removed again if the set
is discarded; the command line checks beforehand that they can be, and says in its summary which
folder it created.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import shutil
import signal
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import OutputError

#: the output name that means standard output (where an option allows it)
STDOUT = "-"

#: longest path quoted whole in a message; longer ones are cut with their length
_MESSAGE_PATH_CHARS = 200

#: signals held off while a staged set of files is moved into place
_HELD_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                      if hasattr(signal, name))


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def _quote(path) -> str:
    """A path for a message, cut to its first characters if very long."""
    text = str(path)
    if len(text) <= _MESSAGE_PATH_CHARS:
        return text
    return f"{text[:_MESSAGE_PATH_CHARS]}…({len(text)} characters)"


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def file_kind(st: os.stat_result) -> str | None:
    """What a file system entry is when it is not a regular file (None for a regular file)."""
    mode = st.st_mode
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return None if stat.S_ISREG(mode) else "not a regular file"


def _stat(path: Path, given) -> os.stat_result | None:
    """``os.stat`` (symlinks followed), None if nothing is there.

    Raises:
        OutputError: a file stands where a folder of ``path`` should be, a symbolic-link loop,
            a name too long, no permission to look.
    """
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        for parent in path.parents:
            with contextlib.suppress(OSError):
                st = os.stat(parent)
                if not stat.S_ISDIR(st.st_mode):
                    raise OutputError(
                        f"cannot write {_quote(given)}: {_quote(parent)} is "
                        f"{file_kind(st) or 'a file'}, not a folder; choose another path"
                    ) from None
        raise OutputError(f"cannot write {_quote(given)}: a file is in the way of its folder; "
                          f"choose another path") from None
    except OSError as exc:
        raise OutputError(
            f"cannot write {_quote(given)}: {_why(exc)}; choose another path"
        ) from None


def _existing_folder(folder: Path, given) -> tuple[Path, Path | None]:
    """The nearest existing folder at or above ``folder``, and the topmost one to create.

    Raises:
        OutputError: something other than a folder is in the way.
    """
    missing = None
    for candidate in (folder, *folder.parents):
        st = _stat(candidate, given)
        if st is None:
            missing = candidate
            continue
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(
                f"cannot write {_quote(given)}: {_quote(candidate)} is "
                f"{file_kind(st) or 'a file'}, not a folder; choose another path"
            )
        return candidate, missing
    raise OutputError(f"cannot write {_quote(given)}: no folder of it exists")  # pragma: no cover


def _probe(folder: Path, given) -> None:
    """Refuse ``folder`` unless a file can be created in it (created and removed at once)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".redundant_toc.", suffix=".probe", dir=folder)
    except OSError as exc:
        raise OutputError(
            f"cannot write {_quote(given)}: cannot create files in {_quote(folder)} "
            f"({_why(exc)}); choose another path"
        ) from None
    os.close(fd)
    os.unlink(probe)


def _same_file(a: os.stat_result, b: os.stat_result) -> bool:
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


@dataclass(frozen=True)
class OutputTarget:
    """An output path, checked before any work.

    Attributes:
        option: the command-line option that named it (``"--json"``), for messages.
        given: the path as given.
        path: where it is written: absolute, symbolic links followed; None for standard output.
        creates: the topmost missing folder that writing it creates, or None.
        inputs: the run's input files it was checked against, as (label, path); the write
            checks them again when it renames its file into place (:class:`OutputSet`).
    """

    option: str
    given: str
    path: Path | None
    creates: Path | None = None
    inputs: tuple[tuple[str, Path | None], ...] = ()

    @property
    def is_stdout(self) -> bool:
        return self.path is None

    def note(self) -> str:
        """For a summary: `` (created folder X)`` when writing it creates folder X (`` (created)``
        for a new ``--out`` folder itself), else empty."""
        if self.creates is None:
            return ""
        return " (created)" if self.creates == self.path else f" (created folder {self.creates})"


def _check_not_inputs(path: Path, given, option: str, inputs) -> None:
    st = _stat(path, given)
    for label, source in inputs:
        if source is None:
            continue
        try:
            other = os.stat(source)
        except OSError:
            continue
        if st is not None and _same_file(st, other):
            raise OutputError(
                f"cannot write {_quote(given)}: it is {label} {_quote(source)}, an input of this "
                f"run; give {option} another name"
            )


def check_output_file(
    given: str | Path,
    option: str,
    inputs: Sequence[tuple[str, Path | None]] = (),
    stdout: bool = False,
) -> OutputTarget:
    """Check an output file before any work is done.

    Args:
        given: the path as given on the command line.
        option: the option that named it, e.g. ``"--json"`` (for messages).
        inputs: the run's input files as (label, path), e.g. ``("the problem file", p)``; an
            output that is one of them is refused.
        stdout: whether ``-`` means standard output for this option.

    Returns:
        The checked target.

    Raises:
        OutputError: the path is empty; is ``-`` where standard output is not offered; is or
            resolves to something other than a regular file (a folder, a device, a FIFO, a
            socket); is one of ``inputs`` or this process's standard output or error; sits
            below a file; or its folder cannot be created or written (permissions, a read-only
            or virtual file system, a name too long).
    """
    text = str(given)
    if not text:
        raise OutputError(f"{option} needs a file name; got an empty one")
    if text == STDOUT:
        if stdout:
            return OutputTarget(option, text, None)
        raise OutputError(
            f"cannot write {option} -: standard output is offered for --json only; give a file "
            f"name (./- for a file named '-')"
        )
    path = Path(os.path.abspath(text))
    st = _stat(path, text)
    hint = " or - for standard output" if stdout else ""
    creates = None
    if st is not None:
        kind = file_kind(st)
        if kind is not None:
            raise OutputError(
                f"cannot write {_quote(text)}: it is {kind}, not a regular file; give {option} "
                f"a file name{hint}"
            )
        for fd, name in ((1, "standard output"), (2, "standard error")):
            with contextlib.suppress(OSError):
                if _same_file(st, os.fstat(fd)):
                    raise OutputError(
                        f"cannot write {_quote(text)}: it is this command's {name}; give "
                        f"{option} another name{hint}"
                    )
        real = Path(os.path.realpath(path))
        folder = real.parent
    else:
        real = Path(os.path.realpath(path))  # a dangling link: the file it points to
        folder, creates = _existing_folder(real.parent, text)
    _check_not_inputs(path, text, option, inputs)
    _probe(folder, text)
    return OutputTarget(option, text, real, creates, tuple(inputs))


def check_output_folder(
    given: str | Path,
    option: str,
    inputs: Sequence[tuple[str, Path | None]] = (),
    files: Sequence[str] = (),
) -> OutputTarget:
    """Check an output folder (``--out DIR``) and the files to be written into it.

    Args:
        given: the folder as given; created (with its parents) if missing.
        option: the option that named it (for messages).
        inputs: the run's input files as (label, path); no file to be written may be one.
        files: the names of the files to be written into it.

    Returns:
        The checked target (``creates`` is the topmost folder to create, if any).

    Raises:
        OutputError: the path is empty or ``-``; it is something other than a folder; a
            file or folder above it is in the way; it (or the folder it is to be created in)
            cannot be written; one of ``files`` exists there as something other than a regular
            file, or is one of ``inputs``.
    """
    text = str(given)
    if not text or text == STDOUT:
        raise OutputError(f"{option} needs a folder name; got {text!r}")
    path = Path(os.path.abspath(text))
    st = _stat(path, text)
    if st is not None:
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(
                f"cannot write into {_quote(text)}: it is {file_kind(st) or 'a file'}; {option} "
                f"takes a folder"
            )
        real = Path(os.path.realpath(path))
        _probe(real, text)
        for name in files:
            entry = real / name
            entry_st = _stat(entry, entry)
            if entry_st is not None and file_kind(entry_st) is not None:
                raise OutputError(
                    f"cannot write {_quote(path / name)}: it is {file_kind(entry_st)}, not a "
                    f"regular file; move it away or give {option} another folder"
                )
            _check_not_inputs(entry, path / name, option, inputs)
        return OutputTarget(option, text, real, inputs=tuple(inputs))
    real = Path(os.path.realpath(path))
    folder, creates = _existing_folder(real, text)
    _probe(folder, text)
    return OutputTarget(option, text, real, creates, tuple(inputs))


def check_distinct(targets: Sequence[OutputTarget | None]) -> None:
    """Refuse two output options that name the same file.

    Raises:
        OutputError: two targets resolve to the same path.
    """
    seen: dict[Path, OutputTarget] = {}
    for target in targets:
        if target is None or target.path is None:
            continue
        if target.path in seen:
            raise OutputError(
                f"{seen[target.path].option} and {target.option} both name "
                f"{_quote(target.given)}; give them different files"
            )
        seen[target.path] = target


def _take_mode(tmp: Path, st: os.stat_result | None) -> None:
    """Give ``tmp`` the mode (and owner, where allowed) of the file it replaces, or the usual
    mode of a new file (mkstemp makes 0600)."""
    if st is None:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        return
    if (st.st_uid, st.st_gid) != (os.geteuid(), os.getegid()):
        with contextlib.suppress(OSError):  # only root may give a file away
            os.chown(tmp, st.st_uid, st.st_gid)
    os.chmod(tmp, stat.S_IMODE(st.st_mode))


def _fsync(path: Path) -> None:
    """Flush a finished temporary file to disk (before a rename makes it visible)."""
    with open(path, "rb+") as handle:
        os.fsync(handle.fileno())


def _remove(path: Path) -> None:
    """Remove a temporary file or folder, if it is still there."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _remove_created(top: Path | None, bottom: Path) -> None:
    """Remove the empty folders from ``bottom`` up to ``top`` (those created for a set)."""
    if top is None:
        return
    for folder in (bottom, *bottom.parents):
        with contextlib.suppress(OSError):
            folder.rmdir()
        if folder == top:
            return


@dataclass(frozen=True)
class _Staged:
    """A finished temporary file (or new folder) waiting to be renamed onto its target.

    Attributes:
        tmp: the hidden temporary file (folder), in the folder of ``real``.
        path: the target, absolute, as given (symbolic links not followed).
        given: the target as given, for messages.
        option: the option that named it, for messages.
        real: where ``path`` led when the temporary file was made; the rename goes there.
        folder: ``tmp`` is a new output folder, renamed whole onto an absent ``path``.
    """

    tmp: Path
    path: Path
    given: str
    option: str
    real: Path
    folder: bool = False


def _target_parts(target: OutputTarget | str | Path) -> tuple[Path, str, str, Path | None, tuple]:
    """(absolute path, text for messages, option, checked real path or None, inputs)."""
    if isinstance(target, OutputTarget):
        if target.is_stdout:
            raise ValueError("standard output is written with write_json or write_stdout")
        return (Path(os.path.abspath(target.given)), target.given, target.option, target.path,
                target.inputs)
    return Path(os.path.abspath(target)), str(target), "the output", None, ()


class OutputSet:
    """The output files of one command, written all or nothing.

    Every file is first written whole into a hidden temporary file (``.<name>.<random>.tmp``)
    in the folder of the file it replaces (a symbolic link's target; the link stays) and flushed
    to disk; when the ``with`` block ends without an error, every target is checked again (still
    a regular file or absent, still leading where it led when it was checked, still none of the
    run's inputs) and only then are all the temporary files renamed into place, with SIGINT,
    SIGTERM and SIGHUP held off until the last one is. An error, a full disk or an interruption
    before that (in the block or in a check) removes every temporary file and every folder
    created for them: no target is replaced. Text for standard output (``--json -``) is written
    after the files. A new file takes the mode (and, where allowed, the owner) of the one it
    replaces.

    While the block runs, the set is the active one: :func:`write_atomic`, :func:`write_json`
    and :func:`staged_folder` (and so every writer of the package: trajectories, figures, the
    replay page) join it instead of committing on their own.

    Args:
        targets: the checked output targets of the command (None entries are skipped); the
            inputs they were checked against (:attr:`OutputTarget.inputs`) are checked again
            at the rename, for them and for every other file the set writes.

    Raises:
        OutputError: (when the block ends) a target became something other than a regular file,
            leads elsewhere than when it was checked, or is one of the run's inputs; a rename
            failed (the files renamed before it stay: the file system has no rename of several
            files at once).
    """

    def __init__(self, targets: Sequence[OutputTarget | None] = ()) -> None:
        self.inputs: list[tuple[str, Path | None]] = []
        for target in targets:
            if target is not None:
                self._add_inputs(target.inputs)
        self._staged: list[_Staged] = []
        self._stdout: list[str] = []
        self._temporary: list[Path] = []  # every temporary file and folder made, for a discard
        self._stages: list[Path] = []  # staging folders, emptied by the renames
        self._created: list[tuple[Path | None, Path]] = []
        self._token: contextvars.Token | None = None

    def __enter__(self) -> OutputSet:
        self._token = _ACTIVE.set(self)
        return self

    def __exit__(self, kind, exc, tb) -> None:
        assert self._token is not None
        _ACTIVE.reset(self._token)
        self._token = None
        if kind is None:
            self.commit()
        else:
            self.discard()

    # ------------------------------------------------------------------ writing
    def _add_inputs(self, inputs) -> None:
        for entry in inputs:
            if entry not in self.inputs:
                self.inputs.append(entry)

    def _check(self, path: Path, given: str, option: str, expected: Path | None
               ) -> tuple[Path, os.stat_result | None]:
        """Where ``path`` leads now, and its stat (None: absent).

        Raises:
            OutputError: it is not a regular file, leads elsewhere than ``expected``, or is one
                of the run's inputs.
        """
        st = _stat(path, given)
        if st is not None and file_kind(st) is not None:
            raise OutputError(f"cannot write {_quote(given)}: it is {file_kind(st)}, not a "
                              f"regular file; give {option} a file name")
        _check_not_inputs(path, given, option, self.inputs)
        real = Path(os.path.realpath(path))
        if expected is not None and real != expected:
            raise OutputError(
                f"cannot write {_quote(given)}: it changed while the command ran (it now leads "
                f"to {_quote(real)}, not {_quote(expected)}); nothing was written, run it again"
            )
        return real, st

    def _make_folder(self, folder: Path, given: str) -> None:
        """Create ``folder`` with its missing parents, remembering them for a discard."""
        _, top = _existing_folder(folder, given)
        if top is not None:
            self._created.append((top, folder))
        folder.mkdir(parents=True, exist_ok=True)

    def write(self, target: OutputTarget | str | Path, write: Callable[[Path], object]) -> Path:
        """Write a file of the set: ``write(tmp_path)`` fills the temporary file beside it.

        Args:
            target: a checked :class:`OutputTarget` (its inputs join the set's), or a path
                (checked against the inputs of the set's targets only: a bare path outside a
                set of targets carries no inputs).
            write: writes the whole file to the path it is given.

        Returns:
            The target's path as given.

        Raises:
            OutputError: the target is not a regular file, leads elsewhere than when it was
                checked, is an input of the run, its folder cannot be created, or the file
                cannot be written (permissions, disk full); nothing of the set is committed then
                (the ``with`` block ends with the error).
        """
        path, given, option, expected, inputs = _target_parts(target)
        self._add_inputs(inputs)
        real, _ = self._check(path, given, option, expected)
        try:
            self._make_folder(real.parent, given)
            fd, name = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp", dir=real.parent)
        except OSError as exc:
            raise OutputError(f"cannot write {_quote(given)}: {_why(exc)}; choose another "
                              f"path") from None
        os.close(fd)
        tmp = Path(name)
        self._temporary.append(tmp)
        try:
            write(tmp)
            _fsync(tmp)
        except OSError as exc:
            raise OutputError(f"cannot write {_quote(given)}: {_why(exc)}; choose another "
                              f"path") from None
        self._staged.append(_Staged(tmp, path, given, option, real))
        return Path(given)

    def write_text(self, target: OutputTarget | str | Path, text: str) -> Path:
        """Write ``text`` (UTF-8) as a file of the set (see :meth:`write`)."""
        return self.write(target, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def write_stdout(self, text: str) -> None:
        """Write ``text`` to standard output once the set's files are in place."""
        self._stdout.append(text)

    # ------------------------------------------------------------------ folders
    def stage_folder(self, out_dir: str | Path) -> tuple[Path, bool]:
        """A hidden temporary folder for files that go into ``out_dir`` (see
        :func:`staged_folder`), and whether ``out_dir`` is new (then the temporary folder is
        renamed onto it whole).

        Raises:
            OutputError: ``out_dir`` is not a folder, or it (or its parent) cannot be written.
        """
        given = Path(out_dir)
        out = Path(os.path.realpath(given))
        st = _stat(out, given)
        if st is not None and not stat.S_ISDIR(st.st_mode):
            raise OutputError(f"cannot write into {_quote(given)}: it is "
                              f"{file_kind(st) or 'a file'}; give a folder")
        fresh = st is None
        try:
            if fresh:
                self._make_folder(out.parent, str(given))
            prefix = f".{out.name}." if fresh else ".redundant_toc."
            stage = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp",
                                          dir=out.parent if fresh else out))
        except OSError as exc:
            raise OutputError(f"cannot write into {_quote(given)}: {_why(exc)}; choose another "
                              f"folder") from None
        self._temporary.append(stage)
        return stage, fresh

    def add_stage(self, stage: Path, out_dir: str | Path, fresh: bool) -> None:
        """Commit the files of a staging folder with the set: the folder renamed onto a new
        ``out_dir``, or each file into an existing one.

        Raises:
            OutputError: a file cannot be moved beside a target on another disk (a symbolic
                link's).
        """
        given = str(out_dir)
        out = Path(os.path.abspath(out_dir))
        if fresh:
            self._staged.append(_Staged(stage, out, given, "the output folder",
                                        Path(os.path.realpath(out)), folder=True))
            return
        self._stages.append(stage)
        for entry in sorted(stage.iterdir()):
            path = out / entry.name
            real, _ = self._check(path, str(path), "the output folder", None)
            tmp = entry
            if real.parent != stage.parent:  # a link out of the folder: stage it beside its target
                tmp = self._copy_beside(entry, real, str(path))
            self._staged.append(_Staged(tmp, path, str(path), "the output folder", real))

    def _copy_beside(self, src: Path, real: Path, given: str) -> Path:
        try:
            fd, name = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp", dir=real.parent)
            os.close(fd)
            self._temporary.append(Path(name))
            shutil.copyfile(src, name)
            _fsync(Path(name))
        except OSError as exc:
            raise OutputError(f"cannot write {_quote(given)}: {_why(exc)}; choose another "
                              f"path") from None
        src.unlink()
        return Path(name)

    # ------------------------------------------------------------------ the end
    def _recheck(self, item: _Staged) -> os.stat_result | None:
        """Check a target again just before the renames (see :meth:`_check`).

        Raises:
            OutputError: it changed or is an input; a new folder's path is taken meanwhile.
        """
        if not item.folder:
            return self._check(item.path, item.given, item.option, item.real)[1]
        if os.path.lexists(item.path):
            raise OutputError(f"cannot write into {_quote(item.given)}: it appeared while the "
                              f"command ran; nothing was written, run it again")
        return None

    def commit(self) -> None:
        """Check every target again and rename every file into place (see the class).

        Raises:
            OutputError: a target changed or a rename failed; nothing is renamed after a
                failed check, every temporary file is removed.
        """
        try:
            modes = [self._recheck(item) for item in self._staged]
            for item, st in zip(self._staged, modes):
                if item.folder:
                    umask = os.umask(0)
                    os.umask(umask)
                    os.chmod(item.tmp, 0o777 & ~umask)
                else:
                    _take_mode(item.tmp, st)
            with signals_held():
                for item in self._staged:
                    try:  # (a folder is renamed onto an absent or empty one only)
                        move = os.rename if item.folder else os.replace
                        move(item.tmp, item.real)
                    except OSError as exc:
                        raise OutputError(f"cannot write {_quote(item.given)}: {_why(exc)}; "
                                          f"choose another path") from None
        except BaseException:
            self.discard()
            raise
        for stage in self._stages:
            with contextlib.suppress(OSError):
                stage.rmdir()
        self._staged, self._temporary, self._created = [], [], []
        text, self._stdout = "".join(self._stdout), []
        if text:
            write_stdout(text)

    def discard(self) -> None:
        """Remove every temporary file and folder of the set and the folders created for them;
        no target is touched."""
        for tmp in reversed(self._temporary):
            _remove(tmp)
        for top, bottom in reversed(self._created):
            _remove_created(top, bottom)
        self._staged, self._temporary, self._stages, self._created = [], [], [], []
        self._stdout = []


#: the set of outputs being written (None: each write is a set of its own, committed at once)
_ACTIVE: contextvars.ContextVar[OutputSet | None] = contextvars.ContextVar(
    "redundant_toc_outputs", default=None)


@contextlib.contextmanager
def _joined() -> Iterator[OutputSet]:
    """The active :class:`OutputSet`, or a new one committed when the block ends."""
    active = _ACTIVE.get()
    if active is not None:
        yield active
        return
    with OutputSet() as outputs:
        yield outputs


def write_atomic(path: str | Path | OutputTarget, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp_path)`` and rename the temporary file onto ``path``.

    The file is one of the active :class:`OutputSet` (committed with the others when its block
    ends), or a set of its own committed at once: the temporary file is hidden
    (``.<name>.<random>.tmp``) in the folder of the file replaced (a symbolic link's target;
    the link stays), flushed to disk before the rename, and removed if ``write`` fails or the run
    is interrupted; a killed process can leave only such a hidden file, never a partial file
    under the target name. The new file takes the mode of the one it replaces. Missing parent
    folders are created.

    Returns:
        ``path`` as given.

    Raises:
        OutputError: the target is not a regular file (a folder, a device, a FIFO, a socket),
            is an input of the run, its folder cannot be created (a file in the way), or the file
            cannot be written (permissions, disk full).
    """
    with _joined() as outputs:
        return outputs.write(path, write)


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it.

    Raises:
        OutputError: standard output cannot take it (disk full, closed); a reader that closed
            its end early (``| head``) raises BrokenPipeError as usual.
    """
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write to standard output: {_why(exc)}") from None


def write_json(path: str | Path | OutputTarget, data: dict) -> Path:
    """Write ``data`` as indented JSON, atomically (with the active :class:`OutputSet`, if any);
    ``-`` (or a standard-output target) writes it to standard output, after the set's files."""
    text = json.dumps(data, indent=2, default=_jsonable, allow_nan=False) + "\n"
    if isinstance(path, OutputTarget) and path.is_stdout or str(path) == STDOUT:
        active = _ACTIVE.get()
        if active is None:
            write_stdout(text)
        else:
            active.write_stdout(text)
        return Path(STDOUT)
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold off SIGINT, SIGTERM and SIGHUP (delivered when the block ends)."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def staged_folder(out_dir: str | Path) -> Iterator[Path]:
    """Write a set of files into ``out_dir`` all or nothing.

    Yields a hidden temporary folder to write the files into (with :func:`write_atomic` or
    anything else: writes into it are immediate); when the block ends normally, its files join
    the active :class:`OutputSet` (or a set of their own, committed at once) and are moved into
    ``out_dir`` with the set's other files (replacing files of the same names, keeping their
    modes). If the block raises (an error, a full disk, Ctrl-C, a signal the caller turns into an
    exception) the temporary folder is removed, and so are the folders created for it:
    ``out_dir`` is left as it was. A new ``out_dir`` is created (with missing parents) by
    renaming the temporary folder onto it. Staged sets nest.

    Raises:
        OutputError: ``out_dir`` is not a folder, cannot be created or written, or one of the
            files would replace something other than a regular file or an input of the run.
    """
    with _joined() as outputs:
        stage, fresh = outputs.stage_folder(out_dir)
        token = _ACTIVE.set(None)  # the stage is private: what goes into it is written at once
        try:
            yield stage
        except BaseException:
            _remove(stage)
            raise
        finally:
            _ACTIVE.reset(token)
        outputs.add_stage(stage, out_dir, fresh)
