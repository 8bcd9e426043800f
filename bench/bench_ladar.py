"""Cost and accuracy of the physical half of the runtime: LADAR ray casting + scan matching, rover, sensors.

Run from the repository root::

    PYTHONPATH=src python bench/bench_ladar.py [--seeds 5]

It drives the paper's route start -> c1 -> p1 on the true pose (no filters), calls every sensor at
its rate, and prints per-call CPU costs (process time: robust to other load on the machine) of
ray casting (sparse fan vs dense), scan matching (map, point-to-line; point-to-point and
scan-to-scan for comparison), a whole LADAR measurement, DGPS, odometry, a rover step and the
controller, the one-off map-model build, the LADAR pose error, and the simulated seconds per CPU
second of this physical half alone (its share of the 300x budget: 1 / 300 s of CPU per simulated
second = 3.33 ms).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from gnc.runtime.rover import STOP, Command, Rover, WaypointController  # noqa: E402
from gnc.runtime.scanmatch import MapModel, Scan, compose, match_scans, match_to_map  # noqa: E402
from gnc.runtime.sensors import DGPS, Ladar, Odometry  # noqa: E402
from gnc.runtime.types import RoverState  # noqa: E402
from gnc.runtime.world import paper_world  # noqa: E402


def per_call_us(fn, n: int) -> float:
    """Best of 3 batches of CPU time per call (us)."""
    best = math.inf
    for _ in range(3):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - t0) / n * 1e6)
    return best


def drive_route(seed: int, world) -> dict:
    rng = np.random.default_rng(seed)
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    gps, ladar, odo = DGPS(), Ladar(), Odometry()
    cpu = {"rover": 0.0, "ladar": 0.0, "gps": 0.0, "odometry": 0.0, "controller": 0.0}
    errs, iters = [], []
    k = 0
    for a, b in (("start", "c1"), ("c1", "p1")):
        ctrl = WaypointController.for_leg(world.leg(a, b), 0.1)
        while True:
            t0 = time.process_time()
            cmd = ctrl.command(rover.state)
            t1 = time.process_time()
            rover.step(0.05, cmd)
            t2 = time.process_time()
            cpu["controller"] += t1 - t0
            cpu["rover"] += t2 - t1
            s = rover.state
            t0 = time.process_time()
            odo.measure(s, world, rng)
            t1 = time.process_time()
            cpu["odometry"] += t1 - t0
            if k % 4 == 0:
                t0 = time.process_time()
                gps.measure(s, world, rng)
                t1 = time.process_time()
                m = ladar.measure(s, world, rng)
                t2 = time.process_time()
                cpu["gps"] += t1 - t0
                cpu["ladar"] += t2 - t1
                if m is not None:
                    e = m.z - s.pose
                    e[2] = math.remainder(e[2], math.tau)
                    errs.append(e)
                    iters.append(ladar.last_match.iterations)
            k += 1
            if cmd is STOP and rover.at_rest:
                break
    return {"sim": rover.state.t, "cpu": cpu, "errs": np.array(errs), "iters": np.array(iters)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()

    world = paper_world()
    t0 = time.process_time()
    for _ in range(5):
        MapModel(world.segments, resolution=0.02)
    build_ms = (time.process_time() - t0) / 5 * 1e3
    print(f"map model build (2 cm cells, {len(world.segments)} segments): {build_ms:.1f} ms (once per world)")
    model = world.map_model()

    rng = np.random.default_rng(0)
    beams, inc = 90, 2 * math.pi / 90
    pose = np.array([2.0, 0.1, 0.2])
    angles = pose[2] - math.pi + inc * np.arange(beams)

    def row(label: str, us: float, note: str = "") -> None:
        print(f"  {label:46s} {us:8.1f}  {note}")

    def fan(p: np.ndarray) -> np.ndarray:
        return world.cast_fan(p[:2], p[2] - math.pi, inc, beams, 10.0)

    print("\nper call, CPU us (best of 3 batches):")
    row(
        f"ray cast, dense (90 beams x {len(world.segments)} segments)",
        per_call_us(lambda: world.cast_rays(pose[:2], angles, 10.0), 2000),
    )
    row("ray cast, sparse fan (cast_fan)", per_call_us(lambda: fan(pose), 2000))
    scan = Scan(-math.pi, inc, fan(pose) + 0.01 * rng.standard_normal(beams))
    pts = scan.points()
    guess = pose + [0.01, -0.01, 0.005]
    for method, tol, cap in (("point-to-line", 5e-3, 8), ("point-to-line", 1e-4, 10), ("point-to-point", 1e-4, 30)):
        kw = {"method": method, "tol_xy": tol, "tol_theta": tol, "max_iterations": cap}
        res = match_to_map(pts, model, guess, **kw)
        us = per_call_us(lambda kw=kw: match_to_map(pts, model, guess, **kw), 500)
        err = np.abs(res.pose - pose).max() * 1e3
        row(f"match_to_map {method}, tol {tol:g}", us, f"{res.iterations} iterations, max error {err:.2f} mm|mrad")
    inc_true = np.array([0.1, 0.01, 0.03])
    scan2 = Scan(-math.pi, inc, fan(compose(pose, inc_true)) + 0.01 * rng.standard_normal(beams))
    res = match_scans(scan, scan2, np.zeros(3))
    err = np.abs(res.pose - inc_true).max() * 1e3
    us = per_call_us(lambda: match_scans(scan, scan2, np.zeros(3)), 100)
    row("match_scans (IDC, scan-to-scan)", us, f"{res.iterations} iterations, max error {err:.2f} mm|mrad")
    state = RoverState(1.0, 2.0, 0.1, 0.2, 0.5, 0.05)
    lad, gps, odo = Ladar(), DGPS(), Odometry()
    lad.measure(state, world, rng)
    row("Ladar.measure (cast + noise + match)", per_call_us(lambda: lad.measure(state, world, rng), 1000))
    row("DGPS.measure", per_call_us(lambda: gps.measure(state, world, rng), 5000))
    row("Odometry.measure", per_call_us(lambda: odo.measure(state, world, rng), 5000))
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 0.5, 0.1))
    row("Rover.step(0.05 s = 5 sub-steps)", per_call_us(lambda: rover.step(0.05, Command(0.5, 0.1)), 5000))
    ctrl = WaypointController((0.0, 0.0), (6.0, 0.0))
    p = np.array([1.0, 0.1, 0.1])
    row("WaypointController.command", per_call_us(lambda: ctrl.command(p), 5000))

    print(f"\npaper route start -> c1 -> p1 on the true pose, {args.seeds} seeds (LADAR, DGPS 5 Hz; odometry 20 Hz):")
    runs = [drive_route(seed, world) for seed in range(args.seeds)]
    sim = sum(r["sim"] for r in runs)
    total = {k: sum(r["cpu"][k] for r in runs) for k in runs[0]["cpu"]}
    for k, v in total.items():
        print(f"  {k:10s} {v / sim * 1e3:6.3f} ms CPU per simulated s")
    allcpu = sum(total.values())
    print(f"  physical half alone: {sim / allcpu:,.0f} simulated s per CPU s")
    print(f"  = {allcpu / sim * 1e3:.3f} ms of the 3.33 ms per simulated s that 300x allows")
    errs = np.vstack([r["errs"] for r in runs])
    iters = np.concatenate([r["iters"] for r in runs])
    rms = np.sqrt((errs**2).mean(axis=0)) * 1e3
    worst = np.abs(errs[:, :2]).max() * 1e3
    print(
        f"  LADAR pose error RMS x {rms[0]:.2f} mm, y {rms[1]:.2f} mm, theta {rms[2]:.2f} mrad;"
        f" max |x|,|y| {worst:.2f} mm"
    )
    print(f"  {iters.mean():.2f} scan-matching iterations per scan")


if __name__ == "__main__":
    main()
