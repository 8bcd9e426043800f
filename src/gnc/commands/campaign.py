"""``gnc campaign MISSION.gn``: the fault-injection matrix of the paper's Section V.A.

The nominal run first (its duration spreads the injection times), then every sensor failed and
degraded at ``--times`` times, in a local process pool (``--workers``) or on a Dask cluster
(``--dask SCHEDULER_ADDRESS``).  Prints the table (sensor, mode, t, outcome, goal reached,
safed-by, corridor ok) or, with ``--format json``, ``{"file", "seed", "times", "rows"}``.
Exit 0 when every run ended (completed or safed), 3 when some run hit the simulation budget.
"""

from __future__ import annotations

import json
import sys
import time

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError


def run(args) -> int:
    from gnc.pipeline import analyse_file
    from gnc.runtime.campaign import (
        Case,
        campaign_cases,
        injection_times,
        run_case,
        run_cases,
    )
    from gnc.runtime.executive import prepare

    if args.times < 1:
        raise GncError(Diagnostic("RT020", f"--times must be >= 1, got {args.times}"))
    if args.workers is not None and args.workers < 1:
        raise GncError(Diagnostic("RT020", f"--workers must be >= 1, got {args.workers}"))
    if args.dask is not None:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise GncError(Diagnostic("RT021", "--dask needs the 'dask[distributed]' package, which is not installed",
                                      help="pip install 'dask[distributed]', or run without --dask "
                                           "(a local process pool)")) from None
    report = analyse_file(args.file)
    mission = prepare(report)  # validates the mission before any worker starts
    wall0 = time.perf_counter()
    nominal = run_case(report, Case(None, None, None), args.seed, args.max_time)
    times = injection_times(nominal.t_end, args.times)
    cases = campaign_cases(mission.sensor_names, times)
    rows = [nominal] + run_cases(report, cases, args.seed, args.max_time, args.workers, args.dask)
    wall = time.perf_counter() - wall0
    if args.format == "json":
        print(json.dumps({"file": args.file, "seed": args.seed, "times": list(times),
                          "wall_time": round(wall, 3), "rows": [r.to_json() for r in rows]}, indent=2))
    else:
        sys.stdout.write(table_text(rows) + "\n")
        simulated = sum(r.t_end for r in rows)
        print(f"{len(rows)} runs, {simulated:.0f} s simulated in {wall:.1f} s wall")
    return exit_codes.INCONCLUSIVE if any(r.outcome == "timeout" for r in rows) else exit_codes.OK


def table_text(rows) -> str:
    """The campaign table, fixed-width."""
    head = ("sensor", "mode", "t (s)", "outcome", "reached", "safed by", "t safe", "corridor", "locations")
    body = []
    for r in rows:
        body.append((
            r.sensor or "-", r.mode or "nominal", "-" if r.t is None else f"{r.t:g}", r.outcome, r.site or "-",
            r.safed_by or "-", "-" if r.t_fail is None else f"{r.t_fail:.1f}", "ok" if r.corridor_ok else "LEFT",
            " > ".join(r.locations),
        ))
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip() for b in body]
    return "\n".join(lines)
