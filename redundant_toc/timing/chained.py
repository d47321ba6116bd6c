"""Profiles one after another: a motion that stops between the pieces of a path.

Each piece is timed on its own (from rest to rest where the motion stops, or from and to the
boundary speeds at the path's ends), in its own s from 0; the chained profile plays them in
turn, with s and t shifted onto the whole path.

Units: s in m (the path parameter), sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt


class ChainedProfile:
    """Profiles played in turn, piece k from s = ``offsets[k]`` on the whole path.

    Args:
        profiles: each piece's profile (``duration_s``, ``switches``, ``sample(t)``).
        offsets: (K,) where each piece starts on the whole path, increasing.

    Attributes:
        duration_s: the sum of the pieces' durations, s.
        starts: (K + 1,) the time each piece starts, and the end, s.
        switches: every piece's switches, in time order, s and t on the whole motion.
    """

    def __init__(self, profiles: Sequence[Any], offsets: Sequence[float]) -> None:
        self.profiles = tuple(profiles)
        self.offsets = np.asarray(offsets, dtype=float)
        durations = [float(p.duration_s) for p in self.profiles]
        self.starts = np.concatenate(([0.0], np.cumsum(durations)))
        self.duration_s = float(self.starts[-1])
        self.switches = tuple(
            replace(sw, s_m=sw.s_m + off, t_s=sw.t_s + t0)
            for p, off, t0 in zip(self.profiles, self.offsets, self.starts)
            for sw in p.switches)
        self.grid_points = max((getattr(p, "grid_points", 0) for p in self.profiles), default=0)
        if all(hasattr(p, "sample3") for p in self.profiles):
            self.sample3 = self._sample3

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (on the whole path), sd, sdd at t (K,), clipped to [0, t_f]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.profiles) - 1)
        s, sd, sdd = np.empty_like(t), np.empty_like(t), np.empty_like(t)
        for i in np.unique(k):
            mask = k == i
            si, sdi, sddi = self.profiles[i].sample(t[mask] - self.starts[i])
            s[mask], sd[mask], sdd[mask] = si + self.offsets[i], sdi, sddi
        return s, sd, sdd

    def _sample3(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s, sd, sdd and sddd at t (K,) (every piece third order)."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.profiles) - 1)
        out = [np.empty_like(t) for _ in range(4)]
        for i in np.unique(k):
            mask = k == i
            parts = self.profiles[i].sample3(t[mask] - self.starts[i])
            for o in range(4):
                out[o][mask] = parts[o] + (self.offsets[i] if o == 0 else 0.0)
        return tuple(out)
