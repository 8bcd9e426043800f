"""Experiments beyond the matrix: Monte Carlo seeds, fault combinations, fault-time sweeps.

Monte Carlo (``gnc campaign --seeds N``)
    Every case is flown with seeds ``seed .. seed + N - 1``.  :func:`summarize` groups the rows of
    one case (same injections) and gives, per outcome class (:attr:`Row.label
    <gnc.runtime.campaign.Row.label>`), its rate with a 95 % Wilson score interval
    (:func:`wilson`), the distribution of the detection latency of the first fault (min, median,
    95th percentile, max over the runs that detected it) and the false alarms (drops of a healthy
    sensor's estimated health).

Fault combinations (``--faults K``)
    :func:`combination_cases`: every ordered K-tuple of faults on distinct sensors (each a sensor
    and a mode) at strictly increasing times taken from the campaign's injection times.

Fault-time sweeps (``--sweep``)
    :func:`sweep`: per sensor and mode, the outcome is sampled on a grid of injection times (a
    uniform grid of ``step`` seconds, plus candidate points just before each event time of the
    nominal run: a fault changes the outcome when its *detection* crosses a group boundary, so
    windows end there), then every pair of neighbouring samples with different outcomes is
    bisected on the injection time until it is narrower than ``resolution``.  The result is a
    partition of ``[0, T]`` into intervals of constant outcome, ``gps fail in [12.9, 13.6) s ->
    safed by GetToP1, fault during GetToC1``.  The outcome compared is
    :attr:`Row.phase_label <gnc.runtime.campaign.Row.phase_label>`: the run's outcome class and
    the location the first fault was injected in, so that a fault that safes a goal before that
    goal started (a re-elaboration that came too late) is told apart from one that hits the goal
    while it runs: the lower end is the first sampled time with that outcome, the upper end
    the first sampled time with the next one (both within ``resolution`` of the true boundary).
    A window narrower than the grid that no candidate point falls into can be missed: sampling
    cannot prove there is none (the checker's parametric analysis can).
"""

from __future__ import annotations

import itertools
import math
import re
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from gnc.runtime.campaign import Case, Row, Runner
from gnc.runtime.faults import Injection

__all__ = [
    "Interval",
    "SweepResult",
    "combination_cases",
    "seeded",
    "summarize",
    "summary_text",
    "sweep",
    "sweep_text",
    "wilson",
]


