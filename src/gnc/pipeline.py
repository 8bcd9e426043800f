"""The front end as one call: read and parse (:mod:`gnc.parser.loader`), resolve
(:mod:`gnc.analysis.resolve`), schedule (:mod:`gnc.analysis.schedule`), check the restrictions of
Section IV (:mod:`gnc.analysis.restrictions`); the answer is a :class:`~gnc.analysis.report.StaticReport`.

Each pass reads the previous result.  Errors of a pass stop the pipeline with :class:`GncError`
(all of that pass's errors at once); warnings are kept on the report.
"""

from __future__ import annotations

from pathlib import Path

from gnc.analysis.report import StaticReport
from gnc.analysis.resolve import resolve
from gnc.analysis.restrictions import check_restrictions
from gnc.analysis.schedule import build_schedule
from gnc.diagnostics import Diagnostic, GncError, Note
from gnc.parser.loader import LoadedProgram, load_file, load_text


#: Goal trees deeper than this (root = depth 1) are refused (GN008): every later pass (schedule,
#: lowering, the executive, each backend) walks goal trees recursively.
MAX_GOAL_DEPTH = 1000


def check_goal_depth(network, program_sources=None) -> None:
    """Refuse a goal tree deeper than :data:`MAX_GOAL_DEPTH` with a diagnostic (iterative walk)."""
    goals = network.goals
    depth: dict[str, int] = {}
    for root in network.roots:
        stack = [(root, 1)]
        while stack:
            name, d = stack.pop()
            if name not in goals or depth.get(name, 0) >= d:
                continue
            depth[name] = d
            if d > MAX_GOAL_DEPTH:
                goal = goals[name]
                raise GncError(Diagnostic(
                    "GN008", f"goal '{name}' is nested {d} goals deep, deeper than gnc's limit of {MAX_GOAL_DEPTH}",
                    goal.span, notes=(Note(f"the chain of elaborations starts at the root goal '{root}'",
                                           goals[root].span),),
                    help="flatten the goal tree (a sequence 'A then B then C' is one level deep)"), program_sources)
            stack.extend((child, d + 1) for child in goals[name].children())


def analyse(program: LoadedProgram) -> StaticReport:
    network = resolve(program)
    check_goal_depth(network, program.sources)
    schedule = build_schedule(network)
    report = StaticReport(program, network, schedule, list(schedule.diagnostics))
    if report.valid:
        report.diagnostics += check_restrictions(network, schedule)
    if not report.valid:
        raise GncError(report.diagnostics, program.sources)
    return report


def analyse_file(path: str | Path) -> StaticReport:
    return analyse(load_file(path))


def analyse_text(text: str, file: str = "<input>") -> StaticReport:
    return analyse(load_text(text, file))
