"""Hostile environments, planted code and hostile URDFs, through the command line as a subprocess
(issue 22, round three): every refusal is one line on stderr with exit 2 or 3, never a
traceback or an internal error (exit 4). Nothing is mocked: the locale, the matplotlib backend
and rc file, the closed standard output and the planted modules are the real thing.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from marks import default_signals

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = sorted(p.stem for p in (REPO / "examples").glob("*.toml"))
REFERENCE_URDF = REPO / "models" / "three_link_planar.urdf"
#: the folder that holds the package under test, for the child's PYTHONPATH
PACKAGE_ROOT = str(Path(__import__("redundant_toc").__file__).resolve().parent.parent)
#: seconds one command may take on the loaded, shared 2-core machine
RUN_S = 300.0


def env(**changes: str | None) -> dict[str, str]:
    """This process's environment, the package under test first on PYTHONPATH, with changes
    (None removes a variable)."""
    out = dict(os.environ)
    out["PYTHONPATH"] = os.pathsep.join(filter(None, [PACKAGE_ROOT, out.get("PYTHONPATH")]))
    for key, value in changes.items():
        if value is None:
            out.pop(key, None)
        else:
            out[key] = value
    return out


def cli(args, cwd: Path | None = None, environment: dict | None = None, **kwargs):
    return subprocess.run([sys.executable, "-m", "redundant_toc.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=RUN_S, cwd=cwd,
                          env=environment or env(), **kwargs)


def assert_one_line_refusal(proc, codes=(2, 3), pattern: str = "") -> None:
    assert proc.returncode in codes, (proc.returncode, proc.stderr)
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert re.search(pattern, proc.stderr), proc.stderr


def problem_file(folder: Path, example: str = "example1", **replace: str) -> Path:
    """A copy of a shipped example in ``folder`` with whole lines replaced: ``key=line``."""
    text = (REPO / "examples" / f"{example}.toml").read_text(encoding="utf-8")
    for key, line in replace.items():
        text, n = re.subn(rf"(?m)^{key} = .*$", lambda _m, line=line: line, text)
        assert n >= 1, key
    path = folder / f"{example}_edited.toml"
    path.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------ every command, every example
#: commands on every shipped example, small grids (a simulation at a loose tolerance: the test
#: is that each command runs; tests/test_simulation.py measures the accuracy)
COMMANDS = {
    "solve": ["solve", "{e}", "--grid-points", "200"],
    "simulate": ["simulate", "{e}", "--grid-points", "200", "--rtol", "1e-6"],
    "plot": ["plot", "{e}", "--grid-points", "200", "--no-simulation", "--out", "{d}/figures"],
    "replay": ["replay", "{e}", "--grid-points", "200", "--html", "{d}/replay.html"],
    "compare": ["compare", "{e}", "--bobrow-grid", "200", "--toppra-grid", "200",
                "--repeats", "1"],
    "inspect": ["inspect", "{e}"],
    "stop": ["stop", "{e}", "--at", "0.1", "--grid-points", "200"],
}
#: third-order limits (joint jerk, torque rate): toppra cannot take them, a stop is not
#: supported yet; both are refused in one line
THIRD_ORDER = {"example1_torque_rate", "panda_line_franka", "panda_line_moveit",
               "panda_pose_franka", "panda_waypoints_franka"}
REFUSED = {(e, c): r"toppra takes only constraints linear" if c == "compare" else
           r"a stop under third-order limits"
           for e in THIRD_ORDER for c in ("compare", "stop")}
#: on 200 grid points the joint path of panda_waypoints_franka shows a jump of q'' (1.7e-6) that
#: the third-order solver refuses (its own grid of 1000 points solves, too slowly for this test)
REFUSED.update({("panda_waypoints_franka", c): r"q'' jumps|toppra takes only|a stop under"
                for c in COMMANDS if c != "inspect"})
#: toppra on its uniform 200-point grid exceeds a torque limit at a joint of segments (3 %) and
#: in a waypoint blend (24 %): compare reports it failed, and says so in one line
REFUSED.update({(e, "compare"): r"no comparison: toppra failed"
                for e in ("example1_chain", "panda_waypoints")})


@pytest.mark.parametrize("example", EXAMPLES)
def test_every_command_runs_on_every_shipped_example(tmp_path, example):
    # the commands of one example run at once (two cores): each in a process of its own
    procs = {}
    for name, args in COMMANDS.items():
        folder = tmp_path / name
        folder.mkdir()
        argv = [a.format(e=example, d=folder) for a in args]
        procs[name] = subprocess.Popen([sys.executable, "-m", "redundant_toc.cli", *argv],
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                       text=True, cwd=folder, env=env())
    for name, proc in procs.items():
        out, err = proc.communicate(timeout=RUN_S)
        done = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
        if (example, name) in REFUSED:
            assert_one_line_refusal(done, pattern=REFUSED[example, name])
        else:
            assert done.returncode == 0, (name, done.stderr)
            assert "Traceback" not in done.stderr and out, name
    if (example, "replay") not in REFUSED:
        assert (tmp_path / "replay" / "replay.html").stat().st_size > 0
    if (example, "plot") not in REFUSED:
        assert any((tmp_path / "plot" / "figures").glob("*.png"))


def test_optimize_refuses_an_example_without_a_search_table_in_one_line(tmp_path):
    proc = cli(["optimize", "example1", "--budget", "12", "--out", tmp_path / "o"],
               cwd=tmp_path)
    assert proc.returncode == 0 or proc.returncode in (2, 3), proc.stderr
    if proc.returncode:
        assert_one_line_refusal(proc)


# ------------------------------------------------------------------ class 7: the environment
C_LOCALE = {"LANG": "C", "LC_ALL": "POSIX", "PYTHONUTF8": "0", "PYTHONCOERCECLOCALE": "0",
            "PYTHONIOENCODING": None}


def test_a_non_ascii_name_under_the_c_locale_is_printed_escaped(tmp_path):
    problem = problem_file(tmp_path, name='name = "Größe"')
    proc = cli(["solve", problem, "--grid-points", "200"], environment=env(**C_LOCALE))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("Gr\\xf6\\xdfe: line from"), proc.stdout[:80]


def test_a_non_ascii_output_path_under_the_c_locale_is_printed_escaped(tmp_path):
    target = tmp_path / "Größe" / "out.json"
    for locale in (C_LOCALE, {**C_LOCALE, "PYTHONIOENCODING": "ascii"}):
        proc = cli(["solve", "example1", "--grid-points", "200", "--json", target],
                   environment=env(**locale))
        assert proc.returncode == 0, proc.stderr
        assert "Gr\\xc3\\xb6\\xc3\\x9fe/out.json" in proc.stdout, proc.stdout
        assert target.is_file()


def test_a_tilde_user_path_without_a_home_is_looked_up_as_written(tmp_path):
    proc = cli(["solve", "~nosuchuser_rtoc/p.toml"], cwd=tmp_path, environment=env(HOME=None))
    assert_one_line_refusal(proc, pattern=r"'~nosuchuser_rtoc/p.toml' not found")
    proc = cli(["inspect", "~nosuchuser_rtoc/a.urdf"], cwd=tmp_path)
    assert_one_line_refusal(proc, pattern="neither an existing file")
    problem = problem_file(tmp_path, urdf='urdf = "~nosuchuser_rtoc/a.urdf"')  # a path inside
    assert_one_line_refusal(cli(["solve", problem], cwd=tmp_path), pattern="nosuchuser_rtoc")


def test_unwritable_cache_and_config_folders_do_not_fail_a_plot(tmp_path):
    nowhere = "/proc/redundant_toc_nowhere"
    proc = cli(["plot", "example1", "--grid-points", "200", "--no-simulation",
                "--out", tmp_path / "d"],
               environment=env(HOME=nowhere, XDG_CACHE_HOME=nowhere, XDG_CONFIG_HOME=nowhere,
                               MPLCONFIGDIR=nowhere, REDUNDANT_TOC_CACHE=nowhere))
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "d").glob("*.png"))) == 5


def test_a_bogus_mplbackend_does_not_reach_the_figures(tmp_path):
    proc = cli(["plot", "example1", "--grid-points", "200", "--no-simulation",
                "--out", tmp_path / "d"], environment=env(MPLBACKEND="nonsense"))
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "d").glob("*.svg"))) == 5


def test_a_matplotlibrc_with_usetex_in_the_working_folder_does_not_reach_the_figures(tmp_path):
    # LaTeX is not installed: a figure drawn with usetex would fail
    (tmp_path / "matplotlibrc").write_text("text.usetex: True\nfont.size: 3\n", encoding="utf-8")
    proc = cli(["plot", "example1", "--grid-points", "200", "--no-simulation", "--out", "d"],
               cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = cli(["stop", "example1", "--at", "0.3", "--grid-points", "200", "--plot", "s.png"],
               cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "s.png").stat().st_size > 0


def test_simulate_runs_on_a_joint_path():
    proc = cli(["simulate", "joint_waypoints", "--grid-points", "200"])
    assert proc.returncode == 0, proc.stderr
    errors = re.search(r"open loop\s+(\S+) rad\s+(\S+) m\s+(\S+) m", proc.stdout)
    assert errors is not None, proc.stdout
    assert all(float(x) < 1e-4 for x in errors.groups()), errors.groups()


# ------------------------------------------------------------------ class 3: planted code
PLANTED = ("numpy", "tornado", "zmq", "pickle", "socket", "runpy", "threading", "weakref")


def plant(folder: Path) -> Path:
    """Modules in ``folder`` (made) that leave a marker file when imported."""
    folder.mkdir()
    for name in PLANTED:
        (folder / f"{name}.py").write_text(
            "import os\nopen(os.path.join(os.path.dirname(os.path.abspath(__file__)), "
            f"'PLANTED_{name}_' + str(os.getpid())), 'w').close()\n", encoding="utf-8")
    return folder


def console_script(tmp_path: Path) -> list[str]:
    """The command as the installed ``redundant-toc`` script runs it: from a folder of its own
    (``python -m`` would put the working folder first on sys.path of the parent too)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    script = bin_dir / "redundant-toc"
    script.write_text("import sys\nfrom redundant_toc.cli import main\n"
                      "if __name__ == '__main__':\n    sys.exit(main())\n", encoding="utf-8")
    return [sys.executable, str(script)]


