"""``gnc check FILE.hy``: read a HyTech model, decide its safety question, print the answer.

``check_hytech(args)`` takes the argparse namespace of ``gnc check`` (``file``, ``format``
``text``/``json``, ``engine`` ``auto``/``paths``/``fixpoint``/``both``, ``max_states``, ``timeout``,
``static``) and returns the exit status: 0 safe, 1 unsafe, 3 inconclusive, 2 invalid input or
usage, 70 when the two engines of ``--engine both`` disagree.  The engine is chosen by
:mod:`gnc.backends.reach.policy` (the same for goal networks); :mod:`gnc.commands.check_output`
renders the answer.
"""

from __future__ import annotations

import json
import sys
import time

from gnc import exit_codes
from gnc.commands.check_output import envelope, render_text, status
from gnc.diagnostics import GncError, SourceMap, render_all


def check_hytech(args, budget=None) -> int:
    """``gnc check FILE.hy`` (the budget, validated and started, comes from :mod:`gnc.commands.check`)."""
    from gnc.backends.reach import policy
    from gnc.parser.hytech import read_hytech_file

    budget = budget or policy.budget_from_args(args)
    fmt = getattr(args, "format", "text")
    system = read_hytech_file(args.file)
    if getattr(args, "static", False):
        return _static(system, args.file, fmt)
    result = policy.decide(system, getattr(args, "engine", "auto") or "auto", budget)
    return report(system, result, args.file, fmt, budget)


def _static(system, file: str, fmt: str) -> int:
    """``--static`` on a HyTech model: read and validate it (no reachability)."""
    from gnc.backends.reach.guards import initial_problems, question_warnings
    from gnc.diagnostics import display_path
    from gnc.parser.loader import source_name

    problems = initial_problems(system)
    if problems:
        raise GncError(problems)
    warnings = [d for d in system.validate() if d.severity != "error"] + question_warnings(system)
    if fmt == "json":
        data = envelope(file, "hytech", "static", True, warnings)
        data["automata"] = {a.name: list(a.location_names) for a in system.automata}
        data["parameters"] = list(system.parameters)
        print(json.dumps(data, indent=2))
    else:
        n = sum(len(a.locations) for a in system.automata)
        print(f"{display_path(source_name(file))}: valid HyTech model — {len(system.automata)} automata, {n} locations, "
              f"{len(system.variables)} variables ({len(system.parameters)} parameters), "
              f"{len(system.unsafe.disjuncts)} unsafe regions")
        if warnings:
            print(render_all(warnings, SourceMap()), file=sys.stderr)
    return exit_codes.OK


def report(system, result, file: str, fmt: str, budget, sources=None) -> int:
    """Print the answer for a HyTech model and return its exit status."""
    if fmt == "json":
        data = envelope(file, "hytech", "verify", True, [])
        data.update(result.to_json())
        data["stats"]["command_seconds"] = round(time.monotonic() - budget.start, 6)
        print(json.dumps(data, indent=2))
    else:
        from gnc.parser.loader import source_name

        print(render_text(system, result, source_name(file)))
        if result.warnings:
            print(render_all(result.warnings, sources or SourceMap()), file=sys.stderr)
    return status(result)
