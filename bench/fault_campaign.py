"""Fault-detection evidence: seeded runs per fault case, with detection, blame, latency and outcome.

Run from the repository root::

    PYTHONPATH=src python bench/fault_campaign.py [--runs 50] [--workers 1] [--cases "[map] nominal,ladar_drift" ...]
    PYTHONPATH=src python bench/fault_campaign.py --runs 20 --extra "map:gps_drift(0.05)@t=8" ...

For every case (a fault injected into ``examples/two_sites.gn`` (map-matching LADAR) or
``examples/two_sites_scan.gn`` (scan-to-scan LADAR), or none) it flies ``--runs`` seeds and
prints one table row:

* detection rate: runs in which the injected sensor's health was lowered after the injection;
* wrong-blame rate: runs in which a sensor without a fault of its own was lowered (for the
  nominal cases: the false-alarm rate);
* latency median / 95th percentile (s) over the detected runs;
* outcomes (``completed@p1``, ``completed@p2``, ``safed``, ...) and the runs in which the true
  rover left a corridor, and the worst true estimate error while a leg was driven (m).

Each run is :meth:`gnc.runtime.executive.Mission.fly` with seed ``0 .. runs - 1``; the runs are
independent, spread over ``--workers`` processes.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

MAP, SCAN = "examples/two_sites.gn", "examples/two_sites_scan.gn"
SENSORS = ("gps", "ladar", "odometry")
#: every fault mode at its default severity (``gnc.runtime.faults.DEFAULT_SEVERITY``), written out
MODES = ("fail", "degrade", "bias(0.1)", "drift(0.02)", "stuck", "dropout(2)", "intermittent(0.3)", "noise(5)")


def _cases() -> dict[str, tuple[str, tuple[str, ...]]]:
    out: dict[str, tuple[str, tuple[str, ...]]] = {}
    for mission, tag in ((MAP, "map"), (SCAN, "scan")):
        out[f"[{tag}] nominal"] = (mission, ())
        # the two cases of the issue: a LADAR drifting at 2 cm/s, a stuck odometer
        out[f"[{tag}] ladar_drift(0.02)@10"] = (mission, ("ladar_drift(0.02)@t=10",))
        out[f"[{tag}] odometry_stuck@12"] = (mission, ("odometry_stuck@t=12",))
        for sensor in SENSORS:
            for mode in MODES:
                out[f"[{tag}] {sensor}_{mode}@8"] = (mission, (f"{sensor}_{mode}@t=8",))
    return out


#: case -> (mission, injections): both LADAR modes, nominal, the issue's two cases, and every fault
#: mode of every sensor at t = 8 s (a fault of the first leg, c1 reached at ~14 s)
CASES: dict[str, tuple[str, tuple[str, ...]]] = _cases()

_MISSIONS: dict = {}


def _mission(path: str):
    if path not in _MISSIONS:
        from gnc.parser.loader import load_file
        from gnc.pipeline import analyse
        from gnc.runtime.executive import prepare

        _MISSIONS[path] = prepare(analyse(load_file(path)))
    return _MISSIONS[path]


def run_one(args: tuple[str, tuple[str, ...], int]) -> dict:
    path, texts, seed = args
    from gnc.runtime.faults import parse_injections

    mission = _mission(path)
    result = mission.fly(parse_injections(texts, mission.sensor_names), seed=seed)
    c = result.trace.columns
    driving = c["leg"] >= 0
    err = np.hypot(c["est_x"] - c["true_x"], c["est_y"] - c["true_y"])
    return {
        "faults": result.faults,
        "wrong": list(result.wrong_blame),
        "outcome": f"{result.outcome}@{result.site}" if result.outcome == "completed" else result.outcome,
        "corridor_ok": result.corridor_ok,
        "max_error": float(err[driving].max()) if driving.any() else 0.0,
        "wall": result.wall_time,
        "sim": result.t_end,
    }


def summarise(name: str, rows: list[dict]) -> str:
    n = len(rows)
    faults = [f for r in rows for f in r["faults"] if f["effective"]]
    detected = [f for f in faults if f["detected"]]
    lat = sorted(f["latency"] for f in detected)
    det = f"{len(detected) / len(faults):.2f}" if faults else "-"
    wrong = sum(1 for r in rows if r["wrong"]) / n
    med = f"{statistics.median(lat):.2f}" if lat else "-"
    p95 = f"{lat[min(len(lat) - 1, int(round(0.95 * (len(lat) - 1))))]:.2f}" if lat else "-"
    outcomes = ", ".join(f"{k} {v}" for k, v in Counter(r["outcome"] for r in rows).most_common())
    left = sum(1 for r in rows if not r["corridor_ok"])
    worst = max(r["max_error"] for r in rows)
    return (f"| {name} | {n} | {det} | {wrong:.2f} | {med} | {p95} | {outcomes} | {left} | {worst:.3f} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--cases", default="", help="comma-separated substrings of case names (default: all)")
    ap.add_argument("--extra", action="append", default=[], metavar="MODE:INJECTION",
                    help="an extra case, e.g. 'map:gps_drift(0.05)@t=8' or 'scan:gps_drift(0.1)@t=8' "
                         "(repeatable; with --extra only, just those cases run)")
    args = ap.parse_args()
    extra = {}
    for text in args.extra:
        tag, _, inj = text.partition(":")
        if tag not in ("map", "scan") or not inj:
            ap.error(f"--extra {text!r}: expected map:INJECTION or scan:INJECTION")
        extra[f"[{tag}] {inj.replace('@t=', '@')}"] = (MAP if tag == "map" else SCAN, (inj,))
    CASES.update(extra)
    if extra and not args.cases:
        wanted = list(extra)
    else:
        wanted = [c for c in CASES if not args.cases or any(w in c for w in args.cases.split(","))]
    print("| case | runs | detection rate | wrong-blame rate | latency median (s) | latency 95th (s) "
          "| outcomes | left corridor | worst est. error (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    sim = wall = 0.0
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for name in wanted:
            path, texts = CASES[name]
            rows = list(pool.map(run_one, [(path, texts, seed) for seed in range(args.runs)]))
            sim += sum(r["sim"] for r in rows)
            wall += sum(r["wall"] for r in rows)
            print(summarise(name, rows), flush=True)
    print(f"\n{len(wanted)} cases x {args.runs} runs in {time.perf_counter() - t0:.0f} s wall; flight loops "
          f"{sim:.0f} simulated s in {wall:.0f} s ({sim / wall:.0f}x real time, under load)")


if __name__ == "__main__":
    main()
