"""Hostile inputs and outputs, through the command line as a subprocess (issues 13, 14 and 22).

Every refusal is checked the way a user meets it: the exit code, exactly one line on stderr, no
summary printed, nothing left behind (no output, no hidden temporary), and a time bound. Device
nodes are never the real /dev: a FIFO, a UNIX socket, symbolic links and character devices made
with ``os.mknod`` (copies of /dev/null's and /dev/full's device numbers) in ``tmp_path``; the full
disk is a small tmpfs in a private mount namespace (``unshare -m``); the unreadable folder is a
mode-000 folder read without the capabilities that let root ignore modes (``setpriv``). Issue 22
by class: no input is ever replaced (an output naming one, or swapped for a link to one after
its check, in-process through the library's output layer), a run's outputs are all or nothing
(a full tmpfs), and a run reads its inputs once (the problem file changed under ``optimize``'s
search, watched through its progress bar on a pseudo-terminal). Nothing is mocked.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import re
import shutil
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from marks import default_signals

from redundant_toc.io.problem import tomllib
from redundant_toc.resources import models_dir

REPO = Path(__file__).resolve().parent.parent
EXAMPLE1 = REPO / "examples" / "example1.toml"
CLI = [sys.executable, "-m", "redundant_toc.cli"]

#: seconds a refusal may take at most: interpreter start and imports, no solve (generous: a
#: shared, loaded 2-core machine; the solves below take longer than this alone)
REFUSAL_S = 20.0
#: seconds a small solve (grid 100-300 points) may take
SOLVE_S = 180.0


def run(args, timeout: float = SOLVE_S, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kwargs)


def assert_refused(proc: subprocess.CompletedProcess, pattern: str, code: int = 2) -> None:
    """Exit ``code``, exactly one stderr line ``error: ...`` matching ``pattern``, no summary."""
    assert proc.returncode == code, proc.stderr
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.endswith("\n") and "Traceback" not in proc.stderr
    assert re.search(pattern, proc.stderr), proc.stderr
    assert proc.stdout == "", "a refused run printed (part of) a summary"


def entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def char_device(path: Path, like: str) -> Path:
    """A character device node at ``path`` with the device numbers of ``like`` (/dev/null,
    /dev/full): the same driver, outside /dev."""
    os.mknod(path, stat.S_IFCHR | 0o666, os.stat(like).st_rdev)
    return path


def problem_text(name: str = "hostile", urdf: str = "three_link_planar", extra: str = "") -> str:
    return (f'name = {json.dumps(name)}\n[robot]\nurdf = {json.dumps(urdf)}\n'
            '[path]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.5\n'
            '[initial]\njoint_angles = [0.12, 0.406, 0.659]\n'
            '[solver]\ngrid_points = 100\n' + extra)


# ------------------------------------------------------------------ outputs: what is at the target
@pytest.mark.parametrize("kind", ["null-device", "full-device", "fifo", "socket", "folder",
                                  "link-to-device", "link-to-fifo"])
def test_json_target_that_is_not_a_regular_file_is_refused_before_solving(tmp_path, kind):
    target = tmp_path / "out.json"
    keep = None
    if kind == "null-device":
        char_device(target, "/dev/null")
    elif kind == "full-device":
        char_device(target, "/dev/full")
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "socket":
        keep = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        keep.bind(str(target))
    elif kind == "folder":
        target.mkdir()
    else:
        real = tmp_path / "real"
        if kind == "link-to-device":
            char_device(real, "/dev/null")
        else:
            os.mkfifo(real)
        target.symlink_to(real)
    before = os.lstat(target)
    proc = run(["solve", "example1", "--json", target], timeout=REFUSAL_S)
    assert_refused(proc, r"^error: cannot write .*out\.json: it is (a character device|a FIFO "
                         r"\(named pipe\)|a socket|a folder), not a regular file; give --json a "
                         r"file name or - for standard output$")
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)  # left as it was
    assert not [n for n in entries(tmp_path) if n.startswith(".")]
    if keep is not None:
        keep.close()


def test_every_file_option_refuses_a_device(tmp_path):
    device = char_device(tmp_path / "dev.csv", "/dev/null")
    html = char_device(tmp_path / "dev.html", "/dev/null")
    for args in (["solve", "example1", "--trajectory", device],
                 ["simulate", "example1", "--json", device],
                 ["compare", "example1", "--json", device],
                 ["replay", "example1", "--html", html]):
        assert_refused(run(args, timeout=REFUSAL_S), r"it is a character device, not a regular "
                                                     r"file")
    assert entries(tmp_path) == ["dev.csv", "dev.html"]


def test_symlink_is_written_through_and_keeps_the_mode(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("{}")
    os.chmod(real, 0o600)
    link = tmp_path / "link.json"
    link.symlink_to(real.name)
    proc = run(["solve", "example1", "--grid-points", "100", "--json", link])
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and os.readlink(link) == real.name  # the link stays a link
    assert json.loads(real.read_text())["name"] == "example 1"  # ... and its target is replaced
    assert stat.S_IMODE(os.stat(real).st_mode) == 0o600
    assert f"wrote             {link}" in proc.stdout
    assert entries(tmp_path) == ["link.json", "real.json"]


@pytest.mark.parametrize("how", ["same-path", "symlink", "hard-link"])
def test_output_that_is_the_problem_file_is_refused(tmp_path, how):
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text())
    text = problem.read_text()
    target = {"same-path": problem, "symlink": tmp_path / "l.json",
              "hard-link": tmp_path / "h.json"}[how]
    if how == "symlink":
        target.symlink_to(problem)
    elif how == "hard-link":
        os.link(problem, target)
    proc = run(["solve", problem, "--json", target], timeout=REFUSAL_S)
    assert_refused(proc, r"it is the problem file .*p\.toml, an input of this run; give --json "
                         r"another name")
    assert problem.read_text() == text


def test_replay_html_onto_its_own_problem_file_is_refused(tmp_path):
    problem = tmp_path / "x"
    problem.write_text(problem_text())
    assert_refused(run(["replay", problem, "--html", problem], timeout=REFUSAL_S),
                   r"it is the problem file")
    assert problem.read_text() == problem_text()


def test_output_that_is_the_urdf_is_refused(tmp_path):
    urdf = tmp_path / "arm.urdf"
    shutil.copy(models_dir() / "three_link_planar.urdf", urdf)
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text(urdf="arm.urdf"))
    original = urdf.read_bytes()
    assert_refused(run(["solve", problem, "--trajectory", tmp_path / "arm.csv", "--json", urdf],
                       timeout=REFUSAL_S),
                   r"it is the URDF .*arm\.urdf, an input of this run; give --json another name")
    assert urdf.read_bytes() == original and entries(tmp_path) == ["arm.urdf", "p.toml"]


def test_output_that_is_the_commands_own_stdout_is_refused(tmp_path):
    out = tmp_path / "captured.txt"
    with open(out, "w") as handle:
        proc = subprocess.run([*CLI, "solve", "example1", "--json", str(out)], stdout=handle,
                              stderr=subprocess.PIPE, text=True, timeout=REFUSAL_S)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "it is this command's standard output; give --json another name or - for standard " \
           "output" in proc.stderr
    assert out.read_text() == ""


def test_two_options_naming_one_file_are_refused(tmp_path):
    target = tmp_path / "t.csv"
    assert_refused(run(["solve", "example1", "--json", target, "--trajectory", target],
                       timeout=REFUSAL_S),
                   r"--json and --trajectory both name .*t\.csv; give them different files")
    assert entries(tmp_path) == []


# ------------------------------------------------------------------ outputs: folders and speed
def test_unwritable_output_path_is_refused_before_any_work():
    """``/proc`` takes no new files: refused before the problem file is even read. "Before any
    work" is checked by what the refused run imported (``-X importtime``), not by a wall-time
    bound: neither the pipeline, Pinocchio nor the solver core was loaded, so no robot was built
    and nothing was solved."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "redundant_toc.cli", "solve", "example1",
         "--json", "/proc/x.json"], capture_output=True, text=True, timeout=REFUSAL_S)
    imported = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()
                if line.startswith("import time:")}
    errors = [line for line in proc.stderr.splitlines() if not line.startswith("import time:")]
    assert proc.returncode == 2 and proc.stdout == "", proc.stderr
    assert len(errors) == 1 and re.match(
        r"^error: cannot write /proc/x\.json: cannot create files in /proc \(.*\); choose "
        r"another path$", errors[0]), errors
    assert "redundant_toc.output" in imported  # the CLI ran (its output checks)
    loaded = imported & {"redundant_toc.pipeline", "pinocchio", "redundant_toc.timing.compiled",
                         "scipy.integrate"}
    assert not loaded, f"the refused run loaded {sorted(loaded)}"


