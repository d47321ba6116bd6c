"""Outputs are atomic: a failed, refused or killed write leaves the old file or the new one whole.

:func:`redundant_toc.output.write_atomic` writes a hidden temporary file in the target's folder
and renames it onto the target; every writer of the package (JSON, figures, HTML replay) goes
through it. A writer killed mid-write (SIGKILL: no cleanup possible) leaves the old file intact and
at most a hidden ``.<name>.*.tmp``; an interrupted one (SIGINT) or a failing one removes it.
"""

from __future__ import annotations

import errno
import json
import re
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from marks import default_signals

from redundant_toc.errors import OutputError
from redundant_toc.output import write_atomic, write_json

PACKAGE = Path(__file__).resolve().parent.parent / "redundant_toc"
OLD = '{"old": true}\n'

#: a writer whose callback writes half a payload, reports it, then pauses (to be killed there)
SLOW_WRITER = textwrap.dedent("""
    import sys, time
    from redundant_toc.output import write_atomic

    def slow(tmp):
        with open(tmp, "w") as handle:
            handle.write('{"new": ' + "1" * 1_000_000)
            handle.flush()
            print("writing", flush=True)
            time.sleep(60)
            handle.write("}")

    write_atomic(sys.argv[1], slow)
    print("done", flush=True)
""")


def visible_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


def hidden_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture
def old_file(tmp_path):
    target = tmp_path / "result.json"
    target.write_text(OLD)
    return target


def start_slow_writer(target: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", SLOW_WRITER, str(target)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals)
    assert proc.stdout.readline().strip() == "writing", proc.stderr.read()
    return proc


def test_write_json_replaces_the_file_whole(old_file):
    write_json(old_file, {"new": [1, 2, 3]})
    assert json.loads(old_file.read_text()) == {"new": [1, 2, 3]}
    assert visible_files(old_file.parent) == ["result.json"] and not hidden_files(old_file.parent)


def test_killed_writer_leaves_the_old_file(old_file):
    proc = start_slow_writer(old_file)
    assert old_file.read_text() == OLD  # mid-write: the target still holds the old file
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert old_file.read_text() == OLD
    assert visible_files(old_file.parent) == ["result.json"]
    leftovers = hidden_files(old_file.parent)  # SIGKILL allows no cleanup: a hidden temp file
    assert all(re.fullmatch(r"\.result\.json\..+\.tmp", name) for name in leftovers), leftovers


def test_interrupted_writer_leaves_the_old_file_and_no_temporary(old_file):
    proc = start_slow_writer(old_file)
    proc.send_signal(signal.SIGINT)  # KeyboardInterrupt inside the write callback
    proc.wait(timeout=30)
    assert proc.returncode != 0 and "KeyboardInterrupt" in proc.stderr.read()
    assert old_file.read_text() == OLD
    assert visible_files(old_file.parent) == ["result.json"] and not hidden_files(old_file.parent)


def test_failing_write_keeps_the_old_file(old_file):
    def half_then_fail(tmp: Path) -> None:
        tmp.write_text('{"new": ')
        raise RuntimeError("the writer failed")

    with pytest.raises(RuntimeError, match="the writer failed"):
        write_atomic(old_file, half_then_fail)
    assert old_file.read_text() == OLD and not hidden_files(old_file.parent)


def test_disk_full_is_an_output_error(old_file):
    def disk_full(tmp: Path) -> None:
        tmp.write_text('{"new": ')
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OutputError, match=r"cannot write .*result\.json: No space left on device"):
        write_atomic(old_file, disk_full)
    assert old_file.read_text() == OLD and not hidden_files(old_file.parent)


def test_nan_in_json_is_refused_before_the_file_is_touched(old_file):
    with pytest.raises(ValueError):
        write_json(old_file, {"duration_s": float("nan")})
    assert old_file.read_text() == OLD and not hidden_files(old_file.parent)


def test_figure_writer_is_atomic(tmp_path):
    from redundant_toc.viz.plots import (  # matplotlib is a test dependency
        _pyplot,
        save_figure,
    )

    plt = _pyplot()
    fig = plt.figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    (first,) = save_figure(fig, tmp_path, "figure", formats=("png",))
    good = first.read_bytes()
    assert good.startswith(b"\x89PNG")

    def broken_savefig(target, **kwargs):
        Path(target).write_bytes(b"\x89PNG half")
        raise OSError(errno.EIO, "Input/output error")

    fig.savefig = broken_savefig
    with pytest.raises(OutputError, match="Input/output error"):
        save_figure(fig, tmp_path, "figure", formats=("png",))
    plt.close(fig)
    assert first.read_bytes() == good and not hidden_files(tmp_path)


def test_html_writer_is_atomic(tmp_path, monkeypatch):
    import redundant_toc.viz.replay as replay
    import redundant_toc.viz.replay.page as page

    target = tmp_path / "replay.html"
    target.write_text("<html>old</html>")
    monkeypatch.setattr(page, "_scene_page",
                        lambda solution, options: ("<html>" + "x" * 10**6, {}))
    original = Path.write_text

    def half_then_fail(self, text, *args, **kwargs):
        original(self, text[:100], *args, **kwargs)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, "write_text", half_then_fail)
    with pytest.raises(OutputError, match="No space left on device"):
        replay.export_html(object(), target)
    monkeypatch.undo()
    assert target.read_text() == "<html>old</html>" and not hidden_files(tmp_path)


def test_refused_solve_leaves_an_existing_json_alone(old_file, capsys):
    from redundant_toc.cli import main

    assert main(["solve", "example1", "--grid-points", "5", "--json", str(old_file)]) == 2
    assert old_file.read_text() == OLD and not hidden_files(old_file.parent)
    assert capsys.readouterr().err.startswith("error: --grid-points")


def test_every_writer_goes_through_write_atomic():
    """Audit of the package: any line that writes a file (write_text, write_bytes, savefig,
    json.dump, np.save, open for writing) sits inside a write_atomic call; output.py is the one
    place that writes for real."""
    writes = re.compile(r"\.write_text\(|\.write_bytes\(|savefig\(|json\.dump\(|np\.save|"
                        r"open\([^)]*['\"][wax]b?\+?['\"]")
    offenders = []
    for source in sorted(PACKAGE.glob("*.py")):
        if source.name == "output.py":
            continue
        for number, line in enumerate(source.read_text().splitlines(), 1):
            # (closefd=False: an inherited descriptor, a pipe to a child, not a file)
            if writes.search(line) and "write_atomic" not in line and "closefd=False" not in line:
                offenders.append(f"{source.name}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
