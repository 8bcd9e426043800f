"""``gnc check FILE.hy``: read a HyTech model, decide its safety question, print the answer.

``check_hytech(args)`` takes the argparse namespace of ``gnc check`` (``file``, ``format``
``text``/``json``, ``engine`` ``auto``/``paths``/``fixpoint``/``both``, ``max_states``, ``timeout``)
and returns the exit status: 0 safe, 1 unsafe, 3 inconclusive, 2 invalid input or usage.
"""

from __future__ import annotations

import json
import sys
import time

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError, SourceMap, render_all

STATUS = {"safe": exit_codes.OK, "unsafe": exit_codes.UNSAFE, "inconclusive": exit_codes.INCONCLUSIVE}


def check_hytech(args) -> int:
    from gnc.backends.reach.paths import Limits
    from gnc.parser.hytech import read_hytech_file
    from gnc.parser.loader import source_name

    t0 = time.monotonic()
    if getattr(args, "max_states", 1) is not None and args.max_states < 1:
        raise GncError(Diagnostic("GN901", "--max-states must be at least 1"))
    if getattr(args, "timeout", None) is not None and args.timeout <= 0:
        raise GncError(Diagnostic("GN901", "--timeout must be positive"))
    system = read_hytech_file(args.file)
    limits = Limits(max_states=getattr(args, "max_states", 100_000) or 100_000, timeout=getattr(args, "timeout", None))
    engine = getattr(args, "engine", "auto") or "auto"
    result = run_engines(system, limits, engine)
    fmt = getattr(args, "format", "text")
    if fmt == "json":
        data = result.to_json()
        data["stats"]["command_seconds"] = round(time.monotonic() - t0, 6)
        print(json.dumps(data, indent=2))
    else:
        print(render_text(system, result, source_name(args.file)))
        if result.warnings:
            print(render_all(result.warnings, SourceMap()), file=sys.stderr)
    return STATUS[result.verdict]


def _fixpoint():
    from gnc.optional import require

    module = require("gnc.backends.reach.fixpoint", "the fixpoint engine")
    if not module.available():  # pplpy missing or broken: name it
        require("ppl", "the fixpoint engine")
    return module


def run_engines(system, limits, engine: str):
    """Run the chosen engine(s); ``both`` runs the two and refuses to answer if they disagree."""
    from gnc.backends.reach import paths

    if engine == "paths":
        return paths.check(system, limits)
    def fixpoint_check(module):
        return module.check(system, max_states=limits.max_states, timeout=limits.timeout)

    if engine == "fixpoint":
        return _with_path_warnings(system, fixpoint_check(_fixpoint()), limits)
    if engine == "both":
        from gnc.backends.reach.product import is_cyclic

        # on a cycle the path engine can only be inconclusive: do not let it use the whole budget
        path_limits = limits
        if is_cyclic(system):
            budget = 5.0 if limits.timeout is None else min(limits.timeout, 5.0)
            path_limits = paths.Limits(min(limits.max_states, 100), budget)
        first = paths.check(system, path_limits)
        second = fixpoint_check(_fixpoint())
        verdicts = {first.verdict, second.verdict} - {"inconclusive"}
        if len(verdicts) > 1:
            raise RuntimeError(f"the engines disagree: paths says {first.verdict}, fixpoint says {second.verdict}")
        return first if first.verdict != "inconclusive" else second
    # auto: the path engine decides acyclic products; cyclic ones go to the fixpoint engine first
    from gnc.backends.reach.product import is_cyclic

    if not is_cyclic(system):
        return paths.check(system, limits)
    result = fixpoint_check(_fixpoint())
    if result.verdict == "inconclusive":
        fallback = paths.check(system, limits)
        if fallback.verdict != "inconclusive":
            return fallback
    return _with_path_warnings(system, result, limits)


def _with_path_warnings(system, result, limits):
    """Vacuity warnings from a bounded path exploration, for an answer of the fixpoint engine."""
    from dataclasses import replace

    from gnc.backends.reach.paths import Limits, PathEngine
    from gnc.backends.reach.vacuity import vacuity_warnings

    # warnings only: a short look is enough (they are about what the exploration sees)
    small = Limits(max_states=min(limits.max_states, 60), timeout=0.5)
    engine = PathEngine(system, small)
    outcome = engine.explore(stop_at_first=False, watch_blocking=True)
    unreached = None
    if result.verdict == "safe":
        unreached = set(range(len(system.unsafe.disjuncts)))
    elif result.reached_unsafe and result.unsafe_parameters_complete:
        unreached = set(range(len(system.unsafe.disjuncts))) - set(result.reached_unsafe)
    warnings = vacuity_warnings(system, engine.product, outcome, small, unreached or set())
    extra = tuple(w for w in warnings if w not in result.warnings)
    return replace(result, warnings=result.warnings + extra)


def render_text(system, result, file: str) -> str:
    from gnc.diagnostics import display_path
    from gnc.ir.automaton import format_constraint, format_number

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
    if result.unsafe_parameters is not None:
        if not result.unsafe_parameters:
            lines.append("  unsafe parameters: none")
        else:
            conj = [" & ".join(format_constraint(c) for c in cj) or "True" for cj in result.unsafe_parameters]
            lines.append("  unsafe parameters: " + " | ".join(conj)
                         + ("" if result.unsafe_parameters_complete else "  (incomplete: a bound stopped the search or a projection)"))
    work = f"{s.iterations} exact LPs" if s.engine == "paths" else f"{s.iterations} iterations"
    lines.append(f"  {s.symbolic_states} symbolic states, {s.locations_reached} of {s.locations_total} location "
                 f"tuples reached, {work}, {s.seconds:.3f} s ({s.engine} engine)"
                 + (f", answered by the {dict(s.extra)['phase']} phase" if "phase" in dict(s.extra) else ""))
    return "\n".join(lines)
