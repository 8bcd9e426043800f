"""``gnc check FILE.gn``: the static checks of Section IV, then the reachability verdict.

``--static`` stops after the checks: a summary for people, or with ``--format json``
``{"valid", "time_points", "groups", "state_variables", "diagnostics"}``.  Otherwise the network
is lowered to hybrid automata (:mod:`gnc.lowering.automata`) and checked: exit 0 safe, 1 unsafe
(with a counterexample and the derived unsafe region it reaches), 3 inconclusive; the JSON is the
checker's (``verdict``, ``counterexample``, ``unsafe_parameters``, ``warnings``, ``stats``) plus
``static`` and ``lowering``.
"""

from __future__ import annotations

import json
import sys

from gnc import exit_codes
from gnc.diagnostics import GncError, render_all
from gnc.ir import goalnet as ir
from gnc.lowering.restrictions import StaticReport
from gnc.parser.loader import load_file
from gnc.pipeline import analyse


def check_goalnet(args) -> int:
    program = load_file(args.file) if args.format == "text" else _load_json(args)
    if program is None:
        return exit_codes.INVALID
    try:
        report = analyse(program)
    except GncError as exc:
        if args.format == "json":
            print(json.dumps(_invalid_json(exc), indent=2))
            return exit_codes.INVALID
        raise
    warnings = [d for d in report.diagnostics if d.severity != "error"]
    if args.static:
        if args.format == "json":
            print(json.dumps(static_json(report), indent=2))
        else:
            if warnings:
                print(render_all(warnings, program.sources), file=sys.stderr)
            sys.stdout.write(static_text(report))
        return exit_codes.OK
    return verify(report, args, program.sources)


def verify(report: StaticReport, args, sources) -> int:
    """Lower to hybrid automata and decide the safety question (the paper's Section V.B)."""
    from gnc.backends.reach import fixpoint
    from gnc.backends.reach.command import STATUS, render_text, run_engines
    from gnc.backends.reach.paths import Limits
    from gnc.lowering.automata import lower

    lowered = lower(report)
    limits = Limits(max_states=args.max_states or 100_000, timeout=args.timeout)
    engine = args.engine or "auto"
    if engine == "auto" and fixpoint.available():
        # Lowered goal networks interleave every degradation with every goal: the polyhedral
        # fixpoint merges those orders where the path engine enumerates them (measured on
        # examples/multi_fault.gn: 15 s against > 5 min); on the others the two cost the same.
        engine = "fixpoint"
    result = run_engines(lowered.system, limits, engine)
    if args.format == "json":
        data = result.to_json()
        data["static"] = static_json(report)
        data["lowering"] = {"locations": list(lowered.locations), "notes": lowered.notes,
                            "unsafe_regions": lowered.unsafe_reasons}
        print(json.dumps(data, indent=2))
    else:
        sys.stdout.write(static_text(report))
        print(f"hybrid automata: {', '.join(a.name for a in lowered.system.automata)} "
              f"({sum(len(a.locations) for a in lowered.system.automata)} locations, "
              f"{len(lowered.system.unsafe.disjuncts)} unsafe regions)")
        for note in lowered.notes:
            print(f"note: {note}")
        print(render_text(lowered.system, result, report.network.file))
        if result.counterexample is not None:
            print(f"  region {result.counterexample.unsafe_disjunct + 1}: "
                  f"{lowered.unsafe_reasons[result.counterexample.unsafe_disjunct]}")
        if result.warnings:
            print(render_all(result.warnings, sources), file=sys.stderr)
    return STATUS[result.verdict]


def _load_json(args):
    try:
        return load_file(args.file)
    except GncError as exc:
        print(json.dumps(_invalid_json(exc), indent=2))
        return None


def _invalid_json(exc: GncError) -> dict:
    return {"valid": False, "time_points": [], "groups": [], "state_variables": {},
            "diagnostics": [d.to_json() for d in exc.diagnostics]}


def _goal_label(report: StaticReport, name: str) -> str:
    ctx = report.schedule.contexts.get(name, ())
    if not ctx:
        return name
    return name + " [" + ", ".join(f"{c.goal} tactic {c.tactic}" for c in ctx) + "]"


def static_json(report: StaticReport) -> dict:
    sched = report.schedule
    return {
        "valid": report.valid,
        "time_points": [{"index": i, "points": [str(p) for p in cls]} for i, cls in enumerate(sched.classes)],
        "groups": [
            {"index": g.index, "from": g.start, "to": g.end, "goals": list(g.goals),
             "tactics": {n: [[c.goal, c.tactic] for c in sched.contexts[n]] for n in g.goals if sched.contexts[n]}}
            for g in sched.groups
        ],
        "state_variables": {n: v.category for n, v in report.network.states.items()},
        "diagnostics": [d.to_json() for d in report.diagnostics],
    }


def static_text(report: StaticReport) -> str:
    net, sched = report.network, report.schedule
    lines = [f"{net.file}: valid goal network — {len(net.goals)} goals "
             f"({sum(g.is_implicit for g in net.goals.values())} implicit), "
             f"{len(sched.classes)} time points, {len(sched.groups)} groups"]
    lines.append("state variables:")
    width = max((len(n) for n in net.states), default=0)
    for name, var in net.states.items():
        lines.append(f"  {name:<{width}}  {var.category:<14}  {_domain_text(var.domain)}")
    lines.append("time points, in order:")
    for i, cls in enumerate(sched.classes):
        lines.append(f"  t{i}: " + " = ".join(str(p) for p in cls))
    lines.append("groups:")
    for g in sched.groups:
        lines.append(f"  {g.index}  t{g.start}..t{g.end}: " + ", ".join(_goal_label(report, n) for n in g.goals))
    for index, goals in sorted(sched.instants.items()):
        lines.append(f"  at t{index}: " + ", ".join(_goal_label(report, n) for n in goals))
    return "\n".join(lines) + "\n"


def _domain_text(d: ir.Domain) -> str:
    match d:
        case ir.LevelType(name=name, levels=levels):
            return f"{name} ({' < '.join(levels)})"
        case ir.VectorDomain(name=name, components=components):
            return (f"{name} = " if name else "") + f"vector({', '.join(components)})"
        case ir.RealDomain():
            return "real"
    raise TypeError(f"not a domain: {d!r}")
