r"""Trajectory files: the time-optimal motion as a controller streams it, as CSV, NPZ or ROS YAML.

A file holds one row per control period 1 / rate: K = ceil(t_f rate) + 1 rows at exactly
t_k = k / rate, k = 0 .. K - 1, so that a loop at that rate plays the rows as they are. The
solved duration t_f is rarely a whole number of periods: the rows are those of the motion slowed
by the uniform time scale kappa = (K - 1) / (rate t_f) <= 1 + 1 / (rate t_f), which ends at rest
on the last row, t_{K-1} = (K - 1) / rate (:mod:`redundant_toc.stream`; velocities scale by
1/kappa, accelerations by 1/kappa^2, jerks by 1/kappa^3, so every limit still holds). Columns, all
in SI units, joints in URDF order:

=========  ======  ==========================================
column     shape   meaning
=========  ======  ==========================================
t          (K,)    time, s (k / rate)
s          (K,)    path parameter (arc length), m
sd         (K,)    path speed ds/dt, m/s
sdd        (K,)    path acceleration d2s/dt2, m/s^2
q          (K, n)  joint angles, rad
qd         (K, n)  joint velocities q' sd, rad/s
qdd        (K, n)  joint accelerations q' sdd + q'' sd^2, rad/s^2
tau        (K, n)  joint torques (RNEA), N*m
=========  ======  ==========================================

``.csv``: one header line ``t,s,sd,sdd,q1,...,qn,qd1,...,qdn,qdd1,...,qddn,tau1,...,taun`` and
one line per sample, every float written as its shortest round-trip repr (no precision lost).
``.npz``: one array per column group as above, plus ``joint_names`` (n,) from the URDF.
``.yaml`` (or ``.yml``): a ROS ``trajectory_msgs/msg/JointTrajectory`` as ``ros2 topic echo``
prints it (:mod:`redundant_toc.io.ros_trajectory`): ``joint_names`` and one point per row with
positions, velocities, accelerations, effort and ``time_from_start`` -- the message a
``joint_trajectory_controller`` takes.

Every file goes through :func:`redundant_toc.output.write_atomic`: a refused or failed write
leaves no file (or the old one) behind.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..constants import CONTROLLER_RATE_HZ
from ..errors import OptionError, OutputError
from ..output import write_atomic

if TYPE_CHECKING:
    from ..trajectory import TrajectorySample

#: file formats by (lower-case) extension
FORMATS = (".csv", ".npz", ".yaml", ".yml")

#: a file longer than this is refused (a sample costs 0.1-0.3 ms: 5e6 rows are minutes of RNEA)
MAX_ROWS = 5_000_000

#: rows sampled and written at a time; bounds the memory of a CSV write to a few MB
CHUNK_ROWS = 20_000

#: column groups in file order; the first four are (K,), the others (K, n)
SCALAR_COLUMNS = ("t", "s", "sd", "sdd")
JOINT_COLUMNS = ("q", "qd", "qdd", "tau")


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise OutputError(
            f"cannot write a trajectory to {path}: unsupported extension "
            f"{repr(suffix) if suffix else '(none)'}; use .csv, .npz or .yaml"
        )
    return suffix


def _check_rate(rate_hz: float) -> float:
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise OptionError(f"the trajectory rate must be a number in Hz; got {rate_hz!r}") from None
    if not (math.isfinite(rate) and rate > 0.0):
        raise OptionError(f"the trajectory rate must be positive and finite; got {rate_hz} Hz")
    return rate


def _round_down(x: float, digits: int = 3) -> float:
    """``x`` > 0 rounded down to ``digits`` significant digits (a limit safe to quote)."""
    unit = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.floor(x / unit) * unit


def check_trajectory_output(path: str | Path, rate_hz: float = CONTROLLER_RATE_HZ) -> str:
    """Refuse a trajectory output before any work is done: extension, folder, rate.

    Args:
        path: the file to write; its extension picks the format.
        rate_hz: samples per second of trajectory time, Hz.

    Returns:
        The format, ``".csv"``, ``".npz"``, ``".yaml"`` or ``".yml"``.

    Raises:
        OutputError: the extension is not .csv, .npz or .yaml, or the path is a folder.
        OptionError: ``rate_hz`` is not a finite number > 0.
    """
    path = Path(path)
    fmt = _format(path)
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder; give a file name")
    _check_rate(rate_hz)
    return fmt


def sample_count(duration_s: float, rate_hz: float) -> int:
    """Rows K = ceil(t_f rate) + 1 of a trajectory of ``duration_s`` (s) at ``rate_hz`` (Hz).

    Raises:
        OptionError: ``rate_hz`` is not finite and > 0, or K would exceed :data:`MAX_ROWS`
            (the message gives the highest rate that fits).
        OutputError: ``duration_s`` is not a finite number >= 0.
    """
    rate = _check_rate(rate_hz)
    duration = float(duration_s)
    if not (math.isfinite(duration) and duration >= 0.0):
        raise OutputError(f"cannot sample a trajectory of duration {duration_s} s")
    rows = max(1, math.ceil(duration * rate)) + 1  # a row per control period, both ends
    if rows > MAX_ROWS:
        most = _round_down((MAX_ROWS - 1) / duration)
        raise OptionError(
            f"a trajectory of {duration:.6g} s at {rate:g} Hz would have {rows:,} rows, more "
            f"than {MAX_ROWS:,}; lower the rate (--rate) to at most {most:g} Hz"
        )
    return rows


def _chunks(trajectory, rows: int, rate_hz: float) -> Iterator[tuple[int, TrajectorySample]]:
    """``(first_row, TrajectorySample)`` of the stream (the trajectory slowed to end on a control
    period, :func:`redundant_toc.stream.on_period`) at t_k = k / rate, :data:`CHUNK_ROWS` rows at
    a time."""
    from ..stream import on_period  # not at import: refusing an output loads no robot

    stream = on_period(trajectory, rate_hz)
    for start in range(0, rows, CHUNK_ROWS):
        stop = min(start + CHUNK_ROWS, rows)
        t = np.arange(start, stop, dtype=float) / rate_hz
        yield start, stream.sample(t)


def csv_header(n: int) -> str:
    """The CSV header line (no newline) for an arm of ``n`` joints."""
    names = list(SCALAR_COLUMNS)
    for group in JOINT_COLUMNS:
        names += [f"{group}{j}" for j in range(1, n + 1)]
    return ",".join(names)


def _write_csv(trajectory, rows: int, n: int, rate_hz: float, tmp: Path) -> None:
    with open(tmp, "w", encoding="ascii", newline="") as handle:
        handle.write(csv_header(n) + "\n")
        for _, sample in _chunks(trajectory, rows, rate_hz):
            block = np.column_stack(
                [getattr(sample, c) for c in SCALAR_COLUMNS]
                + [getattr(sample, c) for c in JOINT_COLUMNS]
            )
            # repr of a Python float is the shortest string that reads back to the same double
            handle.write("".join(",".join(map(repr, row)) + "\n" for row in block.tolist()))


def _write_npz(trajectory, rows: int, n: int, rate_hz: float, tmp: Path) -> None:
    # NPZ members are whole arrays: they are filled chunk by chunk and held once (8 bytes per
    # value, the file's size), never as the several temporaries of one big sample() call
    # Any: np.savez's stubs would take a ** member for its allow_pickle flag
    arrays: dict[str, Any] = {c: np.empty(rows) for c in SCALAR_COLUMNS}
    arrays.update({c: np.empty((rows, n)) for c in JOINT_COLUMNS})
    for start, sample in _chunks(trajectory, rows, rate_hz):
        for c in SCALAR_COLUMNS + JOINT_COLUMNS:
            value = getattr(sample, c)
            arrays[c][start:start + len(value)] = value
    arrays["joint_names"] = np.array(trajectory.robot.joints.names, dtype=str)
    with open(tmp, "wb") as handle:  # a handle: np.savez would append .npz to a bare name
        np.savez(handle, **arrays)


def _write_yaml(trajectory, rows: int, n: int, rate_hz: float, tmp: Path) -> None:
    from .ros_trajectory import write_joint_trajectory_yaml

    chunks = ((s.t, s.q, s.qd, s.qdd, s.tau) for _, s in _chunks(trajectory, rows, rate_hz))
    with open(tmp, "w", encoding="utf-8", newline="\n") as handle:
        write_joint_trajectory_yaml(handle, trajectory.robot.joints.names, chunks)


def write_trajectory(trajectory, path: str | Path, rate_hz: float = CONTROLLER_RATE_HZ) -> int:
    """Stream ``trajectory`` at ``rate_hz`` (rows at t_k = k / rate, the motion slowed to end on
    a period) and write it to ``path``, atomically.

    Args:
        trajectory: a :class:`redundant_toc.trajectory.Trajectory`.
        path: output file; ``.csv``, ``.npz`` or ``.yaml`` (see the module docstring).
        rate_hz: the controller's rate, Hz: one row per period 1 / rate_hz.

    Returns:
        K, the number of samples (rows) written.

    Raises:
        OutputError: unsupported extension, the path is a folder, or the file cannot be written.
        OptionError: ``rate_hz`` is not finite and > 0, or the file would exceed
            :data:`MAX_ROWS` rows (the message says how far to lower the rate).
    """
    path = Path(path)
    fmt = check_trajectory_output(path, rate_hz)
    rows = sample_count(trajectory.duration_s, rate_hz)
    n = len(trajectory.robot.joints.names)
    writer = {".csv": _write_csv, ".npz": _write_npz}.get(fmt, _write_yaml)
    rate = _check_rate(rate_hz)
    write_atomic(path, lambda tmp: writer(trajectory, rows, n, rate, tmp))
    return rows


def read_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """Read a file written by :func:`write_trajectory`.

    Args:
        path: a ``.csv``, ``.npz`` or ``.yaml`` trajectory file.

    Returns:
        ``t, s, sd, sdd`` (K,) and ``q, qd, qdd, tau`` (K, n) in s, m, m/s, m/s^2, rad, rad/s,
        rad/s^2, N*m; from an NPZ also ``joint_names`` (n,) (a CSV does not carry them); from a
        YAML ``t``, ``q``, ``qd``, ``qdd``, ``tau`` and ``joint_names`` (a JointTrajectory holds
        no path parameter).

    Raises:
        OutputError: unsupported extension, or the file is not a trajectory file (wrong header
            or members).
    """
    path = Path(path)
    fmt = _format(path)
    if fmt in (".yaml", ".yml"):
        from .ros_trajectory import read_joint_trajectory_yaml

        msg = read_joint_trajectory_yaml(path)
        return {"t": msg["t"], "q": msg["positions"], "qd": msg["velocities"],
                "qdd": msg["accelerations"], "tau": msg["effort"],
                "joint_names": np.array(msg["joint_names"], dtype=str)}
    if fmt == ".npz":
        with np.load(path, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
        missing = [c for c in SCALAR_COLUMNS + JOINT_COLUMNS if c not in out]
        if missing:
            raise OutputError(f"{path} is not a trajectory file: no {', '.join(missing)}")
        return out
    with open(path, encoding="ascii") as handle:
        header = handle.readline().rstrip("\r\n")
    width = len(header.split(","))
    n = (width - len(SCALAR_COLUMNS)) // len(JOINT_COLUMNS)
    if n < 1 or header != csv_header(n):
        raise OutputError(
            f"{path} is not a trajectory file: its header {header[:60]!r} is not "
            f"'t,s,sd,sdd,q1,...,tau<n>'"
        )
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2).reshape(-1, width)
    out = {c: table[:, k] for k, c in enumerate(SCALAR_COLUMNS)}
    base = len(SCALAR_COLUMNS)
    for k, c in enumerate(JOINT_COLUMNS):
        out[c] = table[:, base + k * n: base + (k + 1) * n]
    return out
