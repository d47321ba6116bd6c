r"""The compiled phase-plane core: the extension module :mod:`redundant_toc._core` (Cython, built
at install).

A phase-plane curve is integrated in compiled code from its start to its terminal event (the
DOP853 step with scipy's coefficients, error norm, step control, initial step and dense output,
and the events of :mod:`.bobrow` located by Brent's method on the dense output, as scipy's
``solve_ivp`` does); f, g, the MVC and the VLC are evaluated on arrays; the rows' spline system is
solved; Brent's method for a root serves the events and the package's Python callers alike
(:func:`brentq`, scipy's algorithm). This module re-exports those functions with the codes their callers pass.

Rows are read from the plane's cubic-spline coefficients (:class:`~.phase_plane.PhasePlane`).
Callable bounds (a Python function) cannot be compiled: such planes use the Python integrator.

Event codes: :mod:`.events`. Units: s in m, sd in m/s, tau in s.
"""

from __future__ import annotations

from .._core import (
    brentq,
    curve_lookup,
    gtsv,
    integrate,
    limits_many,
    mvc_many,
    mvc_terms_many,
    vlc_many,
)
from .events import (  # noqa: F401  (the codes callers pass)
    EV_END,
    EV_LEAVE,
    EV_MVC,
    EV_PROFILE,
    EV_STALL,
    EV_START,
    EV_STUCK,
    EV_UNDER,
    EV_VLC,
)

#: right-hand-side modes of :func:`integrate`
MODE_MAX, MODE_MIN, MODE_SLIDE = 0, 1, 2
#: profile piece kinds (``curves._profile_arrays``)
PIECE_CURVE, PIECE_SLIDE, PIECE_BRIDGE = 0, 1, 2

__all__ = ["brentq", "curve_lookup", "gtsv", "integrate", "limits_many", "mvc_many", "mvc_terms_many",
           "vlc_many", "MODE_MAX", "MODE_MIN", "MODE_SLIDE"]
