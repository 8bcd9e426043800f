"""Campaign throughput: runs per second and simulated seconds per wall second, by worker count.

    PYTHONPATH=src python bench/bench_campaign.py [MISSION.gn] [--times 20] [--workers 1,2] [--repeat 2]

Runs the matrix (nominal + every sensor x fail/degrade x ``--times``) with a results store in a
temporary folder, once per worker count and repetition, and prints wall time, runs/s, the
real-time factor and the speed-up against one worker.  Then resumes the last store (every case
cached) to time the store's overhead.  Timings depend on the machine's load: report ratios.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("mission", nargs="?", default=str(ROOT / "examples" / "two_sites.gn"))
    ap.add_argument("--times", type=int, default=20)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()

    from gnc.pipeline import analyse_file
    from gnc.runtime.campaign import Case, Runner, campaign_cases, injection_times
    from gnc.runtime.executive import prepare
    from gnc.runtime.store import Store

    report = analyse_file(args.mission)
    mission = prepare(report)
    with Runner(report, workers=1) as r:
        nominal = r.run([Case(None, None, None)])[0]
    cases = [Case(None, None, None)] + campaign_cases(mission.sensor_names, injection_times(nominal.t_end, args.times))
    print(f"{Path(args.mission).name}: {len(cases)} runs, nominal {nominal.t_end:.1f} s simulated")
    base = None
    last_dir = None
    for w in [int(x) for x in args.workers.split(",")]:
        walls, sims = [], []
        for _ in range(args.repeat):
            folder = tempfile.mkdtemp(prefix="gnc-bench-")
            with Store(folder, {"mission": {}, "options": {}}) as store, Runner(report, workers=w, store=store) as r:
                t0 = time.perf_counter()
                rows = r.run(cases)
                walls.append(time.perf_counter() - t0)
                store.write_table()
            sims.append(sum(row.t_end for row in rows))
            last_dir = folder
        wall = statistics.median(walls)
        base = base or wall
        print(f"  workers {w}: {wall:7.1f} s wall (median of {len(walls)}), {len(cases) / wall:5.2f} runs/s, "
              f"real-time factor {sims[0] / wall:6.1f}x, speed-up {base / wall:4.2f}x")
    with Store(last_dir, {"mission": {}, "options": {}}, resume=True) as store, Runner(report, store=store) as r:
        t0 = time.perf_counter()
        r.run(cases)
        print(f"  resume of a complete store: {time.perf_counter() - t0:.3f} s for {len(cases)} cached cases")


if __name__ == "__main__":
    main()
