"""Real-time factor of the runtime: the paper's route with the filter bank, health voting and scan matching.

Run from the repository root::

    PYTHONPATH=src python bench/bench_runtime.py [--repeats 5] [--profile-top 20]

It prints

1. the real-time factor (simulated seconds per wall-clock second, and per CPU second of this process,
   which is robust to other load on the machine) of the paper's route start -> c1 -> p1 with the
   three sensors at their stated rates (DGPS 5 Hz, LADAR 5 Hz with map scan matching, odometry
   20 Hz), i.e. 7 filters, against the targets 300x and 1000x, for the numba and the numpy backend
   of the filter bank (numba only when installed);
2. the same with 4 and 5 sensors (a second DGPS, then a second odometry): 15 and 31 filters;
3. the RTF with odometry at 10 Hz (the sensor that sets the event rate);
4. the cost of one bank update and prediction at 7, 15 and 31 filters;
5. a cProfile summary of the 3-sensor run: the share of the main components and the top functions.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np

from gnc.runtime.driver import DriverConfig, drive
from gnc.runtime.kalman import FilterBank
from gnc.runtime.sensors import DGPS, Ladar, Odometry
from gnc.runtime.types import MEASUREMENT_KINDS, Measurement
from gnc.runtime.world import paper_world

ROUTE = ["start", "c1", "p1"]


def make_sensors(n: int, odometry_hz: float = 20.0):
    """3, 4 or 5 sensors: the paper's three, then a second DGPS, then a second odometry."""
    sensors = [DGPS("gps"), Ladar("ladar"), Odometry("odometry", rate_hz=odometry_hz)]
    if n >= 4:
        sensors.append(DGPS("gps2"))
    if n >= 5:
        sensors.append(Odometry("odometry2", rate_hz=odometry_hz))
    if not 3 <= n <= 5:
        raise ValueError("n must be 3, 4 or 5")
    return sensors


def measure_rtf(n_sensors: int, repeats: int, odometry_hz: float = 20.0, backend: str = "auto") -> dict:
    world = paper_world()
    config = DriverConfig(backend=backend)
    drive(world, ROUTE, make_sensors(n_sensors, odometry_hz), seed=0, config=config)  # warm-up, JIT
    walls, cpus, sim = [], [], 0.0
    for seed in range(repeats):
        sensors = make_sensors(n_sensors, odometry_hz)
        w0, c0 = time.perf_counter(), time.process_time()
        result = drive(world, ROUTE, sensors, seed=seed, config=config)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        sim = result.final_state.t
        if not result.completed or result.changes:
            raise RuntimeError(f"benchmark run was not nominal: {result.legs} {result.changes}")
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return {"sensors": n_sensors, "filters": 2**n_sensors - 1, "backend": backend, "sim_s": sim, "wall_s": wall, "cpu_s": cpu,
            "rtf_wall": sim / wall, "rtf_cpu": sim / cpu}


def bank_microbench(n_sensors: int, backend: str, number: int = 3000) -> dict:
    kinds = ["position", "pose", "velocity", "position", "velocity"][:n_sensors]
    bank = FilterBank([(f"s{j}", k) for j, k in enumerate(kinds)], [0, 0, 0, 0.5, 0.1], np.eye(5) * 0.01,
                      rate_limits=(1.0, 3.0), backend=backend)
    bank.set_control(0.0, 0.5, 0.1)
    rng = np.random.default_rng(0)
    out = {}
    for kind in ("position", "pose", "velocity"):
        j = kinds.index(kind)
        dim = MEASUREMENT_KINDS[kind]
        m = Measurement(f"s{j}", kind, 0.0, rng.normal(0, 0.01, dim), np.eye(dim) * 1e-3, True)
        out[kind] = _best_us(lambda m=m: bank.update(m), number)
    clock = [0.0]

    def predict():
        clock[0] += 0.05
        bank.predict(clock[0])

    out["predict"] = _best_us(predict, number)
    return out