def test_missing_parent_folders_are_created_and_reported(tmp_path):
    target = tmp_path / "new" / "sub" / "out.json"
    proc = run(["solve", "example1", "--grid-points", "100", "--json", target])
    assert proc.returncode == 0, proc.stderr
    assert json.loads(target.read_text())["grid_points"] >= 100
    assert f"wrote             {target} (created folder {tmp_path / 'new'})" in proc.stdout


def test_a_refused_run_creates_no_folder(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text().replace("length = 0.5", "length = 1.5"))  # out of reach
    proc = run(["solve", problem, "--json", tmp_path / "new" / "out.json"])
    assert proc.returncode == 3 and proc.stderr.count("\n") == 1
    assert entries(tmp_path) == ["p.toml"]


def test_a_file_in_the_way_of_the_folder_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert_refused(run(["solve", "example1", "--json", blocker / "sub" / "out.json"],
                       timeout=REFUSAL_S),
                   rf"cannot write .*out\.json: {re.escape(str(blocker))} is a file, not a "
                   rf"folder; choose another path")
    assert entries(tmp_path) == ["file"]


def test_unreadable_folder_of_an_input_is_exit_2_with_the_path(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    (locked / "p.toml").write_text(problem_text())
    locked.chmod(0)
    try:
        # without CAP_DAC_OVERRIDE / CAP_DAC_READ_SEARCH root obeys the folder's mode
        proc = subprocess.run(["setpriv", "--bounding-set", "-dac_override,-dac_read_search",
                               *CLI, "solve", str(locked / "p.toml")], capture_output=True,
                              text=True, timeout=REFUSAL_S)
    finally:
        locked.chmod(0o755)
    assert_refused(proc, r"problem file '.*locked/p\.toml': cannot read: Permission denied")


def test_names_too_long_for_the_file_system_are_exit_2(tmp_path):
    long = "n" * 300
    assert_refused(run(["solve", tmp_path / f"{long}.toml"], timeout=REFUSAL_S),
                   r"File name too long")
    proc = run(["solve", "example1", "--json", tmp_path / f"{long}.json"], timeout=REFUSAL_S)
    assert_refused(proc, r"cannot write .*…\(\d+ characters\): File name too long")
    assert len(proc.stderr) < 600  # the path is abbreviated, not echoed whole


def test_stdout_dash_writes_only_json_to_stdout():
    proc = run(["solve", "example1", "--grid-points", "100", "--json", "-"])
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["name"] == "example 1"  # nothing else on stdout
    assert "duration" in proc.stderr and "wrote" not in proc.stderr  # the summary moved


def test_dash_is_refused_where_stdout_is_not_offered(tmp_path):
    assert_refused(run(["replay", "example1", "--html", "-"], timeout=REFUSAL_S, cwd=tmp_path),
                   r"standard output is offered for --json only; give a file name \(\./- for a "
                   r"file named '-'\)")
    assert entries(tmp_path) == []


@pytest.mark.parametrize("json_option", [[], ["--json", "-"]])
def test_full_stdout_is_one_error_line(tmp_path, json_option):
    full = char_device(tmp_path / "full", "/dev/full")
    with open(full, "w") as handle:
        proc = subprocess.run([*CLI, "solve", "example1", "--grid-points", "100", *json_option],
                              stdout=handle, stderr=subprocess.PIPE, text=True, timeout=SOLVE_S)
    assert proc.returncode == 2, proc.stderr
    error = "error: cannot write to standard output: No space left on device\n"
    if json_option:  # the summary went to stderr, the JSON to the full device
        assert proc.stderr.endswith(error)
        assert [line for line in proc.stderr.splitlines() if "error:" in line] == [error.strip()]
        assert "duration" in proc.stderr
    else:
        assert proc.stderr == error
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr


# ------------------------------------------------------------------ multi-file outputs
def test_plot_refuses_a_folder_in_the_way_of_one_figure_before_solving(tmp_path):
    out = tmp_path / "figs"
    (out / "example1_torques.svg").mkdir(parents=True)
    (out / "old.txt").write_text("old")
    proc = run(["plot", "example1", "--out", out], timeout=REFUSAL_S)
    assert_refused(proc, r"cannot write .*example1_torques\.svg: it is a folder, not a regular "
                         r"file; move it away or give --out another folder")
    assert entries(out) == ["example1_torques.svg", "old.txt"]


def test_plot_refuses_a_file_as_its_folder(tmp_path):
    out = tmp_path / "figs"
    out.write_text("a file")
    assert_refused(run(["plot", "example1", "--out", out], timeout=REFUSAL_S),
                   r"cannot write into .*figs: it is a file; --out takes a folder")
    assert_refused(run(["demo", "--out", out], timeout=REFUSAL_S),
                   r"cannot write into .*figs: it is a file; --out takes a folder")


def test_plot_on_a_full_disk_leaves_nothing(tmp_path):
    mount = tmp_path / "mnt"
    mount.mkdir()
    (tmp_path / "old").mkdir()
    script = (
        'mount -t tmpfs -o size=300k tmpfs "$1" || exit 99\n'
        'mkdir "$1/existing" && echo old > "$1/existing/example1_strobe.png"\n'
        'for out in "$1/fresh" "$1/existing"; do\n'
        '  "$3" -m redundant_toc.cli plot example1 --out "$out" --grid-points 200 '
        '--no-simulation > "$2/$(basename "$out").out" 2> "$2/$(basename "$out").err"\n'
        '  echo $? > "$2/$(basename "$out").rc"\n'
        'done\n'
        'ls -A "$1" > "$2/top.ls"; ls -A "$1/existing" > "$2/existing.ls"\n'
        'cat "$1/existing/example1_strobe.png" > "$2/existing.old"\n'
    )
    proc = subprocess.run(["unshare", "-m", "sh", "-c", script, "sh", str(mount),
                           str(tmp_path / "old"), sys.executable], capture_output=True, text=True,
                          timeout=2 * SOLVE_S)
    assert proc.returncode == 0, proc.stderr
    result = tmp_path / "old"
    for name in ("fresh", "existing"):
        assert (result / f"{name}.rc").read_text().strip() == "2"
        err = (result / f"{name}.err").read_text()
        assert err.startswith("error: ") and err.count("\n") == 1, err
        assert "No space left on device" in err
        assert (result / f"{name}.out").read_text() == ""
    assert (result / "top.ls").read_text().split() == ["existing"]  # no fresh/, no temporary
    assert (result / "existing.ls").read_text().split() == ["example1_strobe.png"]
    assert (result / "existing.old").read_text() == "old\n"


@pytest.mark.parametrize("existing", [False, True])
def test_sigterm_during_plot_leaves_the_folder_as_it_was(tmp_path, existing):
    out = tmp_path / "figs"
    if existing:
        out.mkdir()
        (out / "example1_strobe.png").write_text("old")
    proc = subprocess.Popen([*CLI, "plot", "example1", "--out", str(out), "--grid-points", "200",
                             "--no-simulation"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    stage_parent = out if existing else tmp_path
    deadline = time.monotonic() + SOLVE_S
    staged = []
    while not staged and time.monotonic() < deadline and proc.poll() is None:
        staged = [f for d in stage_parent.glob(".*.tmp") if d.is_dir()
                  for f in d.iterdir() if f.suffix in (".png", ".svg")]
        time.sleep(0.02)
    assert staged, "no figure was ever staged"
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert stderr == "terminated (SIGTERM)\n" and stdout == ""
    if existing:
        assert entries(out) == ["example1_strobe.png"]
        assert (out / "example1_strobe.png").read_text() == "old"
    assert entries(tmp_path) == (["figs"] if existing else [])


def test_plot_with_math_markup_and_escapes_in_the_name(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text(name="\x1b[31mred\x1b[0m $\\frac{1}{$ and $x^$ & 50%"))
    out = tmp_path / "figs"
    proc = run(["plot", problem, "--out", out, "--no-simulation", "--grid-points", "200"])
    assert proc.returncode == 0, proc.stderr
    assert len([p for p in out.iterdir() if p.suffix == ".png"]) == 5
    assert "\x1b" not in proc.stdout and "\\x1b[31mred" in proc.stdout
    svg = (out / "p_strobe.svg").read_text()
    assert "frac" in svg  # the title is drawn as written (matplotlib puts the text in a comment)


# ------------------------------------------------------------------ class 1: inputs never replaced
def _inputs_of(tmp_path: Path) -> dict[str, Path]:
    """A problem file with its own URDF and joint-limits file, in ``tmp_path``."""
    urdf = tmp_path / "arm.urdf"
    shutil.copy(models_dir() / "three_link_planar.urdf", urdf)
    limits = tmp_path / "lim.yaml"
    limits.write_text("joint_limits:\n  joint1:\n    has_velocity_limits: true\n"
                      "    max_velocity: 3.0\n")
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text(urdf="arm.urdf").replace(
        "[robot]\n", '[robot]\njoint_limits = "lim.yaml"\n'))
    return {"the problem file": problem, "the URDF": urdf, "the joint-limits file": limits}


def _snapshot(files) -> dict[Path, bytes]:
    return {path: path.read_bytes() for path in files}


@pytest.mark.parametrize("command", [["solve"], ["inspect"], ["compare"], ["simulate"],
                                     ["stop", "--at", "0.1"]])
@pytest.mark.parametrize("which", ["the problem file", "the URDF", "the joint-limits file"])
@pytest.mark.parametrize("how", ["same-path", "symlink"])
def test_json_onto_any_input_is_refused_by_every_command(tmp_path, command, which, how):
    """Every command that writes --json refuses each input of its run, named directly or
    through a symbolic link, in one line before any work; the input is left as it was."""
    inputs = _inputs_of(tmp_path)
    target = inputs[which]
    if how == "symlink":
        target = tmp_path / "link.json"
        target.symlink_to(inputs[which])
    before = _snapshot(inputs.values())
    proc = run([command[0], inputs["the problem file"], *command[1:], "--json", target],
               timeout=REFUSAL_S)
    assert_refused(proc, rf"^error: cannot write .*: it is {which} .*{inputs[which].name}, an "
                         rf"input of this run; give --json another name$")
    assert _snapshot(inputs.values()) == before


def test_inspect_json_onto_the_inspected_urdf_is_refused(tmp_path):
    urdf = tmp_path / "arm.urdf"
    shutil.copy(models_dir() / "three_link_planar.urdf", urdf)
    before = urdf.read_bytes()
    for target in (urdf, Path(os.path.relpath(urdf))):
        assert_refused(run(["inspect", urdf, "--json", target], timeout=REFUSAL_S),
                       r"it is the URDF .*arm\.urdf, an input of this run; give --json another "
                       r"name$")
    assert urdf.read_bytes() == before and entries(tmp_path) == ["arm.urdf"]


def _swap(target: Path, onto: Path, how: str) -> None:
    """Put an input in the place of an output target: a symbolic link to it, or a hard link."""
    target.unlink(missing_ok=True)
    if how == "symlink":
        target.symlink_to(onto)
    else:
        os.link(onto, target)


@pytest.mark.parametrize("how", ["symlink", "hard-link"])
@pytest.mark.parametrize("when", ["before-the-write", "before-the-rename"])
@pytest.mark.parametrize("existing", [False, True])
def test_output_swapped_for_an_input_after_its_check_never_replaces_it(tmp_path, how, when,
                                                                       existing):
    """The output layer checks its targets when they are written and again at the rename: a
    target swapped for a link to an input after :func:`check_output_file` passed it (the race
    of a run that takes minutes) is refused, with every file of the set, and the input keeps
    its bytes. Real files, the library's own writers: nothing is mocked."""
    from redundant_toc.errors import OutputError
    from redundant_toc.output import OutputSet, check_output_file, write_atomic, write_json

    problem = tmp_path / "p.toml"
    problem.write_text(problem_text())
    out, other = tmp_path / "o.json", tmp_path / "t.csv"
    if existing:
        out.write_text("old\n")
    target = check_output_file(out, "--json", [("the problem file", problem)])
    with pytest.raises(OutputError, match=r"^cannot write .*o\.json: it is the problem file "
                                          r".*p\.toml, an input of this run; give --json "
                                          r"another name$"):
        with OutputSet([target]):
            write_atomic(other, lambda tmp: tmp.write_text("t\n"))  # a second file of the set
            if when == "before-the-write":
                _swap(out, problem, how)
            write_json(target, {"new": True})
            if when == "before-the-rename":
                _swap(out, problem, how)
    assert problem.read_text() == problem_text()
    assert entries(tmp_path) == ["o.json", "p.toml"]  # no t.csv, no temporary file


def test_a_failed_write_commits_no_file_of_the_set(tmp_path):
    """All or nothing: the second file of a set fails (disk full); the first, already written
    to its temporary file, replaces nothing, and the folder created for it is removed."""
    from redundant_toc.errors import OutputError
    from redundant_toc.output import OutputSet, write_atomic, write_json

    old = tmp_path / "o.json"
    old.write_text("old\n")

    def full(tmp: Path) -> None:
        tmp.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match=r"cannot write .*t\.csv: No space left on device"):
        with OutputSet():
            write_json(old, {"new": True})
            write_json(tmp_path / "new" / "n.json", {"new": True})
            write_atomic(tmp_path / "t.csv", full)
    assert old.read_text() == "old\n" and entries(tmp_path) == ["o.json"]


#: the full-disk runs: a 64 KiB tmpfs in a private mount namespace, an old o.json in it and a
#: filler that leaves about 32 KiB (room for the JSON, not for the 1 kHz trajectory)
_FULL_DISK = (
    'mount -t tmpfs -o size=64k tmpfs "$1" || exit 99\n'
    'echo old > "$1/o.json"; head -c 28672 /dev/zero > "$1/filler"\n'
    'cd "$1"\n'
    '"$3" -m redundant_toc.cli solve example1 --grid-points 100 --json o.json --trajectory '
    't.csv > "$2/solve.out" 2> "$2/solve.err"; echo $? > "$2/solve.rc"\n'
    '"$3" -m redundant_toc.cli optimize "$4" --budget 12 --out o --json s.json --trajectory '
    't.csv > "$2/optimize.out" 2> "$2/optimize.err"; echo $? > "$2/optimize.rc"\n'
    'ls -A "$1" > "$2/ls"; cat "$1/o.json" > "$2/o.json"\n'
)


def test_full_disk_commits_no_output_of_the_run(tmp_path):
    """``solve --json o.json --trajectory t.csv`` on a full file system: the trajectory does not
    fit, so o.json is not replaced either (it stays byte-identical) and no temporary file is
    left; ``optimize`` failing on its last output (--trajectory) writes none of the others
    (no --out folder, no JSON)."""
    mount, result = tmp_path / "mnt", tmp_path / "result"
    mount.mkdir()
    result.mkdir()
    search = REPO / "examples" / "example1_search.toml"
    proc = subprocess.run(["unshare", "-m", "sh", "-c", _FULL_DISK, "sh", str(mount),
                           str(result), sys.executable, str(search)], capture_output=True,
                          text=True, timeout=2 * SOLVE_S)
    if proc.returncode == 99 or "unshare failed" in proc.stderr:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    for name in ("solve", "optimize"):
        err = (result / f"{name}.err").read_text()
        assert (result / f"{name}.rc").read_text().strip() == "2", err
        assert re.fullmatch(r"error: cannot write .*t\.csv: No space left on device; choose "
                            r"another path\n", err), err
    assert "wrote" not in (result / "solve.out").read_text()
    assert "wrote" not in (result / "optimize.out").read_text()
    assert (result / "ls").read_text().split() == ["filler", "o.json"]
    assert (result / "o.json").read_text() == "old\n"


# ------------------------------------------------------------------ class 2: inputs read once
#: the search that the tests below change the problem file under: 60 candidates on example 1's
#: start configuration, some five seconds, long enough for the progress bar (drawn after half a
#: second of searching, on a terminal) to show that the search runs, and runs on after the change
SEARCH_BUDGET = 60


def _start_search(problem: Path, out: Path) -> tuple[subprocess.Popen, queue.Queue]:
    """``optimize`` as a subprocess with a pseudo-terminal (100 columns) as stderr, so that it
    draws its progress bar; returns it and a queue of what it draws."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([*CLI, "optimize", str(problem), "--budget", str(SEARCH_BUDGET),
                             "--out", str(out), "--json", str(out / "s.json")],
                            stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    drawn: queue.Queue = queue.Queue()

    def pump() -> None:
        with contextlib.suppress(OSError):
            while chunk := os.read(master, 4096):
                drawn.put(chunk.decode(errors="replace"))
        os.close(master)
        drawn.put(None)

    threading.Thread(target=pump, daemon=True).start()
    return proc, drawn


def _candidates_drawn(drawn: queue.Queue, more_than: int = 0) -> int:
    """Read the progress bar until it shows more than ``more_than`` candidates evaluated;
    returns that count. The search runs while the bar is drawn: the problem file was read
    before it started."""
    seen, deadline = "", time.monotonic() + SOLVE_S
    while True:
        counts = [int(n) for n in re.findall(r"search start_configuration: .*?(\d+)/\d+", seen)]
        if counts and counts[-1] > more_than:
            return counts[-1]
        chunk = drawn.get(timeout=max(0.1, deadline - time.monotonic()))
        assert chunk is not None, f"the search ended before it drew {more_than}+ candidates"
        seen += chunk


@pytest.mark.parametrize("change", ["edited", "deleted", "fifo"])
def test_problem_file_changed_during_the_search_changes_nothing(tmp_path, change):
    """The problem file is read once, at the start: edited (other torque limits, another name),
    deleted or replaced by a FIFO while ``optimize`` searches, the run ends as it would have
    (no hang, no error) and the winner file it writes reproduces the best it reports."""
    problem = tmp_path / "p.toml"
    original = (REPO / "examples" / "example1_search.toml").read_text()
    problem.write_text(original)
    out = tmp_path / "out"
    proc, drawn = _start_search(problem, out)
    try:
        before = _candidates_drawn(drawn)
        problem.unlink()
        if change == "edited":
            problem.write_text(original.replace("[50.0, 30.0, 10.0]", "[5.0, 3.0, 1.0]")
                               .replace('name = "example 1, start searched"', 'name = "edited"'))
        elif change == "fifo":
            os.mkfifo(problem)
        _candidates_drawn(drawn, before)  # the change came during the search, not after it
        stdout, _ = proc.communicate(timeout=SOLVE_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stdout
    report = json.loads((out / "s.json").read_text())
    winner = out / "p_optimized.toml"
    written = tomllib.loads(winner.read_text())  # the file as it was read, not as it is now
    assert written["name"] == "example 1, start searched (optimized)"
    assert written["torque_limits"]["limits"] == [50.0, 30.0, 10.0]
    solved = run(["solve", winner, "--json", tmp_path / "w.json"])
    assert solved.returncode == 0, solved.stderr
    again = json.loads((tmp_path / "w.json").read_text())
    assert again["duration_s"] == report["best_duration_s"]


# ------------------------------------------------------------------ the TOML reader
@pytest.mark.parametrize(
    "text, pattern",
    [
        pytest.param('name = "x"\na = ' + "[" * 5000 + "]" * 5000, r"nested more than 16 deep",
                     id="deep-arrays"),
        pytest.param('name = "x"\na = ' + "{b = " * 5000 + "1" + "}" * 5000,
                     r"nested more than 16 deep", id="deep-inline-tables"),
        pytest.param('name = "x"\na = ' + "[" * 300 + "]" * 300, r"nested more than 16 deep",
                     id="deep-within-the-parser"),
        pytest.param(problem_text().replace("length = 0.5", "length = " + "1" * 5000),
                     r"an integer has more digits than can be read", id="5000-digits"),
        pytest.param(problem_text().replace("length = 0.5", "length = 0x" + "f" * 5000),
                     r"path\.length must be finite; got an integer of about 6021 digits",
                     id="huge-hex"),
        pytest.param(problem_text().replace("length = 0.5", "length = " + "9" * 4000),
                     r"path\.length must be finite; got an integer of 4000 digits",
                     id="4000-digits"),
        pytest.param(problem_text().replace("[0.0, -1.0]", "[" + ", ".join(["1.0"] * 20000) + "]"),
                     r"path\.direction must have 2 numbers; got 20000 \(\[20000 numbers\]\)$",
                     id="20000-numbers"),
        pytest.param(problem_text().replace('kind = "line"', 'kind = "' + "k" * 200_000 + '"'),
                     r"path\.kind must be one of .*; got 'k{200}'…\(200000 characters\)$",
                     id="200-kB-string"),
        pytest.param(problem_text() + "x" * (1 << 20), r"larger than 1024 KiB", id="too-large"),
    ],
)
def test_hostile_problem_files_are_problem_file_errors(tmp_path, text, pattern):
    problem = tmp_path / "p.toml"
    problem.write_text(text)
    proc = run(["solve", problem, "--json", tmp_path / "out.json"], timeout=60)
    assert_refused(proc, pattern)
    assert len(proc.stderr) < 1200
    assert entries(tmp_path) == ["p.toml"]


@pytest.mark.parametrize("command", [["solve"], ["optimize", "--budget", "12"], ["inspect"]])
@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_problem_file_that_is_a_fifo_or_device_is_refused_without_blocking(tmp_path, command,
                                                                           kind):
    """Refused up front, in one line, by every command that reads a problem file: nothing is
    read from it (a FIFO would block, /dev/zero would never end)."""
    target = tmp_path / "p.toml"
    if kind == "fifo":
        os.mkfifo(target)
    else:
        char_device(target, "/dev/zero")
    what = r"a FIFO \(named pipe\)" if kind == "fifo" else "a character device"
    hint = ("give a URDF or a problem file" if command == ["inspect"] else
            r"give a \.toml file")
    proc = run([command[0], target, *command[1:]], timeout=REFUSAL_S, cwd=tmp_path)
    assert_refused(proc, rf"is {what}, not a regular file; {hint}$")
    assert entries(tmp_path) == ["p.toml"]


def test_non_utf8_problem_file(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_bytes(b'name = "\xff"\n')
    assert_refused(run(["solve", problem], timeout=REFUSAL_S),
                   r"not UTF-8 text \(byte 0xff at offset 8\); save it as UTF-8")


# ------------------------------------------------------------------ one line, always
def test_newline_in_a_path_cannot_forge_an_error_line(tmp_path):
    proc = run(["solve", str(tmp_path / "a\nerror: forged") + ".toml"], timeout=REFUSAL_S)
    assert_refused(proc, r"a\\nerror: forged\.toml' not found")
    assert proc.stderr.count("error:") == 2  # ours, and the escaped forgery in the same line


def test_newline_entity_in_a_urdf_name_cannot_forge_an_error_line(tmp_path):
    text = (models_dir() / "three_link_planar.urdf").read_text()
    text = text.replace('"link3"', '"link3&#10;error: forged"')  # the link and its joint
    (tmp_path / "arm.urdf").write_text(text)
    problem = tmp_path / "p.toml"
    problem.write_text(problem_text(urdf="arm.urdf").replace("[robot]\n",
                                                             '[robot]\ntip_frame = "hand"\n'))
    proc = run(["solve", problem], timeout=SOLVE_S)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "link3\\nerror: forged" in proc.stderr


def test_non_utf8_file_name_is_escaped_in_the_summary(tmp_path):
    folder = os.fsencode(tmp_path)
    problem = folder + b"/p\xff.toml"  # no name key: the name is the file's stem
    with open(problem, "wb") as handle:
        handle.write(problem_text().replace('name = "hostile"\n', "").encode())
    proc = subprocess.run([*CLI, "solve", os.fsdecode(problem)], capture_output=True,
                          text=True, timeout=SOLVE_S)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("p\\xff: line")


# ------------------------------------------------------------------ the live viewer's lifecycle
def _listening_ports(pid: int) -> set[int]:
    """TCP ports that process ``pid`` listens on (its socket inodes in /proc/net/tcp*)."""
    inodes = set()
    with_fds = Path(f"/proc/{pid}/fd")
    for fd in with_fds.iterdir() if with_fds.exists() else ():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return {port for port, inode in _listeners() if inode in inodes}


def _listeners() -> list[tuple[int, str]]:
    """(port, socket inode) of every listening TCP socket (from /proc/net, as test_replay)."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A":  # LISTEN
                found.append((int(fields[1].split(":")[1], 16), fields[9]))
    return found


def _children(pid: int) -> list[int]:
    kids = []
    for stat_file in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat_file.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat_file.parent.name))
    return kids


