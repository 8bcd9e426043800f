"""Digests of seeded flights: the check that a speed change left the results alone.

Run from the repository root, before and after a change::

    PYTHONPATH=src python bench/flight_digests.py > before.txt
    ... change ...
    PYTHONPATH=src python bench/flight_digests.py > after.txt
    diff before.txt after.txt

Every case (mission, injections, seed, filter-bank backend) is flown once; the line printed is
the SHA-256 of its JSON summary (without the wall time and real-time factor) and of its trace
(every column's bytes), and, to see *how* two runs differ when they do, the final estimate error
and the outcome. Identical lines mean bit-identical flights. ``--tolerance`` instead compares
with a previous output (``--against FILE``) by the numbers: the trace columns agree within the
given relative tolerance (for a change that reorders floating-point sums), printed per case.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

MISSIONS = {"map": ROOT / "examples" / "two_sites.gn", "scan": ROOT / "examples" / "two_sites_scan.gn"}

#: (mission, injections, seeds): nominal runs and one of every fault mode and sensor.
CASES: list[tuple[str, tuple[str, ...], tuple[int, ...]]] = [
    ("map", (), (0, 1, 2, 3)),
    ("map", ("ladar_drift(0.02)@t=10",), (0, 1)),
    ("map", ("odometry_stuck@t=12",), (0,)),
    ("map", ("gps_fail@t=8",), (0,)),
    ("map", ("gps_bias(0.1)@t=8",), (1,)),
    ("map", ("ladar_degrade@t=8",), (0,)),
    ("map", ("ladar_intermittent(0.3)@t=8",), (2,)),
    ("map", ("odometry_noise(5)@t=8", "gps_dropout(2)@t=14"), (0,)),
    ("scan", (), (0, 1, 2)),
    ("scan", ("ladar_drift(0.02)@t=10",), (0,)),
    ("scan", ("odometry_stuck@t=12",), (0,)),
    ("scan", ("gps_fail@t=8",), (0,)),
    ("scan", ("ladar_noise(5)@t=8",), (1,)),
    ("scan", ("ladar_stuck@t=8",), (0,)),
]


def _flights(backends: list[str]):
    from gnc.pipeline import analyse_file
    from gnc.runtime.driver import DriverConfig
    from gnc.runtime.executive import ExecutiveConfig, prepare
    from gnc.runtime.faults import parse_injections

    missions = {name: prepare(analyse_file(path)) for name, path in MISSIONS.items()}
    for backend in backends:
        config = ExecutiveConfig(driver=DriverConfig(backend=backend))
        for name, injections, seeds in CASES:
            mission = missions[name]
            parsed = parse_injections(list(injections), sensors=mission.sensor_names)
            for seed in seeds:
                label = f"{backend:<5} {name:<4} seed {seed} {' '.join(injections) or 'nominal'}"
                yield label, mission.fly(parsed, seed=seed, config=config)


def _digest(result) -> tuple[str, str]:
    summary = result.summary()
    summary.pop("wall_time")
    summary.pop("real_time_factor")
    js = hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()[:16]
    h = hashlib.sha256()
    for name, column in result.trace.columns.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(column).tobytes())
    return js, h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", action="append", choices=["numpy", "numba"],
                        help="filter-bank backends (default: both when numba is installed)")
    parser.add_argument("--save", help="also save every trace (npz) under this directory")
    parser.add_argument("--against", help="a --save directory to compare the traces with numerically")
    parser.add_argument("--tolerance", type=float, default=1e-9, help="relative tolerance of --against")
    args = parser.parse_args()
    backends = args.backend
    if not backends:
        try:
            import numba  # noqa: F401

            backends = ["numpy", "numba"]
        except ImportError:
            backends = ["numpy"]
    for i, (label, result) in enumerate(_flights(backends)):
        js, tr = _digest(result)
        est = result.trace.columns
        err = float(np.hypot(est["est_x"][-1] - est["true_x"][-1], est["est_y"][-1] - est["true_y"][-1]))
        line = f"{label:<58} json {js} trace {tr}  {result.outcome}@{result.site} err {err:.6f}"
        if args.save:
            Path(args.save).mkdir(parents=True, exist_ok=True)
            np.savez(Path(args.save) / f"{i}.npz", **result.trace.columns)
        if args.against:
            old = np.load(Path(args.against) / f"{i}.npz")
            worst = 0.0
            same_shape = set(old.files) == set(est)
            for name in old.files if same_shape else ():
                a, b = old[name].astype(float), est[name].astype(float)
                if a.shape != b.shape:
                    same_shape = False
                    break
                scale = np.maximum(np.abs(a), 1.0)
                worst = max(worst, float(np.max(np.abs(a - b) / scale, initial=0.0)))
            verdict = "same shape" if same_shape else "DIFFERENT SHAPE"
            ok = same_shape and worst <= args.tolerance
            line += f"  vs saved: {verdict}, worst relative difference {worst:.2e} {'ok' if ok else 'EXCEEDS'}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