def _best_us(fn, number: int) -> float:
    """Best of five CPU-time measurements of ``number`` calls, in microseconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=5, timer=time.process_time)) / number * 1e6


COMPONENTS = {
    "bank.update (filters, incl. predict)": ("kalman.py", "update"),
    "bank.predict (all calls)": ("kalman.py", "predict"),
    "LADAR measure (ray cast + scan match)": ("sensors.py", "measure", "Ladar"),
    "  scan matching (match_to_map)": ("scanmatch.py", "match_to_map"),
    "  ray casting (scan)": ("sensors.py", "scan"),
    "health vote (evaluate)": ("health.py", "evaluate"),
    "rover integration (step)": ("rover.py", "step"),
    "waypoint controller (command)": ("rover.py", "command"),
    "trace recording (add)": ("driver.py", "add"),
}


def profile_run(top: int, backend: str) -> None:
    world = paper_world()
    config = DriverConfig(backend=backend)
    drive(world, ROUTE, make_sensors(3), seed=0, config=config)
    prof = cProfile.Profile()
    prof.enable()
    drive(world, ROUTE, make_sensors(3), seed=0, config=config)
    prof.disable()
    stats = pstats.Stats(prof)
    total = max(ct for (_, _, name), (_, _, _, ct, _) in stats.stats.items() if name == "drive")
    print(f"\ncProfile of one 3-sensor run, {backend} backend ({total * 1e3:.0f} ms under the profiler; "
          "cumulative shares):")
    for label, key in COMPONENTS.items():
        ct = 0.0
        for (path, line, name), (_, _, _, cum, _) in stats.stats.items():
            if name != key[1] or not path.endswith(key[0]):
                continue
            if len(key) == 3:
                # Sensor classes share the method name: pick LADAR's by its source line range.
                source = Path(path).read_text().splitlines()
                owner = next((ln for ln in reversed(source[:line]) if ln.startswith("class ")), "")
                if key[2] not in owner:
                    continue
            ct += cum
        print(f"  {label:42s} {ct * 1e3:7.1f} ms  {ct / total * 100:5.1f} %")
    print(f"\nTop {top} functions by own time:")
    stats.sort_stats("tottime").print_stats(top)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per configuration (median reported)")
    parser.add_argument("--profile-top", type=int, default=20, help="functions in the profile listing")
    args = parser.parse_args(argv)

    try:
        import numba  # noqa: F401

        backends = ["numba", "numpy"]
    except ImportError:
        backends = ["numpy"]
        print("numba is not installed: only the numpy backend is measured (pip install numba)")
    print("Real-time factor, paper route start -> c1 -> p1 (median of", args.repeats, "seeds)")
    print("(CPU = simulated s per CPU s of this process: robust to other load on the machine)")
    print(f"{'backend':>8} {'sensors':>8} {'filters':>8} {'sim s':>7} {'wall ms':>8} {'RTF wall':>9} {'RTF cpu':>8}")
    table = {}
    for backend in backends:
        for n in (3, 4, 5):
            r = measure_rtf(n, args.repeats, backend=backend)
            table[backend, n] = r
            print(f"{backend:>8} {r['sensors']:>8} {r['filters']:>8} {r['sim_s']:>7.1f} {r['wall_s'] * 1e3:>8.1f} "
                  f"{r['rtf_wall']:>8.0f}x {r['rtf_cpu']:>7.0f}x")
    for backend in backends:
        rtf = table[backend, 3]["rtf_cpu"]
        verdict = "meets" if rtf >= 300 else "MISSES"
        print(f"\n{backend}: 3 sensors / 7 filters {rtf:.0f}x (CPU), {verdict} the 300x target; "
              f"{rtf / 1000:.2f} of 1000x (a further {1000 / rtf:.1f}x speed-up needed).")
        for n in (4, 5):
            r = table[backend, n]
            print(f"  {n} sensors / {r['filters']} filters: {r['rtf_cpu']:.0f}x, {r['rtf_cpu'] / rtf:.2f} of 3 sensors")

    slow = measure_rtf(3, args.repeats, odometry_hz=10.0, backend=backends[0])
    print(f"\nSensitivity ({backends[0]}): odometry at 10 Hz instead of 20 Hz (3 sensors): "
          f"{slow['rtf_cpu']:.0f}x CPU, {slow['rtf_wall']:.0f}x wall")

    print("\nBank cost per call (us, CPU) by number of filters:")
    print(f"{'backend':>8} {'filters':>8} {'position':>9} {'pose':>7} {'velocity':>9} {'predict':>8}")
    for backend in backends:
        for n in (3, 4, 5):
            b = bank_microbench(n, backend)
            print(f"{backend:>8} {2**n - 1:>8} {b['position']:>9.1f} {b['pose']:>7.1f} {b['velocity']:>9.1f} "
                  f"{b['predict']:>8.1f}")

    for backend in backends:
        profile_run(args.profile_top, backend)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
