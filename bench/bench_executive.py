"""Real-time factor of ``gnc run``: the goal executive flying the paper's mission (examples/two_sites.gn).

Run from the repository root::

    PYTHONPATH=src python bench/bench_executive.py [--repeats 5]

It prints, for the nominal run and the paper's fault cases (GPS fail before/after GetToP1 starts,
LADAR and odometry fail), the real-time factor of the flight loop (simulated seconds per
wall-clock second and per CPU second of this process, the latter robust to other load), against
the runtime driver on the same route (the executive's overhead: goal monitoring, elaboration and
the extra trace columns), and the end-to-end wall time of ``gnc run`` as a subprocess (interpreter
start, parsing, static checks, the flight and the output), plus the campaign matrix's wall time.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from gnc.pipeline import analyse_file  # noqa: E402
from gnc.runtime.driver import drive  # noqa: E402
from gnc.runtime.faults import Injection  # noqa: E402
from gnc.runtime.executive import prepare  # noqa: E402

PAPER = ROOT / "examples" / "two_sites.gn"
CASES = {
    "nominal": (),
    "gps_fail@t=5 (-> p2)": (Injection("gps", "fail", 5.0),),
    "gps_fail@t=16 (safed)": (Injection("gps", "fail", 16.0),),
    "ladar_fail@t=5": (Injection("ladar", "fail", 5.0),),
    "odometry_degrade@t=5": (Injection("odometry", "degrade", 5.0),),
}


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    mission = prepare(analyse_file(PAPER))
    mission.fly()  # warm-up: numba kernels load, the LADAR map model is built
    print(f"{'case':<24} {'outcome':<10} {'sim s':>6} {'RTF wall':>9} {'RTF cpu':>8}")
    for name, injections in CASES.items():
        walls, cpus = [], []
        for seed in range(args.repeats):
            result, wall, cpu = _timed(lambda: mission.fly(injections, seed=seed))
            walls.append(result.t_end / wall)
            cpus.append(result.t_end / cpu)
        print(f"{name:<24} {result.outcome:<10} {result.t_end:6.1f} {statistics.median(walls):8.0f}x "
              f"{statistics.median(cpus):7.0f}x")
    # the driver on the executive's own world and route: the executive's overhead
    sensors_route = ["start", "c1", "p1"]
    ratios = []
    for seed in range(args.repeats):
        result, wall_exec, _ = _timed(lambda: mission.fly(seed=seed))
        res, wall_drive, _ = _timed(lambda: drive(mission.world, sensors_route, mission.sensors(), seed=seed))
        ratios.append(wall_exec / wall_drive)
    print(f"executive / driver wall time on the nominal route: {statistics.median(ratios):.2f}")
    walls = []
    for _ in range(max(1, args.repeats // 2)):
        w0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "gnc", "run", str(PAPER)], check=True, capture_output=True,
                       env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
        walls.append(time.perf_counter() - w0)
    print(f"gnc run examples/two_sites.gn end to end: {statistics.median(walls):.2f} s wall "
          f"(about {result.t_end:.0f} s simulated: {result.t_end / statistics.median(walls):.0f}x)")
    w0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gnc", "campaign", str(PAPER)], check=True, capture_output=True,
                   env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    print(f"gnc campaign (31 runs, local pool): {time.perf_counter() - w0:.1f} s wall")


if __name__ == "__main__":
    main()
