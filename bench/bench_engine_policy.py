"""Measure the engine policy of ``gnc check``: ``auto`` against each engine alone, on the benchmark set.

Usage::

    PYTHONPATH=src python bench/bench_engine_policy.py            # every model, 30 s per run
    PYTHONPATH=src python bench/bench_engine_policy.py --quick    # smaller families, 10 s per run

The set: every ``examples/hytech/*.hy`` (gas_burner.hy, which no forward analysis decides, with its
documented bounds), every shipped goal network lowered to hybrid automata (``examples/*.gn``), and
``bench/bench_checker.py``'s families (``chain`` and ``chain-mutant`` N = 1..64, ``multi`` k = 1..3).
Each model is checked through :func:`gnc.backends.reach.policy.decide` -- exactly what
``gnc check --engine E`` runs after reading the model, vacuity warnings included -- with ``E`` =
``paths``, ``fixpoint`` and ``auto``; each run gets the same ``--timeout``.  Printed per model:
verdict and seconds of each, then ``auto / best`` (``best``: the faster engine among those that
answered safe or unsafe) and a mark where ``auto`` is more than 1.5x slower than the best engine or
inconclusive where an engine proved the answer.  The last lines count both; the policy's
contract is that both counts are zero.  Times are wall clock: on a loaded machine compare
ratios, and use ``--repeat`` (the minimum of the repetitions is kept).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "bench"))

ENGINES = ("paths", "fixpoint", "auto")
LIMIT = 1.5


def models(quick: bool):
    """(name, build, max_states): every model of the benchmark set, built when measured."""
    import bench_checker as bc

    from gnc.parser.hytech import read_hytech, read_hytech_file

    out = []
    for path in sorted((ROOT / "examples").glob("*.gn")):
        def lowered(path=path):
            from gnc.lowering.automata import lower
            from gnc.parser.loader import load_file
            from gnc.pipeline import analyse

            return lower(analyse(load_file(path))).system
        out.append((f"{path.name} (lowered)", lowered, 100_000))
    for path in sorted((ROOT / "examples" / "hytech").glob("*.hy")):
        states = 300 if path.name == "gas_burner.hy" else 100_000  # its documented bound
        out.append((path.name, lambda path=path: read_hytech_file(path), states))
    sizes = [1, 2, 4, 8, 16] if quick else [1, 2, 4, 8, 16, 32, 64]
    for n in sizes:
        out.append((f"chain N={n}", lambda n=n: read_hytech(bc.chain(n), f"chain_{n}.hy"), 100_000))
        out.append((f"chain-mutant N={n}", lambda n=n: read_hytech(bc.chain(n, True), f"mutant_{n}.hy"), 100_000))
    for k in [1, 2, 3]:
        out.append((f"multi k={k}", lambda k=k: read_hytech(bc.multi(k), f"multi_{k}.hy"), 100_000))
    return out


def measure(system, engine: str, timeout: float, max_states: int):
    from gnc.backends.reach import policy

    budget = policy.Budget(max_states, timeout)
    t0 = time.perf_counter()
    result = policy.decide(system, engine, budget)
    return result.verdict, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="auto against each engine alone, on the benchmark set")
    ap.add_argument("--quick", action="store_true", help="families up to N = 16, 10 s per run")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per run (default 30, --quick 10)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per engine and model (the minimum is kept)")
    ap.add_argument("--only", default="", help="only models whose name contains this")
    args = ap.parse_args(argv)
    timeout = args.timeout or (10.0 if args.quick else 30.0)
    from gnc.parser.hytech import read_hytech_file

    warm = read_hytech_file(ROOT / "examples" / "hytech" / "fig8.hy")
    for engine in ENGINES:  # imports (pplpy, HiGHS, scipy) are paid once, not by the first model
        measure(warm, engine, timeout, 100_000)
    print(f"timeout {timeout:g} s per run, minimum of {args.repeat}; seconds are wall clock")
    print(f"{'model':36s} " + " ".join(f"{e:>22s}" for e in ENGINES) + f" {'auto/best':>9s}  note")
    slow = wrong = 0
    worst = 0.0
    for name, build, max_states in models(args.quick):
        if args.only and args.only not in name:
            continue
        system = build()
        row = {}
        for engine in ENGINES:
            runs = [measure(system, engine, timeout, max_states) for _ in range(args.repeat)]
            row[engine] = (runs[0][0], min(t for _, t in runs))
        proved = {e: t for e, (v, t) in row.items() if e != "auto" and v in ("safe", "unsafe")}
        auto_verdict, auto_t = row["auto"]
        note = ""
        ratio = float("nan")
        if proved:
            best = min(proved.values())
            ratio = auto_t / best if best > 0 else 1.0
            worst = max(worst, ratio)
            if auto_verdict not in ("safe", "unsafe"):
                wrong += 1
                note = "AUTO INCONCLUSIVE where an engine proves"
            elif ratio > LIMIT:
                slow += 1
                note = f"auto > {LIMIT}x the best engine"
        cells = " ".join(f"{v:>12s} {t:8.3f} s" for v, t in (row[e] for e in ENGINES))
        print(f"{name:36s} {cells} {ratio:9.2f}  {note}", flush=True)
    print(f"worst auto/best: {worst:.2f}")
    print(f"auto more than {LIMIT}x slower than the best engine: {slow}")
    print(f"auto inconclusive where an engine proves: {wrong}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
