r"""Null-space motion prescribed along the path: the self-motion follows a cubic B-spline z(s).

With the start q0 fixed (docs/theory.md §4.7), the joint rate is

.. math::
    q'(s) = J^+ u + (I - J^+ J)\,z(s),\quad u = v + K e(s, q),

the same closed-loop task correction as the other resolutions, and z(s) in R^n (rad/m, joint
rate per unit path length) a clamped cubic B-spline on [0, L] (L the task path's length):

.. math::
    z(s) = \sum_{i=0}^{m-1} N_i(s)\,C_i,

with m >= 4 control points C_i (the rows of the coefficient array C, shape (m, n)), the knots
0, 0, 0, 0, h, 2h, ..., L, L, L, L and m - 3 equal spans of h = L / (m - 3) (m = 4: one cubic
piece). Clamped: z(0) = C_0 and z(L) = C_{m-1}. C = 0 gives exactly the pseudoinverse rates. The
m n numbers of C are a low-dimensional description of a resolution for the time-optimal search
over resolutions; the end configuration is whatever the integration gives.

z depends on s alone, so its derivative along the path is the spline's, z' = dz/ds, and q'' is
the consistent derivative of q' of :func:`.null_space.null_space_rates`. z is C2 in s, so q'' is
as smooth as for the pseudoinverse: it jumps only where the task path's curvature jumps.

The integration restarts at the interior knots, where z''' jumps (a cubic B-spline is C² there)
(:func:`.base.integrate_rates`).
The basis is evaluated by the Cox-de Boor recursion (:func:`bspline_basis`); at construction each
span is turned into a cubic in power form, so that evaluating z(s) in the integration costs a dot
product.
"""

from __future__ import annotations

import numpy as np

from ..errors import OptionError
from .base import ResolutionOptions, ResolvedJointPath, integrate_rates, standard_guards
from .null_space import null_space_rate, null_space_rates

#: degree of z(s): cubic, so that z' is continuous and q'' jumps nowhere new
DEGREE = 3

#: the fewest control points of a clamped cubic: one span
MIN_CONTROL_POINTS = DEGREE + 1

_HINT = "change the null-space spline coefficients, the path or the initial joint angles"

#: Chebyshev points in (0, 1) on which each span's cubic is sampled for its power form
_NODES = 0.5 - 0.5 * np.cos((2.0 * np.arange(DEGREE + 1) + 1.0) * np.pi / (2 * DEGREE + 2))


def bspline_basis(knots, s, degree: int = DEGREE) -> np.ndarray:
    """The B-spline basis functions at s, by the Cox-de Boor recursion.

    Args:
        knots: (k,) non-decreasing knot vector.
        s: (N,) parameter values; at s = knots[-1] the last non-empty interval is used (so that
            a clamped spline takes its last control point there); outside [knots[0], knots[-1]]
            every basis function is 0.
        degree: the degree p.

    Returns:
        (N, k - p - 1) array: row r holds N_i(s_r) for i = 0 .. k - p - 2.
    """
    t = np.asarray(knots, dtype=float)
    s = np.atleast_1d(np.asarray(s, dtype=float))[:, None]
    B = ((t[:-1] <= s) & (s < t[1:])).astype(float)
    last = np.nonzero(t[:-1] < t[1:])[0][-1]
    B[s[:, 0] == t[-1], last] = 1.0
    for p in range(1, degree + 1):
        left, right = t[p:-1] - t[:-p - 1], t[p + 1:] - t[1:-p]
        zeros = np.zeros((s.shape[0], left.shape[0]))
        wl = np.divide(s - t[:-p - 1], left, out=zeros.copy(), where=left > 0.0)
        wr = np.divide(t[p + 1:] - s, right, out=zeros, where=right > 0.0)
        B = wl * B[:, :-1] + wr * B[:, 1:]
    return B


