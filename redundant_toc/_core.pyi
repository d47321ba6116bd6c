"""Type stub of the compiled phase-plane core (``_core.pyx``, Cython, built at install).

The typed memoryviews of the extension accept any C-contiguous float64 (or int64) buffer;
they are written here as numpy arrays of those dtypes.
"""

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

_F = npt.NDArray[np.float64]
_I = npt.NDArray[np.int64]

def integrate(
    mode: int,
    sign: int,
    y0: _F,
    t_bound: float,
    rtol: float,
    atol: float,
    max_evaluations: int,
    events: _I,
    s_start: float,
    skip: float,
    s_f: float,
    ahead_of: float,
    coef: _F,
    knots: _F,
    m: int,
    eps: float,
    vcoef: _F,
    mv: int,
    p_kind: _I,
    p_lo: _F,
    p_hi: _F,
    p_off: _I,
    p_len: _I,
    p_bridge: _F,
    all_ts: _F,
    all_ys: _F,
    all_Fs: _F,
    all_hs: _F,
    reach: float,
    sd_reach: float,
) -> tuple[int, int, _F, _F, _F, _F, int]: ...
def mvc_many(coef: _F, knots: _F, m: int, eps: float, s: _F, sd_cap: float) -> _F: ...
def limits_many(
    coef: _F, knots: _F, m: int, eps: float, s: _F, sd: _F
) -> tuple[_F, _F, _F]: ...
def curve_lookup(ts: _F, ys: _F, Fs: _F, hs: _F, s_arr: _F) -> tuple[_F, _F]: ...
def vlc_many(vcoef: _F, knots: _F, mv: int, s: _F) -> tuple[_F, _F]: ...
def mvc_terms_many(
    coef: _F, knots: _F, m: int, eps: float, s: _F, h: float, length: float, sd_cap: float
) -> tuple[_F, _F, _F]: ...
def gtsv(lower: _F, diag: _F, upper: _F, b: _F) -> _F: ...

BRENTQ_RTOL: float

def dop853(
    fun: Callable[[float, _F], npt.ArrayLike],
    t0: float,
    y0: npt.ArrayLike,
    t_bound: float,
    rtol: float,
    atol: float,
    events: Sequence[Callable[[float, _F], float]] = ...,
    max_evaluations: int = ...,
) -> tuple[int, int, _F, _F, _F, _F, int]: ...

def brentq(
    f: Callable[[float], float],
    xa: float,
    xb: float,
    xtol: float = ...,
    rtol: float = ...,
    maxiter: int = ...,
) -> float: ...
def tableau() -> tuple[_F, _F, _F, _F, _F]: ...