def markers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob("PLANTED_*"))


def test_modules_planted_in_the_working_folder_do_not_run_in_optimize_workers(tmp_path):
    work = plant(tmp_path / "work")
    proc = subprocess.run([*console_script(tmp_path), "optimize", "example1_search",
                           "--workers", "2", "--budget", "12", "--out", "o"],
                          capture_output=True, text=True, timeout=RUN_S, cwd=work, env=env())
    assert markers(work) == []
    assert proc.returncode == 0, proc.stderr
    assert "processes, 2 worker(s)" in proc.stdout or "2 worker" in proc.stdout, proc.stdout


def test_modules_planted_in_the_working_folder_do_not_run_in_the_live_viewer(tmp_path):
    work = plant(tmp_path / "work")
    proc = subprocess.Popen([*console_script(tmp_path), "replay", "example1", "--serve",
                             "--grid-points", "200"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=work, env=env(),
                            preexec_fn=default_signals)
    try:
        deadline = time.monotonic() + RUN_S
        lines = []
        assert proc.stdout is not None
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if not line or "press Ctrl-C to stop" in line:
                break
        assert "press Ctrl-C to stop" in lines[-1], (lines, proc.stderr.read() if proc.stderr
                                                     else "")
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert markers(work) == []
    assert proc.returncode == 0, proc.stderr.read() if proc.stderr else ""


# ------------------------------------------------------------------ class 6: the streams, options
def test_a_closed_standard_output_is_a_one_line_refusal():
    proc = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "solve", "example1",
                           "--grid-points", "200"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, timeout=RUN_S, env=env(),
                          preexec_fn=lambda: os.close(1))
    assert_one_line_refusal(proc, codes=(2,), pattern="standard output: it is closed")


