"""Pictures of runs and campaigns, and the campaign's self-contained HTML report.

* :func:`plot_run`: one run — the route's corridors, the true and estimated paths with the
  injection, detection, re-elaboration and safing events marked, and the estimation error of the
  selected filter against its 3-sigma bound over time (the same event lines).
* :func:`plot_summary`: one campaign — for every sensor and mode (a row) and every injection time
  (x), the outcome (colour), with the sweep's boundaries as bars.
* :func:`write_report`: ``gnc campaign --report``: one HTML file, figures embedded as base64 PNG,
  tables as HTML; it needs nothing else to open or share.  The per-run figures are of a few
  representative runs (the nominal one and the first run of every outcome class), flown again
  in the reporting process: a run is a function of its mission, injections and seed.

matplotlib is imported here, only when a picture is drawn.
"""

from __future__ import annotations

import base64
import datetime
import html
import math
import os
from collections.abc import Sequence

from gnc.output import write_atomic
from gnc.runtime.plots import draw_world, figure

__all__ = ["plot_run", "plot_summary", "write_report"]

_EVENT_STYLE = {  # kind -> (marker, colour, legend)
    "inject": ("X", "tab:red", "fault injected"),
    "health": ("D", "tab:orange", "fault detected"),
    "reelaborate": ("s", "tab:blue", "re-elaboration"),
    "safing": ("o", "black", "safing"),
}


def _events(result) -> list[tuple[str, float]]:
    """(kind, t) of the marked events: injections, the first detection after each, re-elaborations, safing."""
    out = []
    injections = [i.t for i in result.injections]
    for t in injections:
        out.append(("inject", t))
    seen_health = False
    for e in result.events:
        if e.kind == "health" and injections and e.t >= min(injections) and not seen_health:
            out.append(("health", e.t))
            seen_health = True
        elif e.kind == "reelaborate":
            out.append(("reelaborate", e.t))
        elif e.kind == "safing" and not any(k == "safing" for k, _ in out):
            out.append(("safing", e.t))
    return out


def plot_run(result, world, path=None, title: str | None = None) -> bytes:
    """Draw one run (PNG bytes; also written to ``path`` atomically when given)."""
    import numpy as np

    cols = result.trace.columns
    t = cols["t"]
    with figure(path, figsize=(12.0, 5.2)) as (fig, png):
        grid = fig.add_gridspec(2, 2, width_ratios=[1.1, 1.0])
        ax = fig.add_subplot(grid[:, 0])
        ex = fig.add_subplot(grid[0, 1])
        ey = fig.add_subplot(grid[1, 1], sharex=ex)
        draw_world(ax, world, wall_colour="0.6", centre_lines=False)
        ax.plot(cols["true_x"], cols["true_y"], color="tab:blue", lw=1.6, label="true path")
        ax.plot(cols["est_x"], cols["est_y"], color="tab:red", lw=1.0, alpha=0.8, label="estimate")
        events = _events(result)
        labelled = set()
        for kind, te in events:
            i = min(int(np.searchsorted(t, te)), len(t) - 1)
            marker, colour, legend = _EVENT_STYLE[kind]
            ax.plot(cols["true_x"][i], cols["true_y"][i], marker=marker, color=colour, ms=9, ls="none",
                    mec="white", label=None if kind in labelled else f"{legend} ({te:g} s)")
            labelled.add(kind)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="best", fontsize=7)
        ax.set_title(title or "Run", fontsize=10)
        sel = cols["selected"]
        for axis, name in ((ex, "x"), (ey, "y")):
            err = cols[f"est_{name}"] - cols[f"true_{name}"]
            var = np.full(len(t), np.nan)
            for k in range(1, len(result.trace.filters) + 1):
                key = f"f{k}_var_{name}"
                if key in cols:
                    var = np.where(sel == k, cols[key], var)
            sigma3 = 3.0 * np.sqrt(var)
            axis.fill_between(t, -sigma3, sigma3, color="tab:gray", alpha=0.25, lw=0, label="3-sigma bound")
            axis.plot(t, err, color="tab:red", lw=1.0, label=f"error in {name}")
            for kind, te in events:
                axis.axvline(te, color=_EVENT_STYLE[kind][1], lw=0.9, ls="--")
            axis.set_ylabel(f"{name} error (m)", fontsize=8)
            finite = np.abs(err[np.isfinite(err)])
            if finite.size:
                lim = max(float(np.nanpercentile(finite, 99)) * 1.5, 0.05)
                s3 = sigma3[np.isfinite(sigma3)]
                if s3.size:
                    lim = max(lim, min(float(np.percentile(s3, 95)) * 1.2, 10 * lim))
                axis.set_ylim(-lim, lim)
            axis.grid(True, alpha=0.3)
            axis.legend(loc="upper left", fontsize=7)
        ex.set_title("estimation error of the selected filter", fontsize=9)
        ey.set_xlabel("t (s)")
    return png.data


