"""``gnc check FILE.gn``: the static checks of Section IV, then the reachability verdict.

``--static`` stops after the checks: a summary for people, or with ``--format json`` the object
of ``docs/check-output.schema.json`` (``valid``, ``time_points``, ``groups``, ``state_variables``,
``diagnostics``).  Otherwise the network is lowered to hybrid automata
(:mod:`gnc.lowering.automata`) and checked by the engine policy (:mod:`gnc.backends.reach.policy`):
exit 0 safe, 1 unsafe (with a counterexample and the derived unsafe region it reaches), 3
inconclusive; the JSON adds the checker's answer (``verdict``, ``counterexample``,
``unsafe_parameters``, ``warnings``, ``stats``, ...) and ``lowering``.
"""

from __future__ import annotations

import json
import sys
import time

from gnc import exit_codes
from gnc.diagnostics import render_all
from gnc.ir import goalnet as ir
from gnc.analysis.report import StaticReport
from gnc.parser.loader import load_file
from gnc.pipeline import analyse


def check_goalnet(args, budget=None) -> int:
    """``gnc check FILE.gn`` (the budget, validated and started, comes from :mod:`gnc.commands.check`)."""
    from gnc.backends.reach import policy

    budget = budget or policy.budget_from_args(args)
    program = load_file(args.file)
    report = analyse(program)
    warnings = [d for d in report.diagnostics if d.severity != "error"]
    if args.static:
        if args.format == "json":
            print(json.dumps(static_json(report, args.file), indent=2))
        else:
            if warnings:
                print(render_all(warnings, program.sources), file=sys.stderr)
            sys.stdout.write(static_text(report))
        return exit_codes.OK
    return verify(report, args, program.sources, budget)


def verify(report: StaticReport, args, sources, budget) -> int:
    """Lower to hybrid automata and decide the safety question (the paper's Section V.B)."""
    from gnc.backends.reach import policy
    from gnc.backends.reach.guards import guard_goal_network
    from gnc.commands.check_output import render_text, status
    from gnc.lowering.automata import lower

    lowered = lower(report)
    # a time-lock makes a safe verdict inconclusive, no goals make it a warning: never a vacuous safe
    result = guard_goal_network(policy.decide(lowered.system, args.engine or "auto", budget),
                                len(report.network.goals))
    result = _flight_envelope_guard(report, result)
    if getattr(args, "scenario", None):
        from gnc.runtime.scenario import check_hook

        check_hook(args.scenario, report, result, lowered)
    if args.format == "json":
        data = static_json(report, args.file, mode="verify")
        data.update(result.to_json())
        data["lowering"] = {"locations": list(lowered.locations), "notes": lowered.notes,
                            "unsafe_regions": lowered.unsafe_reasons}
        data["stats"]["command_seconds"] = round(time.monotonic() - budget.start, 6)
        print(json.dumps(data, indent=2))
    else:
        sys.stdout.write(static_text(report))
        print(f"hybrid automata: {', '.join(a.name for a in lowered.system.automata)} "
              f"({sum(len(a.locations) for a in lowered.system.automata)} locations, "
              f"{len(lowered.system.unsafe.disjuncts)} unsafe regions)")
        for note in lowered.notes:
            print(f"note: {note}")
        print(render_text(lowered.system, result, report.network.file))
        if result.counterexample is not None and 0 <= result.counterexample.unsafe_disjunct < len(lowered.unsafe_reasons):
            print(f"  region {result.counterexample.unsafe_disjunct + 1}: "
                  f"{lowered.unsafe_reasons[result.counterexample.unsafe_disjunct]}")
        if result.warnings:
            print(render_all(result.warnings, sources), file=sys.stderr)
    return status(result)


def _goal_label(report: StaticReport, name: str) -> str:
    ctx = report.schedule.contexts.get(name, ())
    if not ctx:
        return name
    return name + " [" + ", ".join(f"{c.goal} tactic {c.tactic}" for c in ctx) + "]"


def static_json(report: StaticReport, file: str | None = None, mode: str = "static") -> dict:
    """The ``check --format json`` object of a valid goal network (``docs/check-output.schema.json``)."""
    from gnc.commands.check_output import envelope

    sched = report.schedule
    data = envelope(file or report.network.file, "goal-network", mode, report.valid, [])
    data.update({
        "valid": report.valid,
        "time_points": [{"index": i, "points": [str(p) for p in cls]} for i, cls in enumerate(sched.classes)],
        "groups": [
            {"index": g.index, "from": g.start, "to": g.end, "goals": list(g.goals),
             "tactics": {n: [[c.goal, c.tactic] for c in sched.contexts[n]] for n in g.goals if sched.contexts[n]}}
            for g in sched.groups
        ],
        "state_variables": {n: v.category for n, v in report.network.states.items()},
        "diagnostics": [d.to_json() for d in report.diagnostics],
    })
    return data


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


def _flight_envelope_guard(report: StaticReport, result):
    """Say when the built-in rover cannot fly what was verified (RT044: a lower speed bound it
    cannot sustain, in a network whose clocks read leg times); the verdict is the model's."""
    from gnc.backends.reach.guards import with_warnings
    from gnc.runtime.envelope import reads_leg_times, speed_envelope_warnings

    net = report.network
    warnings = speed_envelope_warnings(net)
    pose = net.pose()
    if not warnings and pose is not None and reads_leg_times(net):
        warnings = _leg_warnings(report, pose)
    return with_warnings(result, warnings)


def _leg_warnings(report: StaticReport, pose: ir.StateVar):
    """RT044 per leg: the legs the flight would drive (every tactic choice), flown by the rover's
    nominal kinematics (``gnc.runtime.envelope.leg_envelope_warnings``)."""
    from gnc.lowering.elaboration import Semantics
    from gnc.runtime.envelope import initial_heading, leg_envelope_warnings

    if pose.controller is None or pose.controller.func != "waypoint" or pose.initial is None \
            or isinstance(pose.initial, str) or len(pose.initial) != 2:
        return []
    logic = Semantics(report)
    if logic.refusals():
        return []
    start = (float(pose.initial[0]), float(pose.initial[1]))
    legs = [(g, a, b) for (g, _), (a, b, _c) in logic.legs(pose.name, start).items()]
    heading0 = initial_heading(legs, start, lambda g: logic.sched.start(g) == 0)
    return leg_envelope_warnings(report.network, legs, start, heading0)