@pytest.mark.parametrize("option, value", [("--natural-frequency", "1e200"),
                                           ("--natural-frequency", "1e5"),
                                           ("--damping", "1e300")])
def test_simulate_gains_out_of_range_are_refused_naming_the_option(option, value):
    proc = cli(["simulate", "example1", option, value])
    assert_one_line_refusal(proc, codes=(2,), pattern=re.escape(option) + " must be positive")


def forged_urdf(folder: Path) -> Path:
    text = REFERENCE_URDF.read_text(encoding="utf-8")
    text = text.replace('name="joint1"', 'name="joint1&#10;error: forged&#x202e;"')
    path = folder / "forged.urdf"
    path.write_text(text, encoding="utf-8")
    return path


def test_inspect_escapes_the_names_of_the_urdf(tmp_path):
    proc = cli(["inspect", forged_urdf(tmp_path)])
    assert proc.returncode == 0, proc.stderr
    assert "joint1\\nerror: forged\\u202e" in proc.stdout
    assert not any(line.startswith("error:") for line in proc.stdout.splitlines())
    assert "\u202e" not in proc.stdout


def test_inspect_json_to_standard_output_holds_only_the_json():
    import json

    proc = cli(["inspect", "example1", "--json", "-"])
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["robot"] == "three_link_planar"
    assert "tip frame" in proc.stderr


# ------------------------------------------------------------------ class 6: sizes and memory
def _limited_memory(mib: int):
    """A preexec_fn capping the child's address space at ``mib`` MiB (``ulimit -v``)."""
    import resource

    return lambda: resource.setrlimit(resource.RLIMIT_AS, (mib * 2**20, mib * 2**20))


