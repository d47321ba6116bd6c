"""The fastest stop along the path, drawn beside the planned motion (``redundant-toc stop --plot``).

Left: the phase plane (s, sd): the speed limits (MVC, and the velocity-limit curve when velocity
limits are given), the planned profile, the braking curve from the state to rest, and the two
points. Right: the path speed against time, planned and braking.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..output import write_atomic
from ..timing.phase_plane import VLC_CAP
from .plots import DPI, _pyplot, figure_style

#: samples of each curve
SAMPLES = 800


def stop_figure(plt, stop, name: str = "", unit: str = "m"):
    """The figure of a :class:`~redundant_toc.retiming.StopResult` with its planned motion.

    Args:
        plt: matplotlib.pyplot.   stop: the stop (its ``planned`` motion is drawn too when set).
        name: the problem's name, for the title.   unit: the path parameter's unit.
    """
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(11.0, 4.4), dpi=DPI, layout="constrained",
                                   width_ratios=(1.6, 1.0))
    plane = stop.profile.plane
    offset = plane.offset
    s_grid = np.linspace(0.0, plane.length, SAMPLES)
    mvc = plane.mvc(s_grid)
    ax.plot(s_grid + offset, mvc, "-", color="k", lw=1.6, label="maximum velocity curve (MVC)")
    if plane.has_velocity_limits:
        vlc = plane.vlc(s_grid)
        ax.plot(s_grid + offset, np.where(vlc < VLC_CAP, vlc, np.nan), "-.", color="tab:purple",
                lw=1.2, label="velocity-limit curve (VLC)")
    state = stop.state
    top = [state.sd_m_per_s]
    planned = stop.planned
    if planned is not None:
        t = np.linspace(0.0, planned.duration_s, SAMPLES)
        s_p, sd_p, _ = planned.profile.sample(t)
        s_p = s_p + getattr(planned.trajectory.path, "offset_m", 0.0)
        ax.plot(s_p, sd_p, "--", color="0.2", lw=1.2, label="planned profile")
        ax_t.plot(t, sd_p, "--", color="0.2", lw=1.2, label="planned")
        top.append(float(sd_p.max()))
    t_b = np.linspace(0.0, stop.stop_time_s, SAMPLES)
    s_b, sd_b, _ = stop.profile.sample(t_b)
    t0 = 0.0 if state.t_s is None else state.t_s
    ax.plot(s_b + offset, sd_b, "-", color="tab:red", lw=2.2,
            label="fastest stop (full deceleration)")
    ax_t.plot(t0 + t_b, sd_b, "-", color="tab:red", lw=2.2, label="stop")
    ax.plot(state.s_m, state.sd_m_per_s, "o", color="gold", mec="k", ms=8, zorder=5,
            label=f"state: s = {state.s_m:.4f} {unit}, ṡ = {state.sd_m_per_s:.4f} {unit}/s")
    ax.plot(stop.s_stop_m, 0.0, "s", color="tab:red", mec="k", ms=7, zorder=5, clip_on=False,
            label=f"at rest: s = {stop.s_stop_m:.4f} {unit}")
    ax_t.plot(t0, state.sd_m_per_s, "o", color="gold", mec="k", ms=7, zorder=5)
    ax.set_xlim(offset, offset + plane.length)
    ax.set_ylim(0.0, 1.15 * max(top))
    ax.set_xlabel(f"path position s ({unit})")
    ax.set_ylabel(f"path speed ṡ ({unit}/s)")
    when = "" if state.t_s is None else f" at t = {state.t_s:.4f} s"
    ax.set_title(f"{name + ': ' if name else ''}stop{when}: {stop.stop_time_s:.4f} s, "
                 f"{stop.stop_distance_m:.4f} {unit} along the path", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7, framealpha=0.9)
    ax_t.set_xlabel("time t (s)")
    ax_t.set_ylabel(f"ṡ ({unit}/s)")
    ax_t.set_ylim(bottom=0.0)
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(loc="best", fontsize=8)
    ax_t.set_title("path speed against time", fontsize=10)
    return fig


def plot_stop(stop, target, name: str = "", unit: str = "m") -> Path:
    """Write :func:`stop_figure` to ``target`` (its suffix gives the format: .png, .svg, .pdf),
    atomically.

    Raises:
        RedundantTocError: matplotlib is not installed.
        OutputError: the file cannot be written.
    """
    plt = _pyplot()
    target = Path(target)
    with figure_style(plt):
        fig = stop_figure(plt, stop, name, unit)
        try:
            from .plots import _literal_text

            _literal_text(fig, [name])
            fmt = target.suffix.lstrip(".").lower() or "png"
            write_atomic(target, lambda tmp: fig.savefig(tmp, format=fmt, dpi=DPI))
        finally:
            plt.close(fig)
    return target
