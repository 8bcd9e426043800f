"""Hunt for nominal false alarms: random routes and seeds, no fault, both LADAR modes.

Run from the repository root::

    PYTHONPATH=src python bench/nominal_hunt.py [--runs 200] [--mode map|scan|both] [--start 0]

Each run draws a route the way ``tests/runtime/test_nominal_drive.py``'s property does (3-5
sites, legs of 0.8-9 m in any direction, corridor half-widths 0.3-1 m; the world is
``world_from_route``'s), flies it with ``gnc.runtime.driver.drive`` and reports every health
change (a false alarm: no fault was injected) and every route not completed. Run ``i`` uses the
generator ``numpy.random.default_rng(i)`` for the route and ``i`` as the drive's seed, so a
reported index reproduces with ``--start i --runs 1``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


def random_route(rng: np.random.Generator):
    n = int(rng.integers(3, 6))
    points = [(0.0, 0.0)]
    for _ in range(n - 1):
        length = float(rng.uniform(0.8, 9.0))
        if rng.random() < 0.5:
            heading = float(rng.choice([0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi]))
        else:
            heading = float(rng.uniform(-math.pi, math.pi))
        x, y = points[-1]
        points.append((round(x + length * math.cos(heading), 2), round(y + length * math.sin(heading), 2)))
    names = [f"s{i}" for i in range(n)]
    legs = [(names[i], names[i + 1], round(float(rng.uniform(0.3, 1.0)), 2)) for i in range(n - 1)]
    return dict(zip(names, points)), legs, names


def run(index: int, mode: str):
    from gnc.runtime.driver import drive
    from gnc.runtime.sensors import default_sensors
    from gnc.runtime.world import world_from_route

    sites, legs, route = random_route(np.random.default_rng(index))
    world = world_from_route(sites, legs)
    result = drive(world, route, default_sensors(ladar_mode=mode), seed=index)
    return sites, legs, result


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--mode", default="both", choices=["map", "scan", "both"])
    args = ap.parse_args()
    modes = ["map", "scan"] if args.mode == "both" else [args.mode]
    for mode in modes:
        t0 = time.perf_counter()
        alarms = incomplete = 0
        sim = 0.0
        for i in range(args.start, args.start + args.runs):
            sites, legs, result = run(i, mode)
            sim += result.final_state.t
            if result.changes:
                alarms += 1
                print(f"[{mode}] run {i}: FALSE ALARM {[str(c) for c in result.changes]} sites={sites} legs={legs}",
                      flush=True)
            if not result.completed:
                incomplete += 1
                print(f"[{mode}] run {i}: NOT COMPLETED {[(l.leg, l.arrived, round(l.max_deviation, 3)) for l in result.legs]}"
                      f" sites={sites} legs={legs}", flush=True)
        print(f"[{mode}] {args.runs} runs ({args.start}..{args.start + args.runs - 1}): {alarms} with a false alarm, "
              f"{incomplete} not completed; {sim:.0f} simulated s in {time.perf_counter() - t0:.0f} s wall", flush=True)


if __name__ == "__main__":
    main()
