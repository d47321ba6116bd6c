r"""The joint-path contract: q(s), q'(s), q''(s) on arrays of s.

A redundancy resolution turns a task path r(s) into a joint path q(s) with s in [0, length] (m,
the task path's arc length). Both the phase-plane solver (through :mod:`.path_dynamics`) and the
toppra boundary (:mod:`.toppra_adapter`) consume this one contract; it mirrors toppra's
``path(s, order)``.

Shapes: s float -> (n,), s (N,) -> (N, n). Units: q in rad, q' in rad/m, q'' in rad/m^2.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class JointPath(ABC):
    """A geometric joint path parameterized by the task path's arc length s (m)."""

    @property
    @abstractmethod
    def length(self) -> float:
        """End value s_f of the path parameter, in m."""

    @property
    @abstractmethod
    def dof(self) -> int:
        """Number of joints n."""

    @abstractmethod
    def derivatives(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' at s, each (N, n) for s of shape (N,) or (n,) for a float."""

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """q (order 0), q' (order 1) or q'' (order 2) at s."""
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2; got {order}")
        return self.derivatives(s)[order]

    def q(self, s) -> np.ndarray:
        """Joint angles in rad."""
        return self(s, 0)

    def dq(self, s) -> np.ndarray:
        """q'(s) = dq/ds in rad/m."""
        return self(s, 1)

    def ddq(self, s) -> np.ndarray:
        """q''(s) = d^2q/ds^2 in rad/m^2."""
        return self(s, 2)

    @property
    def q_start(self) -> np.ndarray:
        """q(0), (n,) rad."""
        return self.q(0.0)

    @property
    def q_end(self) -> np.ndarray:
        """q(length), (n,) rad: the end configuration the backward integration starts from."""
        return self.q(self.length)