def _colours(labels: Sequence[str]) -> dict[str, str]:
    palette = ["#2ca02c", "#1f77b4", "#d62728", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
               "#bcbd22", "#17becf"]
    order = sorted(set(labels), key=lambda s: (not s.startswith("completed"), s))
    return {lab: palette[i % len(palette)] for i, lab in enumerate(order)}


def plot_summary(rows, sweep=None, path=None, title: str | None = None) -> bytes:
    """sensor x mode (rows) x injection time (x) -> outcome (colour), with the sweep's boundaries."""
    single = [r for r in rows if r.sensor is not None and len(r.injections) == 1]
    keys = []
    for r in single:
        k = (r.sensor, r.injections[0].split("@")[0].removeprefix(f"{r.sensor}_"))
        if k not in keys:
            keys.append(k)
    labels = [r.phase_label if sweep is not None else r.label for r in single]
    colours = _colours(labels)
    with figure(path, figsize=(10.0, 0.55 * max(len(keys), 1) + 1.8)) as (fig, png):
        ax = fig.subplots()
        for r, lab in zip(single, labels):
            y = keys.index((r.sensor, r.injections[0].split("@")[0].removeprefix(f"{r.sensor}_")))
            ax.plot(r.t, y, "s", color=colours[lab], ms=6 if sweep is None else 4, mec="none")
        if sweep is not None:
            for iv in sweep.intervals:
                y = keys.index((iv.sensor, iv.mode)) if (iv.sensor, iv.mode) in keys else None
                if y is None:
                    continue
                ax.plot([iv.lo, iv.hi], [y + 0.3, y + 0.3], color=colours.get(iv.label, "k"), lw=4,
                        solid_capstyle="butt")
            for s, m, lo, hi in sweep.boundaries:
                if (s, m) in keys:
                    y = keys.index((s, m))
                    ax.plot([(lo + hi) / 2] * 2, [y - 0.4, y + 0.45], color="k", lw=0.8)
                    ax.annotate(f"{hi:g}", ((lo + hi) / 2, y + 0.45), fontsize=6, ha="center", va="bottom")
        for lab, c in colours.items():
            ax.plot([], [], "s", color=c, label=lab)
        ax.set_yticks(range(len(keys)))
        ax.set_yticklabels([f"{s} {m}" for s, m in keys], fontsize=8)
        ax.set_ylim(-0.7, len(keys) - 0.3 + 0.4)
        ax.invert_yaxis()
        ax.set_xlabel("injection time (s)")
        ax.grid(True, axis="x", alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, fontsize=7, frameon=False)
        ax.set_title(title or "Outcome by sensor, mode and injection time"
                     + (" (bars: sweep intervals; ticks: boundaries)" if sweep is not None else ""), fontsize=10)
    return png.data


def _img(data: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(data).decode()}">'