# ---------------------------------------------------------------------------- Monte Carlo


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a rate ``k / n`` (95 % by default); ``(0, 1)`` when ``n == 0``.

    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = k/n``: unlike the
    normal approximation it stays inside ``[0, 1]`` and is not degenerate at ``k = 0`` or ``k = n``.
    """
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    p = k / n
    z2 = z * z
    centre = p + z2 / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    denom = 1 + z2 / n
    lo = 0.0 if k == 0 else max(0.0, (centre - half) / denom)
    hi = 1.0 if k == n else min(1.0, (centre + half) / denom)
    return lo, hi


def seeded(cases: Sequence[Case], seed: int, n: int) -> list[Case]:
    """Every case with seeds ``seed .. seed + n - 1`` (``n == 1``: the cases unchanged)."""
    if n <= 1:
        return list(cases)
    return [Case(c.sensor, c.mode, c.t, c.more, seed + k, c.severity) for c in cases for k in range(n)]


def _quantile(values: Sequence[float], q: float) -> float:
    xs = sorted(values)
    if len(xs) == 1:
        return xs[0]
    pos = q * (len(xs) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def summarize(rows: Iterable[Row]) -> list[dict]:
    """One record per case (same injections), in first-seen order.

    ``{"injections", "runs", "outcomes": {label: {"count", "rate", "ci95": [lo, hi]}},
    "latency": {"detected", "min", "median", "p95", "max"} or None, "false_alarms": {"total",
    "runs_with", "rate", "ci95"}}``.
    """
    groups: dict[tuple[str, ...], list[Row]] = {}
    for row in rows:
        groups.setdefault(tuple(row.injections), []).append(row)
    out = []
    for injections, rs in groups.items():
        n = len(rs)
        counts: dict[str, int] = {}
        for r in rs:
            counts[r.label] = counts.get(r.label, 0) + 1
        outcomes = {label: {"count": k, "rate": k / n, "ci95": list(wilson(k, n))}
                    for label, k in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))}
        lat = [r.latency for r in rs if r.latency is not None]
        latency = None
        if injections:
            latency = {"detected": len(lat), "min": min(lat, default=None),
                       "median": statistics.median(lat) if lat else None,
                       "p95": _quantile(lat, 0.95) if lat else None, "max": max(lat, default=None)}
        with_alarm = sum(1 for r in rs if r.false_alarms)
        out.append({
            "injections": list(injections), "runs": n, "outcomes": outcomes, "latency": latency,
            "false_alarms": {"total": sum(r.false_alarms for r in rs), "runs_with": with_alarm,
                             "rate": with_alarm / n, "ci95": list(wilson(with_alarm, n))},
        })
    return out


def summary_text(summary: Sequence[dict]) -> str:
    """The Monte Carlo summary as a fixed-width table."""
    head = ("injections", "runs", "outcome", "rate", "95% CI", "latency min/med/p95/max (s)", "false alarms")
    body = []
    for rec in summary:
        lat = rec["latency"]
        if lat is None:
            lat_text = "-"
        elif lat["detected"] == 0:
            lat_text = "never detected"
        else:
            lat_text = "/".join(f"{lat[k]:.2f}" for k in ("min", "median", "p95", "max"))
            if lat["detected"] < rec["runs"]:
                lat_text += f" ({lat['detected']} detected)"
        fa = rec["false_alarms"]
        fa_text = f"{fa['total']} in {fa['runs_with']} runs"
        first = True
        for label, o in rec["outcomes"].items():
            body.append((
                (" + ".join(rec["injections"]) or "nominal") if first else "", str(rec["runs"]) if first else "",
                label, f"{o['rate']:.2f}", f"[{o['ci95'][0]:.2f}, {o['ci95'][1]:.2f}]",
                lat_text if first else "", fa_text if first else "",
            ))
            first = False
    return _table(head, body)


def _table(head: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip() for b in body]
    return "\n".join(lines)


# ---------------------------------------------------------------------------- combinations


def combination_cases(sensors: Sequence[str], modes: Sequence[str], times: Sequence[float], k: int) -> list[Case]:
    """Every ordered ``k``-tuple of faults on distinct sensors at strictly increasing ``times``."""
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    from gnc.runtime.campaign import parse_mode

    faults = [(s, *parse_mode(m)) for s in sensors for m in modes]
    times = sorted(set(times))
    out = []
    for combo in itertools.permutations(faults, k):
        if len({s for s, _, _ in combo}) < k:
            continue
        for ts in itertools.combinations(times, k):
            out.append(Case.of([Injection(s, m, t, sev) for (s, m, sev), t in zip(combo, ts)]))
    return out


# ---------------------------------------------------------------------------- sweeps


@dataclass(frozen=True, slots=True)
class Interval:
    """Injection times ``[lo, hi)`` (s) whose runs all ended with ``label`` (as sampled)."""

    sensor: str
    mode: str
    lo: float
    hi: float
    label: str
    samples: int

    def __str__(self) -> str:
        late = f"  (late: the fault came before {self.late} started)" if self.late else ""
        return f"{self.sensor} {self.mode} in [{self.lo:g}, {self.hi:g}) s -> {self.label}{late}"

    @property
    def late(self) -> str | None:
        """The goal that safed, when the fault was injected before it started (else None)."""
        m = re.fullmatch(r"safed by (\S+), fault during (\S+)", self.label)
        if m and m[1] not in m[2].split("_"):
            return m[1]
        return None

    def to_json(self) -> dict:
        return {"sensor": self.sensor, "mode": self.mode, "lo": self.lo, "hi": self.hi, "label": self.label,
                "late": self.late, "samples": self.samples}


@dataclass(slots=True)
class SweepResult:
    """Intervals per sensor and mode, the samples taken and the runs they cost."""

    intervals: list[Interval] = field(default_factory=list)
    samples: dict[tuple[str, str], dict[float, str]] = field(default_factory=dict)
    boundaries: list[tuple[str, str, float, float]] = field(default_factory=list)  # (s, m, lo, hi) brackets
    runs: int = 0
    rounds: int = 0
    rows: list[Row] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"intervals": [i.to_json() for i in self.intervals],
                "boundaries": [{"sensor": s, "mode": m, "lo": lo, "hi": hi} for s, m, lo, hi in self.boundaries],
                "samples": {f"{s}_{m}": {f"{t:g}": label for t, label in sorted(d.items())}
                            for (s, m), d in self.samples.items()},
                "runs": self.runs, "rounds": self.rounds}


def _r(t: float) -> float:
    return round(t, 2)


def sweep_grid(duration: float, step: float, event_times: Iterable[float] = ()) -> list[float]:
    """The first sampling grid: multiples of ``step`` in ``[0, duration)`` plus points just before
    each event time and before ``duration`` (``te - 0.05``, ``te - 0.5 step``), rounded to 0.01 s."""
    if not step > 0:
        raise ValueError(f"step must be > 0, got {step!r}")
    pts = {_r(k * step) for k in range(int(math.floor(duration / step)) + 1) if k * step < duration}
    for te in [*event_times, duration]:
        for back in (0.05, 0.5 * step):
            t = _r(te - back)
            if 0.0 <= t < duration:
                pts.add(t)
    return sorted(pts)


def sweep(runner: Runner, sensors: Sequence[str], modes: Sequence[str], duration: float, step: float = 1.0,
          resolution: float = 0.1, event_times: Iterable[float] = (), seed: int | None = None) -> SweepResult:
    """Find, per sensor and mode, the injection times where the outcome changes (see the module doc).

    Parameters
    ----------
    runner : Runner
        Runs the cases (in parallel; a store makes the sweep resumable).
    duration : float
        The nominal run's duration ``T`` (s): injection times are sampled in ``[0, T)``.
    step : float
        The first grid's spacing (s).
    resolution : float
        Bisect until neighbouring samples with different outcomes are at most this far apart (s).
    event_times : iterable of float
        Event times of the nominal run (group boundaries): candidate points are added just before.
    """
    if not resolution >= 0.01:
        raise ValueError(f"resolution must be >= 0.01 s, got {resolution!r}")
    grid = sweep_grid(duration, step, event_times)
    result = SweepResult()
    pairs = [(s, m) for s in sensors for m in modes]
    for p in pairs:
        result.samples[p] = {}

    def sample(points: list[tuple[str, str, float]]) -> None:
        cases = [Case.fault(s, m, t, seed) for s, m, t in points]
        rows = runner.run(cases)
        result.runs += len(cases)
        result.rounds += 1
        result.rows.extend(rows)
        for (s, m, t), row in zip(points, rows):
            result.samples[(s, m)][t] = row.phase_label

    sample([(s, m, t) for s, m in pairs for t in grid])
    brackets: list[tuple[str, str, float, float]] = []
    for p in pairs:
        ts = sorted(result.samples[p])
        for a, b in itertools.pairwise(ts):
            if result.samples[p][a] != result.samples[p][b]:
                brackets.append((*p, a, b))
    while True:
        wide = [br for br in brackets if br[3] - br[2] > resolution + 1e-9 and _r((br[2] + br[3]) / 2) not in (br[2], br[3])]
        if not wide:
            break
        sample([(s, m, _r((lo + hi) / 2)) for s, m, lo, hi in wide])
        nxt = [br for br in brackets if br not in wide]
        for s, m, lo, hi in wide:
            mid = _r((lo + hi) / 2)
            got = result.samples[(s, m)]
            if got[mid] != got[lo]:
                nxt.append((s, m, lo, mid))
            if got[mid] != got[hi]:
                nxt.append((s, m, mid, hi))
        brackets = nxt
    result.boundaries = sorted(brackets)
    for p in pairs:
        got = result.samples[p]
        ts = sorted(got)
        start = ts[0]
        count = 0
        for i, t in enumerate(ts):
            count += 1
            last = i == len(ts) - 1
            if last or got[ts[i + 1]] != got[t]:
                hi = _r(duration) if last else ts[i + 1]
                result.intervals.append(Interval(p[0], p[1], start, hi, got[t], count))
                if not last:
                    start, count = ts[i + 1], 0
    return result


def sweep_text(result: SweepResult) -> str:
    """One line per interval, grouped by sensor and mode."""
    lines = [str(i) for i in result.intervals]
    lines.append(f"{result.runs} runs in {result.rounds} rounds; {len(result.boundaries)} boundaries")
    return "\n".join(lines)