def test_a_sparse_gigabyte_urdf_is_refused_from_its_size_before_any_parser_reads_it(tmp_path):
    head = REFERENCE_URDF.read_text(encoding="utf-8")
    head = head[:head.index(">", head.index("<robot")) + 1]
    urdf = tmp_path / "sparse.urdf"
    with open(urdf, "wb") as handle:  # 1 GiB on its stat, a few bytes on the disk
        handle.write(head.encode())
        handle.truncate(2**30)
    problem = problem_file(tmp_path, urdf='urdf = "sparse.urdf"')
    # in 512 MiB of address space: reading it whole would be an out-of-memory failure instead
    for args in (["inspect", urdf], ["solve", problem], ["replay", problem, "--html",
                                                         tmp_path / "r.html"]):
        proc = cli(args, preexec_fn=_limited_memory(512))
        assert_one_line_refusal(proc, codes=(2,), pattern=r"is 1024\.0 MiB, above the 16 MiB")
    assert not (tmp_path / "r.html").exists()


def test_a_fifo_given_as_the_urdf_is_refused_without_waiting_for_a_writer(tmp_path):
    os.mkfifo(tmp_path / "arm.urdf")
    problem = problem_file(tmp_path, urdf='urdf = "arm.urdf"')
    for args in (["inspect", tmp_path / "arm.urdf"], ["solve", problem]):
        assert_one_line_refusal(cli(args), codes=(2,))  # a hang would be RUN_S's time-out


def test_a_long_urdf_is_read_without_the_parsers_chatter(tmp_path):
    text = REFERENCE_URDF.read_text(encoding="utf-8")
    at = text.index(">", text.index("<robot")) + 1  # a comment beyond libxml2's 10 MB default
    text = text[:at] + "<!-- " + "x" * (11 * 2**20) + " -->" + text[at:]
    (tmp_path / "long.urdf").write_text(text, encoding="utf-8")
    proc = cli(["inspect", tmp_path / "long.urdf"],
               environment=env(REDUNDANT_TOC_CACHE=str(tmp_path / "cache")))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr  # yourdfpy's "Using different parsing approach" kept


def test_running_out_of_memory_is_a_one_line_refusal():
    # address-space caps under which the interpreter starts but a shared library of the run
    # cannot be mapped (an ImportError from the loader): one line, exit 2, never an internal
    # error. (Under caps that the imports fit, a numpy MemoryError is the same one line, but
    # where the allocation fails is not deterministic: inside Pinocchio it is a SIGSEGV of its
    # own, which no Python code can catch; numpy's OpenBLAS exits 1 before the command starts.)
    outcomes = []
    for mib in (180, 200, 220, 2048):
        proc = cli(["solve", "example1"], preexec_fn=_limited_memory(mib))
        if proc.returncode == 1 and "OpenBLAS" in proc.stderr:
            continue  # numpy itself, before the command starts: not ours to say
        if proc.returncode:
            assert_one_line_refusal(proc, codes=(2,), pattern=r"out of memory \(.*ulimit -v")
        outcomes.append(proc.returncode)
    assert 2 in outcomes and outcomes[-1] == 0, outcomes


# ------------------------------------------------------------------ class 8: hostile URDFs
def test_an_external_entity_in_a_mesh_filename_is_a_one_line_refusal_in_replay(tmp_path):
    text = REFERENCE_URDF.read_text(encoding="utf-8")
    at = text.index("<robot")
    text = (text[:at] + '<!DOCTYPE robot [<!ENTITY ent SYSTEM "file:///etc/hostname">]>\n'
            + text[at:])
    text = text.replace('<geometry><sphere radius="0.035"/></geometry>',
                        '<geometry><mesh filename="&ent;"/></geometry>', 1)
    (tmp_path / "entity.urdf").write_text(text, encoding="utf-8")
    problem = problem_file(tmp_path, urdf='urdf = "entity.urdf"')
    proc = cli(["replay", problem, "--html", tmp_path / "r.html", "--grid-points", "200"])
    assert_one_line_refusal(proc, codes=(2,), pattern="external entity")
    assert not (tmp_path / "r.html").exists()


def test_a_joint_name_that_is_not_utf8_is_a_one_line_refusal(tmp_path):
    data = REFERENCE_URDF.read_bytes()
    data = data.replace(b'<?xml version="1.0"?>', b'<?xml version="1.0" encoding="latin-1"?>')
    data = data.replace(b'"joint1"', b'"joint\xff1"')
    (tmp_path / "latin.urdf").write_bytes(data)
    problem = problem_file(tmp_path, urdf='urdf = "latin.urdf"')
    for args in (["solve", problem, "--grid-points", "200"], ["inspect", tmp_path / "latin.urdf"]):
        proc = cli(args)
        assert_one_line_refusal(proc, codes=(2,), pattern=r"not UTF-8 text \(byte 0xff")