def _table(head: Sequence[str], body: Sequence[Sequence[object]]) -> str:
    def cell(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.3g}" if math.isfinite(v) else str(v)
        return str(v)

    out = ["<table><thead><tr>", *(f"<th>{html.escape(h)}</th>" for h in head), "</tr></thead><tbody>"]
    for row in body:
        out.append("<tr>" + "".join(f"<td>{html.escape(cell(v))}</td>" for v in row) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def representative(rows, limit: int = 6) -> list:
    """The nominal run and the first run of every outcome class (at most ``limit``)."""
    picked, seen = [], set()
    for r in rows:
        key = r.phase_label if r.injections else "nominal"
        if key not in seen:
            seen.add(key)
            picked.append(r)
    return picked[:limit]


def write_report(path, file: str, mission, rows, summary=None, sweep=None, seed: int = 0,
                 max_time: float = 600.0, runs: int = 6) -> None:
    """Write the campaign's HTML report to ``path`` (atomically)."""
    from gnc import __version__
    from gnc.runtime.faults import parse_injection
    from gnc.runtime.executive import ExecutiveConfig

    counts: dict[str, int] = {}
    for r in rows:
        counts[r.label] = counts.get(r.label, 0) + 1
    parts = [
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">",
        f"<title>gnc campaign: {html.escape(os.path.basename(file))}</title>",
        "<style>body{font-family:system-ui,sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;font-size:12px;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px}"
        "th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}"
        "h2{border-bottom:1px solid #ccc}code{background:#f4f4f4}</style></head><body>",
        f"<h1>Campaign: <code>{html.escape(os.path.basename(file))}</code></h1>",
        f"<p>{len(rows)} runs, seed {seed}, simulation budget {max_time:g} s per run; gnc {html.escape(__version__)}; "
        f"written {datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds')}.</p>",
        "<h2>Outcomes</h2>",
        _table(("outcome", "runs"), sorted(counts.items(), key=lambda kv: -kv[1])),
        _img(plot_summary(rows, sweep), "summary: outcome by sensor, mode and injection time"),
    ]
    if sweep is not None:
        parts.append("<h2>Fault-time sweep</h2><p>Intervals of injection time with one outcome (boundaries "
                     "bisected to the sweep's resolution).</p>")
        parts.append(_table(("sensor", "mode", "from (s)", "to (s)", "outcome", "late re-elaboration", "samples"),
                            [(i.sensor, i.mode, i.lo, i.hi, i.label, i.late or "", i.samples) for i in sweep.intervals]))
    if summary is not None:
        parts.append("<h2>Monte Carlo</h2>")
        body = []
        for rec in summary:
            lat = rec["latency"]
            lat_text = "-" if not lat or not lat["detected"] else \
                "/".join(f"{lat[k]:.2f}" for k in ("min", "median", "p95", "max"))
            for label, o in rec["outcomes"].items():
                body.append((" + ".join(rec["injections"]) or "nominal", rec["runs"], label, f"{o['rate']:.2f}",
                             f"[{o['ci95'][0]:.2f}, {o['ci95'][1]:.2f}]", lat_text, rec["false_alarms"]["total"]))
        parts.append(_table(("injections", "runs", "outcome", "rate", "95% CI (Wilson)",
                             "latency min/med/p95/max (s)", "false alarms"), body))
    parts.append("<h2>Representative runs</h2>")
    config = ExecutiveConfig(max_time=max_time)
    for r in representative(rows, runs):
        injections = [parse_injection(i) for i in r.injections]
        result = mission.fly(injections, seed=r.seed, config=config)
        name = " + ".join(r.injections) or "nominal"
        parts.append(f"<h3>{html.escape(name)}: {html.escape(r.phase_label if r.injections else r.label)}</h3>")
        parts.append(_img(plot_run(result, mission.world, title=f"{name}: {r.label}"), f"run {name}"))
    parts.append("<h2>All runs</h2>")
    parts.append(_table(
        ("injections", "seed", "outcome", "site", "safed by", "t safe (s)", "detected after (s)", "false alarms",
         "fault during", "corridor", "t end (s)"),
        [(" + ".join(r.injections) or "nominal", r.seed, r.outcome, r.site, r.safed_by, r.t_fail, r.latency,
          r.false_alarms, r.injected_in, "ok" if r.corridor_ok else "LEFT", r.t_end) for r in rows]))
    parts.append("</body></html>\n")
    write_atomic(path, "".join(parts))
