"""Codes of the phase-plane events, shared by the Python events of :mod:`.bobrow` and the
compiled integrator (:mod:`.compiled`), which evaluates the same functions in compiled code.

Each event is a value that changes sign, with the direction in which the sign change counts:

| code | value | direction |
|---|---|---|
| ``EV_END`` | s - s_f | up |
| ``EV_START`` | s | down |
| ``EV_MVC`` | margin g - f at (s, sd) (or the zero-inertia slack) | down |
| ``EV_STALL`` | sd, after the start | down |
| ``EV_VLC`` | sd_v(s) - sd, ahead of the profile | down |
| ``EV_LEAVE`` | p - g(s, sd_v), sliding | up |
| ``EV_STUCK`` | f(s, sd_v) - p, sliding | up |
| ``EV_UNDER`` | margin at (s, sd_v), sliding | down |
| ``EV_PROFILE`` | sd - profile(s) | up |
"""

from __future__ import annotations

from typing import Any, Protocol

EV_END, EV_START, EV_MVC, EV_STALL, EV_VLC, EV_LEAVE, EV_STUCK, EV_UNDER, EV_PROFILE = range(9)
#: +1: the event counts where its value turns from - to +; -1: from + to -
DIRECTION = (1, -1, -1, -1, -1, 1, 1, -1, 1)


class Event(Protocol):
    """A phase-plane event function ``event(tau, y)`` with the attributes the integrators read
    (``terminal`` and ``direction`` as for scipy's ``solve_ivp``, ``code`` one of the codes
    above)."""

    terminal: bool
    direction: int
    code: int

    def __call__(self, tau: float, y: Any, /) -> float: ...


class VlcEvent(Event, Protocol):
    """:data:`EV_VLC` with the s at or behind which it does not count (-inf: none)."""

    ahead_of: float


class ProfileEvent(Event, Protocol):
    """:data:`EV_PROFILE` with the profile it crosses."""

    profile: Any
