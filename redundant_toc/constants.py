"""Defaults and bounds that the package's stages share, each written once.

Units: Hz, grid points, rows, m (SI for the magnitude bound).
"""

from __future__ import annotations

#: the controller's rate, Hz: motions are checked, resampled, written and streamed at it by
#: default (a 1 kHz controller: libfranka's, and ros2_control's usual update rate)
CONTROLLER_RATE_HZ = 1000.0

#: every number of a problem file must be within +/- this (in its key's SI unit): nothing beyond
#: it is physical, and its squares would overflow
MAX_MAGNITUDE = 1e9
#: shortest task path accepted, m (far below any arm's repeatability; the solver is exact to 1e-9 m)
MIN_PATH_LENGTH_M = 1e-6

#: phase-plane grid points by default, and the range a problem may ask for
DEFAULT_GRID_POINTS = 1000
GRID_POINTS_RANGE = (10, 200_000)
#: the grid refinement stops at this many points (memory grows like the grid: ~3 kB a point)
MAX_GRID_POINTS = GRID_POINTS_RANGE[1]

#: the controller's view (:func:`redundant_toc.stream.controller_check`) streams at most this many
#: rows: 1 kHz up to 200 s of motion (RNEA on each row, about 5 us)
MAX_CONTROLLER_ROWS = 200_000

#: default bound of the connection to a Dask scheduler, its handshake and the wait for a worker,
#: s (--connect-timeout); also how long a cluster may have no worker during a search
CONNECT_TIMEOUT_S = 10.0
#: default longest time without a finished candidate on a Dask cluster, s (--task-timeout): a
#: candidate of the shipped examples takes well under a second, of a Panda problem seconds
TASK_TIMEOUT_S = 300.0
#: largest time-out either option takes, s (a day)
MAX_TIMEOUT_S = 86400.0
