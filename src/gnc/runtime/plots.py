"""Pictures of one flight (``gnc run --plot``), and the scaffolding every runtime picture shares.

* :func:`plot_position`: the route with its corridors, the obstacles, and the true and estimated
  paths (the paper's Figs. 4a and 5);
* :func:`plot_health`: sensor healths and the system health over time (the paper's Fig. 4b);
* :func:`plot_consistency`: the selected filter's NEES and every sensor's NIS over time;
* :func:`figure` (a PNG figure, closed and written atomically) and :func:`draw_world` (obstacles,
  corridors, sites), also used by the campaign report's pictures (:mod:`gnc.runtime.report`).

matplotlib is imported here, only when a picture is drawn.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from gnc.output import write_atomic

if TYPE_CHECKING:
    from gnc.runtime.driver import DriveResult
    from gnc.runtime.trace import Trace
    from gnc.runtime.world import World

__all__ = ["Png", "draw_world", "figure", "plot_consistency", "plot_health", "plot_position"]


class Png:
    """The PNG bytes of a :func:`figure`, set when its ``with`` block ends."""

    data: bytes = b""


@contextmanager
def figure(path: str | os.PathLike | None = None, *, dpi: int = 100, **fig_kw) -> Iterator[tuple[object, Png]]:
    """A matplotlib figure (``fig_kw``: :func:`matplotlib.pyplot.figure`'s) drawn to PNG.

    ``with figure(path, figsize=(6, 4)) as (fig, png): ...`` draws on ``fig``; at the end of the
    block the figure is rendered (``bbox_inches="tight"``) into ``png.data``, closed (also on an
    error), and written to ``path`` atomically when given (nothing is written on an error).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(**fig_kw)
    png = Png()
    try:
        yield fig, png
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
        png.data = buf.getvalue()
    finally:
        plt.close(fig)
    if path is not None:
        write_atomic(path, png.data)


def draw_world(ax, world: World, *, wall_colour: str = "0.55", centre_lines: bool = True) -> None:
    """The world's obstacles, its legs' corridors (and centre lines) and its sites on ``ax``."""
    import numpy as np
    from matplotlib.patches import Polygon

    for seg in world.segments:
        ax.plot([seg[0], seg[2]], [seg[1], seg[3]], color=wall_colour, lw=1.0)
    for leg in world.legs:
        u = leg.direction
        nrm = np.array([-u[1], u[0]]) * leg.half_width
        a, b = leg.start.point, leg.end.point
        corners = [a + nrm, b + nrm, b - nrm, a - nrm]
        ax.add_patch(Polygon(corners, closed=True, fc="tab:green", alpha=0.15, ec="tab:green", lw=0.8))
        if centre_lines:
            ax.plot([a[0], b[0]], [a[1], b[1]], color="tab:green", lw=0.8, ls="--")
    for site in world.sites.values():
        ax.plot(site.x, site.y, "k^", ms=6)
        ax.annotate(site.name, (site.x, site.y), textcoords="offset points", xytext=(6, 4))


def plot_position(result: DriveResult, world: World, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw the route with its corridors, the obstacles, and the true and estimated paths (PNG).

    Like the paper's Figs. 4a and 5: what the rover believed and where it really went. ``result``
    is a drive's or a run's (anything with a ``trace``).
    """
    cols = result.trace.columns
    with figure(path, dpi=110, figsize=(6.5, 6.5)) as (fig, _):
        ax = fig.subplots()
        draw_world(ax, world)
        ax.plot(cols["true_x"], cols["true_y"], color="tab:blue", lw=1.6, label="true")
        ax.plot(cols["est_x"], cols["est_y"], color="tab:red", lw=1.0, alpha=0.8, label="estimate (selected filter)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title or "Position: route corridors, true and estimated paths")
        ax.legend(loc="best", fontsize=8)


def plot_health(result: DriveResult, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw sensor healths and the system health over time (PNG), like the paper's Fig. 4b."""
    import numpy as np

    from gnc.runtime.health import Health

    trace = result.trace
    cols = trace.columns
    names = [f"health_{s}" for s in trace.sensors] + ["system_health"]
    with figure(path, dpi=110, figsize=(7.0, 1.3 * len(names) + 0.6)) as (fig, _):
        axes = np.atleast_1d(fig.subplots(len(names), 1, sharex=True))
        for ax, name in zip(axes, names):
            ax.step(cols["t"], cols[name], where="post", color="tab:purple" if name == "system_health" else "tab:blue")
            ax.set_ylim(-0.3, 3.3)
            ax.set_yticks([int(h) for h in Health])
            ax.set_yticklabels([h.name for h in Health], fontsize=7)
            ax.set_ylabel(name.removeprefix("health_"), fontsize=8)
            ax.grid(True, axis="y", alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or "Health variables")


def plot_consistency(trace: Trace, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw the selected filter's pose NEES and every sensor's NIS per degree of freedom over time,
    with their single-sample 95% chi-square intervals (PNG); needs the executive's ``nees`` and
    ``nis_<sensor>`` trace columns."""
    import numpy as np

    from gnc.runtime.consistency import chi2_quantile

    cols = trace.columns
    nis_cols = [f"nis_{s}" for s in trace.sensors if f"nis_{s}" in cols]
    with figure(path, dpi=110, figsize=(7.0, 1.6 * (1 + len(nis_cols)) + 0.6)) as (fig, _):
        axes = np.atleast_1d(fig.subplots(1 + len(nis_cols), 1, sharex=True))
        t = cols["t"]
        ax = axes[0]
        ax.semilogy(t, np.maximum(cols["nees"], 1e-4), color="tab:blue", lw=0.8, label="NEES (pose)")
        ax.axhline(3.0, color="k", lw=0.6, ls="--")
        ax.axhspan(chi2_quantile(0.025, 3), chi2_quantile(0.975, 3), color="tab:green", alpha=0.15, label="95%")
        ax.set_ylabel("NEES", fontsize=8)
        ax.legend(loc="upper right", fontsize=7)
        for ax, name in zip(axes[1:], nis_cols):
            values = cols[name]
            ok = np.isfinite(values)
            ax.semilogy(t[ok], np.maximum(values[ok], 1e-4), ".", ms=2, color="tab:orange")
            ax.axhline(1.0, color="k", lw=0.6, ls="--")
            ax.set_ylabel(name.removeprefix("nis_") + "\nNIS/dof", fontsize=8)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or "Filter consistency (selected filter)")
