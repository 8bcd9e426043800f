"""What ``gnc check`` prints: the keys of every JSON answer (``docs/check-output.schema.json``),
the text of a verdict with its counterexample and parameter region, and the exit status of an answer.

Both kinds of input use it: a HyTech model (:mod:`gnc.commands.check_hy`) and a goal network
(:mod:`gnc.commands.check_gn`), which prints its static summary and lowering notes around it.
"""

from __future__ import annotations

import sys

from gnc import exit_codes

SCHEMA_VERSION = 1
STATUS = {"safe": exit_codes.OK, "unsafe": exit_codes.UNSAFE, "inconclusive": exit_codes.INCONCLUSIVE,
          "engines-disagree": exit_codes.INTERNAL}


def envelope(file: str, kind: str, mode: str, valid: bool, diagnostics) -> dict:
    """The keys every ``gnc check --format json`` object has (schema version :data:`SCHEMA_VERSION`)."""
    data = {"schema_version": SCHEMA_VERSION, "file": file, "kind": kind, "mode": mode, "valid": valid,
            "verdict": None, "diagnostics": [d.to_json() for d in diagnostics]}
    if kind == "goal-network":
        data.update({"time_points": [], "groups": [], "state_variables": {}})
    return data


def status(result) -> int:
    if result.verdict == "engines-disagree":
        print(f"gnc: internal error: {result.reason}: this is a bug in gnc; please report it with the "
              "input file", file=sys.stderr)
    return STATUS[result.verdict]


def render_text(system, result, file: str) -> str:
    from gnc.diagnostics import display_path
    from gnc.ir.linear import format_number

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
    why = result.reason or "a bound stopped the search"
    return " | ".join(conj) + ("" if result.unsafe_parameters_complete
                               else f"  (incomplete: {why}; more valuations may be unsafe)")
