"""``gnc check FILE.hy``: read a HyTech model, decide its safety question, print the answer.

``check_hytech(args)`` takes the argparse namespace of ``gnc check`` (``file``, ``format``
``text``/``json``, ``engine`` ``auto``/``paths``/``fixpoint``/``both``, ``max_states``, ``timeout``,
``static``) and returns the exit status: 0 safe, 1 unsafe, 3 inconclusive, 2 invalid input or
usage, 70 when the two engines of ``--engine both`` disagree.  The engine is chosen by
:mod:`.policy` (the same for goal networks); :func:`render_text` prints an answer.
"""

from __future__ import annotations

import json
import sys
import time

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError, SourceMap, render_all

STATUS = {"safe": exit_codes.OK, "unsafe": exit_codes.UNSAFE, "inconclusive": exit_codes.INCONCLUSIVE,
          "engines-disagree": exit_codes.INTERNAL}


def check_hytech(args, budget=None) -> int:
    """``gnc check FILE.hy`` (the budget, validated and started, comes from :mod:`gnc.commands.check`)."""
    from gnc.backends.reach import policy
    from gnc.parser.hytech import read_hytech_file
    from gnc.parser.loader import source_name

    budget = budget or policy.budget_from_args(args)
    fmt = getattr(args, "format", "text")
    system = read_hytech_file(args.file)
    if getattr(args, "static", False):
        return _static(system, args.file, fmt)
    result = policy.decide(system, getattr(args, "engine", "auto") or "auto", budget)
    return report(system, result, args.file, fmt, budget)


def _static(system, file: str, fmt: str) -> int:
    """``--static`` on a HyTech model: read and validate it (no reachability)."""
    from gnc.backends.reach import policy
    from gnc.diagnostics import display_path

    problems = policy.initial_problems(system)
    if problems:
        raise GncError(problems)
    warnings = [d for d in system.validate() if d.severity != "error"] + policy.question_warnings(system)
    if fmt == "json":
        from gnc.commands.check import envelope

        data = envelope(file, "hytech", "static", True, warnings)
        data["automata"] = {a.name: list(a.location_names) for a in system.automata}
        data["parameters"] = list(system.parameters)
        print(json.dumps(data, indent=2))
    else:
        n = sum(len(a.locations) for a in system.automata)
        from gnc.parser.loader import source_name

        print(f"{display_path(source_name(file))}: valid HyTech model — {len(system.automata)} automata, {n} locations, "
              f"{len(system.variables)} variables ({len(system.parameters)} parameters), "
              f"{len(system.unsafe.disjuncts)} unsafe regions")
        if warnings:
            print(render_all(warnings, SourceMap()), file=sys.stderr)
    return exit_codes.OK


def report(system, result, file: str, fmt: str, budget, sources=None) -> int:
    """Print the answer for a HyTech model and return its exit status."""
    if fmt == "json":
        from gnc.commands.check import envelope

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


def status(result) -> int:
    if result.verdict == "engines-disagree":
        print(f"gnc: internal error: {result.reason}: this is a bug in gnc; please report it with the "
              "input file", file=sys.stderr)
    return STATUS[result.verdict]


def run_engines(system, limits, engine: str):
    """The policy's answer for ``system`` under ``paths.Limits`` (for callers outside the CLI)."""
    from gnc.backends.reach import policy

    return policy.decide(system, engine, policy.Budget(limits.max_states, limits.timeout))


def render_text(system, result, file: str) -> str:
    from gnc.diagnostics import display_path
    from gnc.ir.automaton import format_number

    lines = []
    name = display_path(file)
    s = result.stats
    if result.verdict == "safe":
        lines.append(f"{name}: safe: no unsafe state is reachable"
                     + (" for any parameter values admitted by the initial region" if system.parameters else ""))
    elif result.verdict == "unsafe":
        if result.counterexample is not None:
            from gnc.backends.reach.vacuity import describe_disjunct

            d = system.unsafe.disjuncts[result.counterexample.unsafe_disjunct]
            lines.append(f"{name}: unsafe: this run reaches the unsafe region {describe_disjunct(d)}")
        else:
            lines.append(f"{name}: unsafe")
    elif result.verdict == "engines-disagree":
        lines.append(f"{name}: NO ANSWER: {result.reason} (a bug in gnc: neither verdict can be trusted)")
    else:
        lines.append(f"{name}: inconclusive: {result.reason or 'a bound stopped the search'}")
    if result.counterexample is not None:
        cex = result.counterexample
        if cex.parameters:
            lines.append("  parameters: " + ", ".join(f"{n} = {format_number(v)}" for n, v in cex.parameters))
        for k, step in enumerate(cex.steps, 1):
            locs = ", ".join(f"{a}={l}" for a, l in step.locations)
            lines.append(f"  {k}. ({locs}) for {format_number(step.dwell)}")
            lines.append("     entry: " + ", ".join(f"{n}={format_number(v)}" for n, v in step.entry))
            lines.append("     exit:  " + ", ".join(f"{n}={format_number(v)}" for n, v in step.exit))
            if step.jump is not None:
                lab = step.jump.label or "(no label)"
                lines.append(f"     jump {lab} by {', '.join(step.jump.automata)}")
    if result.verdict in ("safe", "unsafe") and system.parameters:
        lines.append("  unsafe parameters: " + parameter_text(result))
    if result.engines:
        for run in result.engines:
            lines.append(f"  {run.engine} engine: {run.verdict}" + (f" ({run.reason})" if run.reason else "")
                         + f"; {_figures(run.stats)}")
        if result.agree:
            lines.append("  the engines agree")
        elif result.agree is False:
            lines.append("  the engines DISAGREE")
        else:
            answered = [r.engine for r in result.engines if r.verdict != "inconclusive"]
            lines.append(f"  only the {answered[0]} engine answered (the other stopped on a bound)" if answered
                         else "  neither engine answered")
    else:
        lines.append(f"  {_figures(s)} ({s.engine} engine)")
    return "\n".join(lines)


def _figures(s) -> str:
    work = f"{s.iterations} exact LPs" if s.engine == "paths" else f"{s.iterations} iterations"
    return (f"{s.symbolic_states} symbolic states, {s.locations_reached} of {s.locations_total} location "
            f"tuples reached, {work}, {s.seconds:.3f} s"
            + (f", answered by the {dict(s.extra)['phase']} phase" if "phase" in dict(s.extra) else ""))


def parameter_text(result) -> str:
    """The unsafe parameter region as one line; never "none" beside an unsafe verdict."""
    from gnc.ir.automaton import format_constraint

    region = result.unsafe_parameters
    if result.verdict == "safe":
        return "none"
    if not region:
        return ("not determined (a bound stopped the search before the region was computed; "
                "the counterexample's parameters are unsafe)")
    conj = [" & ".join(format_constraint(c) for c in cj) or "True" for cj in region]
    return " | ".join(conj) + ("" if result.unsafe_parameters_complete
                               else "  (incomplete: a bound stopped the search; more valuations may be unsafe)")
