"""``gnc run MISSION.gn``: fly the mission on the built-in rover with the goal executive.

Text output: the event log, the result (``completed`` with the goals achieved and the site
reached, or ``safed`` with the goal that failed, why and when), the corridor report and the
real-time factor.  ``--format json`` prints :meth:`gnc.runtime.executive.RunResult.summary`.
A run is not a verification: safing is a valid outcome (exit 0).  Exit 3 when the simulation
budget (``--max-time``) runs out before the mission ends; 2 on bad input (a malformed or unknown
``--inject``: ``RT0xx`` diagnostics with a did-you-mean).

One flight runs the numpy filter bank by default (``--backend``): loading numba's compiled kernels
costs about a second, more than they save on a mission of a few minutes (``bench/bench_flight.py``).
The two agree to rounding (the JSON summary, rounded to 6 digits, is the same on the examples).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import math

from gnc import exit_codes


def check_flight_options(seed: int, max_time: float) -> None:
    """Refuse a seed or simulated-time budget no run can use (``RT020``, exit 2), before any work.

    ``gnc run`` and ``gnc campaign`` share these options and this rule: the seed is a whole
    number >= 0 (numpy's generators take no negative seed), the budget a finite number of
    seconds > 0."""
    from gnc.diagnostics import Diagnostic, GncError

    if seed < 0:
        raise GncError(Diagnostic("RT020", f"--seed must be a whole number >= 0, got {seed}"))
    if not (max_time > 0 and math.isfinite(max_time)):
        raise GncError(Diagnostic("RT020", f"--max-time must be a finite number of seconds > 0, got {max_time:g}",
                                  help="the default budget is 600 s of simulated time"))


def run(args) -> int:
    from gnc.parser.loader import load_file
    from gnc.pipeline import analyse
    from gnc.runtime.faults import parse_injections
    from gnc.runtime.driver import DriverConfig
    from gnc.runtime.executive import TIMEOUT, ExecutiveConfig, prepare, result_text

    check_flight_options(args.seed, args.max_time)
    program = load_file(args.file)
    report = analyse(program)
    mission = prepare(report)
    injections = parse_injections(args.inject, sensors=mission.sensor_names)
    if args.trace and args.trace.lower().endswith((".parquet", ".pq")):
        from gnc.optional import require

        require("pyarrow.parquet", "--trace FILE.parquet")  # before the flight, not after it
    backend = getattr(args, "backend", "numpy")
    if backend == "numba":
        from gnc.optional import require

        require("numba", "--backend numba")  # before the flight
    config = ExecutiveConfig(driver=DriverConfig(backend=backend), max_time=args.max_time)
    flown = None
    if getattr(args, "scenario", None):
        from gnc.diagnostics import Diagnostic, GncError, render_all
        from gnc.runtime.scenario import fly_scenario, load_scenario

        if injections:
            raise GncError(Diagnostic("RT020", "--scenario gives the injections; it cannot be combined with --inject"))
        scenario, warnings = load_scenario(args.scenario, args.file)
        if warnings:
            print(render_all(warnings, program.sources), file=sys.stderr)
        flown = fly_scenario(mission, scenario, seed=args.seed, max_time=args.max_time, backend=backend)
        result = flown.result
    else:
        result = mission.fly(injections, seed=args.seed, config=config)
    if result.warnings:
        from gnc.diagnostics import render_all

        print(render_all(list(result.warnings), program.sources), file=sys.stderr)
    if args.trace:
        result.trace.write(args.trace)
    if args.plot:
        from gnc.runtime.plots import plot_consistency, plot_health, plot_position
        from gnc.runtime.report import plot_run

        what = result.site if result.outcome == "completed" else f"{result.outcome} ({result.safed_by or '-'})"
        title = f"{Path(args.file).name}: {result.outcome}" + (f", reached {what}" if result.site and
                                                               result.outcome == "completed" else "")
        plot_position(result, mission.world, f"{args.plot}_position.png", title=title)
        plot_health(result, f"{args.plot}_health.png", title=f"Health variables ({what})")
        plot_consistency(result.trace, f"{args.plot}_consistency.png", title=f"Filter consistency ({what})")
        plot_run(result, mission.world, f"{args.plot}_run.png", title=title)
    if args.format == "json":
        data = result.summary()
        data["file"] = args.file
        if args.trace:
            data["trace"] = args.trace
        if args.plot:
            data["plots"] = [f"{args.plot}_position.png", f"{args.plot}_health.png", f"{args.plot}_consistency.png",
                             f"{args.plot}_run.png"]
        if flown is not None:
            data["scenario"] = flown.to_json()
        print(json.dumps(data, indent=2))
    else:
        sys.stdout.write(result_text(result) + "\n")
        if flown is not None:
            sys.stdout.write(flown.text() + "\n")
    if flown is not None and flown.reached:
        return exit_codes.UNSAFE
    return exit_codes.INCONCLUSIVE if result.outcome == TIMEOUT else exit_codes.OK
