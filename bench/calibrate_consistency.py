"""Filter consistency on nominal runs: pose NEES and per-sensor NIS over seeded runs of a mission.

Run from the repository root::

    PYTHONPATH=src python bench/calibrate_consistency.py [--runs 20] [examples/two_sites.gn ...]

For every mission it flies ``--runs`` nominal seeds and prints, for the selected filter:

* ANEES: the pose NEES averaged over the runs at each trace row, its mean over time, and the
  fraction of rows whose average lies inside the two-sided 95% interval
  ``chi2(0.025 / 0.975, 3 N) / N`` of an average of ``N`` independent chi-square(3) values
  (Bar-Shalom et al., Sec. 5.4; expected: ~0.95);
* per sensor: the mean NIS per degree of freedom over all runs (expected 1), the fraction of
  single NIS samples above their 95% quantile (expected 0.05), and the fraction of runs whose own
  mean lies inside its 95% interval (the per-run report of ``gnc run --format json``);
* the largest true corridor deviation and estimate error, and any health change (a false alarm).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from gnc.parser.loader import load_file  # noqa: E402
from gnc.pipeline import analyse  # noqa: E402
from gnc.runtime.consistency import chi2_interval  # noqa: E402
from gnc.runtime.executive import prepare  # noqa: E402


def batch(path: str, runs: int) -> dict:
    mission = prepare(analyse(load_file(path)))
    results = [mission.fly((), seed=seed) for seed in range(runs)]
    n = min(len(r.trace) for r in results)
    nees = np.array([r.trace.columns["nees"][:n] for r in results])
    anees = nees.mean(axis=0)
    lo, hi = chi2_interval(3, runs)
    inside = float(np.mean((anees >= lo) & (anees <= hi)))
    out = {"mission": path, "runs": runs, "anees_mean": float(anees[10:].mean()), "anees_bounds": (lo, hi),
           "anees_fraction_in_95": inside, "nis": {}}
    for name in mission.sensor_names:
        per = [r.consistency["nis"][name] for r in results]
        samples = sum(p["samples"] for p in per)
        if not samples:
            continue
        mean = sum(p["mean_per_dof"] * p["samples"] for p in per) / samples
        above = sum(p["fraction_above_95"] * p["samples"] for p in per) / samples
        ok = sum(bool(p["in_bounds"]) for p in per) / runs
        out["nis"][name] = (mean, above, ok)
    out["false_alarms"] = sum(1 for r in results if any(e.kind == "health" for e in r.events))
    out["outcomes"] = sorted({(r.outcome, r.site) for r in results}, key=str)
    out["max_deviation"] = max(leg.max_deviation for r in results for leg in r.legs)
    out["max_error"] = max(float(np.max(np.hypot(r.trace.columns["est_x"] - r.trace.columns["true_x"],
                                                 r.trace.columns["est_y"] - r.trace.columns["true_y"])))
                           for r in results)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("missions", nargs="*", default=["examples/two_sites.gn", "examples/two_sites_scan.gn"])
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    for path in args.missions:
        b = batch(path, args.runs)
        lo, hi = b["anees_bounds"]
        print(f"{path}: {b['runs']} nominal runs, outcomes {b['outcomes']}, false alarms {b['false_alarms']}")
        print(f"  pose ANEES mean {b['anees_mean']:.3f} (expected 3); rows inside the 95% interval "
              f"[{lo:.3f}, {hi:.3f}]: {b['anees_fraction_in_95']:.3f} (expected ~0.95)")
        for name, (mean, above, ok) in b["nis"].items():
            print(f"  NIS {name:<9} mean/dof {mean:.3f} (expected 1), samples above the 95% quantile {above:.3f} "
                  f"(expected 0.05), runs inside their 95% interval {ok:.2f}")
        print(f"  worst true corridor deviation {b['max_deviation']:.3f} m, worst estimate error {b['max_error']:.4f} m")


if __name__ == "__main__":
    main()
