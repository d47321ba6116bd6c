r"""Trajectory files: the time-optimal motion sampled uniformly in time, as CSV or NPZ.

A file holds K rows, at t_k = k t_f / (K - 1) for k = 0 .. K - 1 with K = ceil(t_f rate) + 1, the
grid of :meth:`redundant_toc.trajectory.Trajectory.resample` (first sample at t = 0, last exactly
at t_f, spacing t_f / (K - 1) <= 1 / rate). Columns, all in SI units, joints in URDF order:

=========  ======  ==========================================
column     shape   meaning
=========  ======  ==========================================
t          (K,)    time, s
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

Every file goes through :func:`redundant_toc.io.output.write_atomic`: a refused or failed write
leaves no file (or the old one) behind.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ..errors import OptionError, OutputError
from .output import write_atomic

#: file formats by (lower-case) extension
FORMATS = (".csv", ".npz")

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
            f"{repr(suffix) if suffix else '(none)'}; use .csv or .npz"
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


def check_trajectory_output(path: str | Path, rate_hz: float = 1000.0) -> str:
    """Refuse a trajectory output before any work is done: extension, folder, rate.

    Args:
        path: the file to write; its extension picks the format.
        rate_hz: samples per second of trajectory time, Hz.

    Returns:
        The format, ``".csv"`` or ``".npz"``.

    Raises:
        OutputError: the extension is not .csv or .npz, or the path is a folder.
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
    rows = math.ceil(duration * rate) + 1  # the count of Trajectory.resample
    if rows > MAX_ROWS:
        most = _round_down((MAX_ROWS - 1) / duration)
        raise OptionError(
            f"a trajectory of {duration:.6g} s at {rate:g} Hz would have {rows:,} rows, more "
            f"than {MAX_ROWS:,}; lower the rate (--rate) to at most {most:g} Hz"
        )
    return rows


def _chunks(trajectory, rows: int) -> Iterator[tuple[int, object]]:
    """``(first_row, TrajectorySample)`` over the uniform grid, :data:`CHUNK_ROWS` at a time.

    The times are those of ``np.linspace(0, t_f, rows)`` (k * step, last exactly t_f), without
    holding all of them at once.
    """
    t_f = trajectory.duration_s
    step = t_f / (rows - 1) if rows > 1 else 0.0
    for start in range(0, rows, CHUNK_ROWS):
        stop = min(start + CHUNK_ROWS, rows)
        t = np.arange(start, stop, dtype=float) * step
        if stop == rows:
            t[-1] = t_f
        yield start, trajectory.sample(t)


def csv_header(n: int) -> str:
    """The CSV header line (no newline) for an arm of ``n`` joints."""
    names = list(SCALAR_COLUMNS)
    for group in JOINT_COLUMNS:
        names += [f"{group}{j}" for j in range(1, n + 1)]
    return ",".join(names)


def _write_csv(trajectory, rows: int, n: int, tmp: Path) -> None:
    with open(tmp, "w", encoding="ascii", newline="") as handle:
        handle.write(csv_header(n) + "\n")
        for _, sample in _chunks(trajectory, rows):
            block = np.column_stack(
                [getattr(sample, c) for c in SCALAR_COLUMNS]
                + [getattr(sample, c) for c in JOINT_COLUMNS]
            )
            # repr of a Python float is the shortest string that reads back to the same double
            handle.write("".join(",".join(map(repr, row)) + "\n" for row in block.tolist()))


def _write_npz(trajectory, rows: int, n: int, tmp: Path) -> None:
    # NPZ members are whole arrays: they are filled chunk by chunk and held once (8 bytes per
    # value, the file's size), never as the several temporaries of one big sample() call
    arrays = {c: np.empty(rows) for c in SCALAR_COLUMNS}
    arrays.update({c: np.empty((rows, n)) for c in JOINT_COLUMNS})
    for start, sample in _chunks(trajectory, rows):
        for c in SCALAR_COLUMNS + JOINT_COLUMNS:
            value = getattr(sample, c)
            arrays[c][start:start + len(value)] = value
    arrays["joint_names"] = np.array(trajectory.robot.joints.names, dtype=str)
    with open(tmp, "wb") as handle:  # a handle: np.savez would append .npz to a bare name
        np.savez(handle, **arrays)


def write_trajectory(trajectory, path: str | Path, rate_hz: float = 1000.0) -> int:
    """Sample ``trajectory`` uniformly from t = 0 to t_f and write it to ``path``, atomically.

    Args:
        trajectory: a :class:`redundant_toc.trajectory.Trajectory`.
        path: output file; ``.csv`` or ``.npz`` (see the module docstring for the columns).
        rate_hz: samples per second of trajectory time, Hz; the spacing is t_f / (K - 1), at
            most 1 / rate_hz.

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
    writer = _write_csv if fmt == ".csv" else _write_npz
    write_atomic(path, lambda tmp: writer(trajectory, rows, n, tmp))
    return rows


def read_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """Read a file written by :func:`write_trajectory`.

    Args:
        path: a ``.csv`` or ``.npz`` trajectory file.

    Returns:
        ``t, s, sd, sdd`` (K,) and ``q, qd, qdd, tau`` (K, n) in s, m, m/s, m/s^2, rad, rad/s,
        rad/s^2, N*m; from an NPZ also ``joint_names`` (n,) (a CSV does not carry them).

    Raises:
        OutputError: unsupported extension, or the file is not a trajectory file (wrong header
            or members).
    """
    path = Path(path)
    fmt = _format(path)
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