def _gone(pid: int) -> bool:
    """The process has exited (reaped, or a zombie that holds no sockets)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.parametrize("signum, code, stderr", [
    (signal.SIGTERM, 128 + signal.SIGTERM, "terminated (SIGTERM)\n"),
    (signal.SIGHUP, 128 + signal.SIGHUP, "terminated (SIGHUP)\n"),
    (signal.SIGINT, 0, ""),  # Ctrl-C is how the viewer is meant to be stopped
    (signal.SIGKILL, -signal.SIGKILL, ""),  # no cleanup possible: the server notices itself
])
def test_replay_serve_leaves_no_listener_after_a_signal(signum, code, stderr):
    port = _free_port()
    proc = subprocess.Popen([*CLI, "replay", "example1", "--serve", "--port", str(port),
                             "--grid-points", "300", "--fps", "30"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_signals)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    try:
        deadline = time.monotonic() + SOLVE_S
        while True:
            line = lines.get(timeout=max(0.1, deadline - time.monotonic()))
            if "press Ctrl-C to stop" in line:
                break
        (bridge,) = _children(proc.pid)
        ports = _listening_ports(bridge)
        assert port in ports and len(ports) >= 2, ports  # HTTP/WebSocket and ZMQ
        proc.send_signal(signum)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    assert proc.returncode == code, err
    assert err == stderr
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not (_gone(bridge) and
                                               not ports & {p for p, _ in _listeners()}):
        time.sleep(0.1)
    assert _gone(bridge), "the meshcat server outlived the command"
    assert not ports & {p for p, _ in _listeners()}, "a port is still listening"
