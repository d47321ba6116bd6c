"""Writing output files: checked before any work, written atomically, sets of files all or nothing.

* :func:`check_output_file` and :func:`check_output_folder` refuse an output path before the run
  does any work: a target that is not a regular file (a folder, a character or block device, a
  FIFO, a socket), a target that is one of the run's own inputs (the problem file, the URDF) or
  its standard output, a path whose folder cannot be created or written, a name too long for the
  file system. ``-`` is standard output where the option allows it (``--json -``).
* :func:`write_atomic` writes a hidden temporary file in the target's folder and renames it onto
  the target: an interrupted run or an error leaves either the old file or the complete new one,
  never half. It writes regular files only, keeps the mode (and, where allowed, the owner) of a
  file it replaces, and follows symbolic links: the file a link points to is replaced (the
  temporary file is written next to it), the link itself is left alone.
* :func:`staged_folder` makes a set of files all or nothing (``plot --out DIR``, ``demo``): the
  files are written into a hidden temporary folder and moved into place together at the end, with
  SIGINT, SIGTERM and SIGHUP held off while they move; any failure before that removes the
  temporary folder, and any folder created for it, and leaves the target folder as it was.

Missing parent folders of a target are created (like ``mkdir -p``); the command line checks
beforehand that they can be, and says in its summary which folder it created.
"""

from __future__ import annotations

import contextlib
import errno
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
    """

    option: str
    given: str
    path: Path | None
    creates: Path | None = None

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
    return OutputTarget(option, text, real, creates)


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
        return OutputTarget(option, text, real)
    real = Path(os.path.realpath(path))
    folder, creates = _existing_folder(real, text)
    _probe(folder, text)
    return OutputTarget(option, text, real, creates)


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


def _write_target(path: Path) -> tuple[Path, os.stat_result | None]:
    """The file to replace for ``path`` (symlinks followed), and its stat if it exists.

    Raises:
        OutputError: it exists and is not a regular file.
    """
    st = _stat(Path(os.path.abspath(path)), path)
    if st is not None and file_kind(st) is not None:
        raise OutputError(f"cannot write {_quote(path)}: it is {file_kind(st)}, not a regular "
                          f"file; give a file name")
    return Path(os.path.realpath(path)), st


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


def write_atomic(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp_path)`` and rename the temporary file onto ``path``.

    The temporary file is hidden (``.<name>.<random>.tmp``) in the folder of the file replaced
    (a symbolic link's target; the link stays), flushed to disk before the rename, and removed if
    ``write`` fails or the run is interrupted; a killed process can leave only such a hidden
    file, never a partial file under the target name. The new file takes the mode of the one it
    replaces. Missing parent folders are created.

    Returns:
        ``path`` as given.

    Raises:
        OutputError: the target is not a regular file (a folder, a device, a FIFO, a socket),
            its folder cannot be created (a file in the way), or the file cannot be written
            (permissions, disk full).
    """
    path = Path(path)
    real, st = _write_target(path)
    folder = real.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise OutputError(
            f"cannot write {_quote(path)}: {_why(exc)}; choose another path"
        ) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        with open(tmp_path, "rb+") as handle:  # on disk before the rename makes it visible
            os.fsync(handle.fileno())
        _take_mode(tmp_path, st)
        os.replace(tmp_path, real)
    except BaseException as exc:
        tmp_path.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise OutputError(
                f"cannot write {_quote(path)}: {_why(exc)}; choose another path"
            ) from None
        raise
    return path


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


def write_json(path: str | Path, data: dict) -> Path:
    """Write ``data`` as indented JSON, atomically; ``-`` writes it to standard output."""
    text = json.dumps(data, indent=2, default=_jsonable, allow_nan=False) + "\n"
    if str(path) == STDOUT:
        write_stdout(text)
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


def _move_into(src: Path, target: Path) -> None:
    """Move the finished file ``src`` onto ``target`` (symlinks followed, mode kept)."""
    real, st = _write_target(target)
    _take_mode(src, st)
    try:
        os.replace(src, real)
    except OSError as exc:
        if exc.errno != errno.EXDEV:
            raise
        write_atomic(real, lambda tmp: shutil.copyfile(src, tmp))  # a link to another disk
        src.unlink()


def _remove_created(top: Path | None, bottom: Path) -> None:
    """Remove the empty folders from ``bottom`` up to ``top`` (those created for a set)."""
    if top is None:
        return
    for folder in (bottom, *bottom.parents):
        with contextlib.suppress(OSError):
            folder.rmdir()
        if folder == top:
            return


@contextlib.contextmanager
def staged_folder(out_dir: str | Path) -> Iterator[Path]:
    """Write a set of files into ``out_dir`` all or nothing.

    Yields a hidden temporary folder to write the files into (with :func:`write_atomic` or
    anything else); when the block ends normally, every file in it is moved into ``out_dir``
    (replacing files of the same names, keeping their modes) with SIGINT, SIGTERM and SIGHUP
    held off until the last one is in place. If the block raises (an error, a full disk,
    Ctrl-C, a signal the caller turns into an exception) the temporary folder is removed, and so
    are the folders created for it: ``out_dir`` is left as it was. A new ``out_dir`` is created
    (with missing parents) by renaming the temporary folder onto it. Staged sets nest.

    Raises:
        OutputError: ``out_dir`` is not a folder, cannot be created or written, or one of the
            files would replace something other than a regular file.
    """
    given = Path(out_dir)
    out = Path(os.path.realpath(given))
    st = _stat(out, given)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write into {_quote(given)}: it is {file_kind(st) or 'a file'}; "
                          f"give a folder")
    fresh = st is None
    top = None
    try:
        if fresh:
            _, top = _existing_folder(out.parent, given)
            out.parent.mkdir(parents=True, exist_ok=True)
            stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
        else:
            stage = Path(tempfile.mkdtemp(prefix=".redundant_toc.", suffix=".tmp", dir=out))
    except OSError as exc:
        _remove_created(top, out.parent)
        raise OutputError(f"cannot write into {_quote(given)}: {_why(exc)}; choose another "
                          f"folder") from None
    committed = False
    try:
        yield stage
        with signals_held():
            if fresh:
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(stage, 0o777 & ~umask)
                os.rename(stage, out)
            else:
                names = sorted(p.name for p in stage.iterdir())
                for name in names:  # refuse before the first file moves
                    _write_target(out / name)
                for name in names:
                    _move_into(stage / name, out / name)
                stage.rmdir()
            committed = True
    except BaseException as exc:
        if committed:
            raise
        shutil.rmtree(stage, ignore_errors=True)
        _remove_created(top, out.parent)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write into {_quote(given)}: {_why(exc)}; choose another "
                              f"folder") from None
        raise