class NullSpaceSpline:
    r"""z(s): a clamped cubic B-spline on [0, L] with uniform interior knots, rad/m.

    Args:
        coefficients: (m, n) control points, m >= 4, rad/m (row i: control point i; column j:
            joint j).
        length: L, the task path's length, m.
        dof: n, the number of joints the coefficients must have (None: any).

    Attributes:
        coefficients: (m, n) read-only copy of the control points, rad/m.
        length: L, m.   knots: (m + 4,) knot vector, m.   spans: m - 3.

    Raises:
        OptionError: coefficients that are not an (m, n) array of finite numbers with m >= 4
            (and n = ``dof``), or a length that is not positive and finite.
    """

    def __init__(self, coefficients, length: float, dof: int | None = None) -> None:
        expected = f"(m, {dof})" if dof is not None else "(m, n)"
        what = (f"an {expected} array (m >= {MIN_CONTROL_POINTS} control points, one row each; "
                f"one column per joint; rad/m)")
        try:
            C = np.array(coefficients, dtype=float)
        except (TypeError, ValueError):
            raise OptionError(
                f"the null-space spline coefficients must be {what} of numbers; got "
                f"{_describe(coefficients)}"
            ) from None
        if (C.ndim != 2 or C.shape[0] < MIN_CONTROL_POINTS or C.shape[1] < 1
                or (dof is not None and C.shape[1] != dof)):
            raise OptionError(
                f"the null-space spline coefficients must be {what}; got shape {C.shape}"
            )
        bad = np.argwhere(~np.isfinite(C))
        if bad.size:
            i, j = bad[0]
            raise OptionError(
                f"the null-space spline coefficients must be finite (rad/m); got {C[i, j]} at "
                f"row {i} (control point), column {j} (joint), {len(bad)} value(s) in all"
            )
        length = float(length)
        if not np.isfinite(length) or length <= 0.0:
            raise OptionError(f"the null-space spline needs a positive, finite path length (m); "
                              f"got {length!r}")
        C.flags.writeable = False
        self.coefficients = C
        self.length = length
        self.spans = C.shape[0] - DEGREE
        self._h = length / self.spans
        interior = length * np.arange(1, self.spans) / self.spans
        self.knots = np.concatenate([np.zeros(DEGREE + 1), interior, np.full(DEGREE + 1, length)])
        self.knots.flags.writeable = False
        # span j as the cubic sum_k P[j, k] x^k in x = s / h - j in [0, 1]: sampled at four
        # points of each span by the basis, then solved for the power coefficients
        s_nodes = (np.arange(self.spans)[:, None] + _NODES) * self._h
        values = bspline_basis(self.knots, s_nodes.ravel()) @ C
        values = values.reshape(self.spans, DEGREE + 1, C.shape[1])
        vandermonde_inv = np.linalg.inv(_NODES[:, None] ** np.arange(DEGREE + 1))
        self._power = np.einsum("kl,jld->jkd", vandermonde_inv, values)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The interior knots, m: z''' jumps there (z, z' and z'' are continuous)."""
        return tuple(float(k) for k in self.knots[DEGREE + 1:-(DEGREE + 1)])

    @property
    def control_points(self) -> int:
        """m."""
        return self.coefficients.shape[0]

    @property
    def dof(self) -> int:
        """n."""
        return self.coefficients.shape[1]

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """z(s) (order 0, rad/m), z'(s) (order 1, rad/m^2) or z''(s) (order 2, rad/m^3).

        Args:
            s: a float or an (N,) array, m; clipped to [0, L].
            order: 0, 1 or 2.

        Returns:
            (n,) for a float s, (N, n) for an (N,) array.
        """
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2; got {order!r}")
        scale = self._h**-order
        if np.ndim(s) == 0:  # the integration's case: one point, in floats (a dot product)
            u = min(max(float(s), 0.0), self.length) / self._h
            j = min(int(u), self.spans - 1)
            return np.dot(_monomials(u - j, order), self._power[j]) * scale
        u = np.clip(np.asarray(s, dtype=float), 0.0, self.length) / self._h
        j = np.minimum(u.astype(int), self.spans - 1)
        X = np.stack(np.broadcast_arrays(*_monomials(u - j, order)), axis=-1)
        return np.einsum("...k,...kd->...d", X, self._power[j]) * scale


def _monomials(x, order: int) -> tuple:
    """d^order/dx^order of (1, x, x^2, x^3), for a float or an array x."""
    if order == 0:
        return 1.0, x, x * x, x * x * x
    if order == 1:
        return 0.0, 1.0, 2.0 * x, 3.0 * x * x
    return 0.0, 0.0, 2.0, 6.0 * x


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class NullSpaceSplineJointPath(ResolvedJointPath):
    """Joint path of the B-spline self-motion; build it with :func:`resolve_null_space_spline`.

    Attributes:
        spline: z(s) (:class:`NullSpaceSpline`).
        robot, task_path, options, max_task_error_m, min_singular_value: as
            :class:`~.base.ResolvedJointPath`.
    """

    def __init__(self, robot, task_path, solution, options, spline: NullSpaceSpline,
                 check_points: int = 2001) -> None:
        super().__init__(robot, task_path, solution, options, check_points)
        self.spline = spline

    @property
    def kinks(self) -> tuple[float, ...]:
        """The task path's and the spline's: z''' jumps at its interior knots."""
        return tuple(sorted({*self.task_path.kinks, *self.spline.breakpoints}))

    def _z(self, s, q):
        return self.spline(s)

    def _dz(self, s, q, dq):
        return self.spline(s, 1)

    def _rates(self, s, q):
        return null_space_rates(self.robot, self.task_path, self.options.correction_gain, s, q,
                                self._z, self._dz)


def resolve_null_space_spline(
    robot,
    task_path,
    q0,
    coefficients,
    options: ResolutionOptions = ResolutionOptions(),
    check_points: int = 2001,
) -> NullSpaceSplineJointPath:
    r"""Integrate q' = J^+ u + (I - J^+ J) z(s) from q0 along ``task_path``.

    Args:
        robot: the arm (any degree of redundancy; a position or a pose task).
        task_path: r(s), starting at fk(q0).
        q0: (n,) initial joint angles, rad.
        coefficients: (m, n) control points of z(s), m >= 4, rad/m (:class:`NullSpaceSpline`);
            all zero: the pseudoinverse joint path.
        options: tolerances, task correction gain K (1/m), singularity threshold.
        check_points: grid on which the tracking error is recorded.

    Returns:
        The joint path q(s); its ``spline`` is z(s).

    Raises:
        OptionError: coefficients that are not an (m, robot.nq) array of finite numbers with
            m >= 4.
        SingularConfigurationError, JointLimitError, WorkspaceError: as the pseudoinverse (s and
            q named).
    """
    spline = NullSpaceSpline(coefficients, task_path.length, robot.nq)
    gain = options.correction_gain

    def z(s, q):
        return spline(s)

    def rate(s, q):
        return null_space_rate(robot, task_path, gain, s, q, z)

    guards = standard_guards(robot, options, _HINT)
    # restarting at the knots keeps DOP853's error estimate honest (z''' jumps there): a step
    # across one leaves a global error of about 1e-9 rad instead of 1e-12 rad on example 1
    solution = integrate_rates(robot, task_path, np.asarray(q0, dtype=float), rate, guards,
                               options, breakpoints=spline.breakpoints)
    return NullSpaceSplineJointPath(robot, task_path, solution, options, spline, check_points)
