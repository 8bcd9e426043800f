"""Safe names for the HyTech and PHAVer texts: keywords and case-only clashes are renamed.

A goal network may name a state variable, a level, a goal or a parameter anything the ``.gn``
grammar allows -- ``var``, ``loc``, ``wait``, ``goto``, ``automaton``, ``reachable``, two levels
``Fair`` and ``FAIR`` -- and those names end up as variables, automata, locations and labels of
the lowered automata.  :func:`safe_system` renames, before a writer prints anything:

* a name that is a keyword of HyTech or of PHAVer/PHAVerLite (:data:`RESERVED`; compared without
  regard to case, so ``End`` and ``TRUE`` are renamed too), or one of the names the writers
  generate themselves (``gnc_store``, ``gnc_tau3``, ...);
* a name equal, up to case, to a name kept earlier in the same namespace (the first keeps its
  spelling), since tools differ on whether identifiers are case-sensitive.

Namespaces: variables, automata, synchronisation labels, and the locations of each automaton.
A renamed ``name`` becomes ``name_`` (then ``name_2``, ``name_3``, ... until it is safe and
unique).  The same rules serve both writers, so a model has the same names in both texts; the
writers list the renamings in a comment at the top.  Renaming is consistent everywhere a name
occurs (constraints, resets, rates, regions, ``loc[...]`` atoms), so the model is the same up to
the names, and the text reads back with gnc's own HyTech reader.
"""

from __future__ import annotations

import re
from dataclasses import replace

from gnc.ir.automaton import Automaton, Constraint, LinExpr, Region, System, Transition

#: Every word of gnc's HyTech grammar (``parser/hytech.lark``; a test keeps the two in step) and
#: the rest of HyTech's reserved words (variable kinds, analysis operators).
HYTECH_KEYWORDS = frozenset({
    "all", "automaton", "backward", "do", "else", "empty", "end", "endhide", "endif", "endreach",
    "false", "forward", "from", "goto", "hide", "if", "in", "initially", "loc", "locations",
    "non_parameters", "omit", "print", "prints", "reach", "sync", "synclabs", "then", "to", "trace",
    "true", "using", "var", "variables", "wait", "when", "while",
    # HyTech's variable kinds and analysis language beyond the subset gnc reads
    "analog", "clock", "discrete", "integrator", "parameter", "stopwatch", "region", "asap", "urgent",
    "and", "or", "not", "post", "pre", "hull", "convexhull", "diff", "weakdiff", "iterate", "endwhile",
    "for", "endfor", "input", "output", "define", "min", "max", "basic", "attractor", "fixpoint",
})

#: The reserved words of PHAVer and PHAVerLite's input language (automaton syntax, commands on
#: automata and on state sets, parameters), plus the context-dependent ``do goto sync wait``.
PHAVER_KEYWORDS = frozenset(w.lower() for w in {
    "ASAP", "automaton", "end", "initially", "contr_var", "state_var", "input_var", "loc",
    "parameter", "synclabs", "when", "while", "true", "false", "and", "do", "goto", "sync", "wait",
    "clear", "echo", "print_env", "process_file", "quit", "reset_env", "who", "add_label",
    "get_invariants", "initial_states", "invariant_assign", "is_reachable", "is_reachable_fb",
    "print_graph", "reachable", "reachable_forward_iter", "refine_locs", "refine_loc_deriv", "reverse",
    "save_fp_invars", "save_fp_surface_inv", "set_refine_constraints", "set_partition_constraints",
    "unlock_locs", "unlock_surface_locs", "contains", "difference_assign", "get_parameters",
    "intersection_assign", "is_empty", "is_intersecting", "loc_intersection", "loc_union",
    "merge_splitted", "project_to", "remove", "rename", "save_con_fp", "save_gen_fp", "print",
    "POLY_KIND", "MAINTAIN_BOXED_CCVS", "MINIMIZE_FILTER_THRESHOLD", "MEMORY_MODE", "TIME_POST_ITER",
    "PARSER_FIX_DPOST", "REACH_CHEAP_CONTAINS", "REACH_CHEAP_CONTAINS_USE_BBOX", "REACH_USE_BBOX",
    "REACH_USE_CONSTRAINT_HULL", "REACH_USE_CONVEX_HULL", "REACH_USE_TIME_ELAPSE", "REACH_STOP_AT_FORB",
    "REACH_MAX_ITER", "REACH_USE_BBOX_ITER", "REACH_STOP_USE_CONVEX_HULL_ITER",
    "REACH_STOP_USE_CONVEX_HULL_SETTLE", "SEARCH_METHOD", "SEARCH_METHOD_TOPSORT_TOKENS",
    "LIMIT_CONSTRAINTS_METHOD", "REACH_CONSTRAINT_TRIGGER", "REACH_CONSTRAINT_LIMIT", "TP_CONSTRAINT_LIMIT",
    "REACH_BITSIZE_TRIGGER", "CONSTRAINT_BITSIZE", "REFINE_DERIVATIVE_METHOD", "REFINE_CHECK_TIME_RELEVANCE",
    "PARTITION_CHECK_TIME_RELEVANCE", "REFINE_CHECK_TIME_RELEVANCE_DURING",
    "PARTITION_CHECK_TIME_RELEVANCE_DURING", "REFINE_CHECK_TIME_RELEVANCE_FINAL",
    "PARTITION_CHECK_TIME_RELEVANCE_FINAL", "REFINE_PRIORITIZE_REACH_SPLIT",
    "PARTITION_PRIORITIZE_REACH_SPLIT", "REFINE_PRIORITIZE_ANGLE", "PARTITION_PRIORITIZE_ANGLE",
    "REFINE_SMALLEST_FIRST", "PARTITION_SMALLEST_FIRST", "REFINE_DERIV_MINANGLE", "PARTITION_DERIV_MINANGLE",
    "REFINE_PARTITION_INSIDE", "REACH_FB_REFINE_METHOD", "REFINE_MAX_CHECKS", "VERBOSE_LEVEL",
    "REACH_REPORT_INTERVAL", "SNAPSHOT_INTERVAL",
})

#: Names the writers generate (the PHAVer store automaton and its location, fresh labels, the
#: composed system and its sets).  ``gnc_tau<N>`` labels are reserved by pattern.
GENERATED = frozenset({"gnc_store", "gnc_none", "gnc_sys", "gnc_reach", "gnc_bad", "gnc_res"})
_GENERATED_PATTERN = re.compile(r"gnc_tau[0-9]+\Z", re.IGNORECASE)
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

RESERVED = HYTECH_KEYWORDS | PHAVER_KEYWORDS | GENERATED


def is_reserved(name: str) -> bool:
    return name.lower() in RESERVED or bool(_GENERATED_PATTERN.match(name))


def _namespace(names) -> dict[str, str]:
    """Old -> new for one namespace: keep safe first spellings, rename the rest."""
    kept: dict[str, str] = {}
    taken: set[str] = set()  # lower-case spellings in use
    pending: list[str] = []
    for name in dict.fromkeys(names):
        if _IDENT.match(name) and not is_reserved(name) and name.lower() not in taken:
            kept[name] = name
            taken.add(name.lower())
        else:
            pending.append(name)
    for name in pending:
        base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "x"
        if not re.match(r"[A-Za-z_]", base):
            base = "n_" + base
        candidate, k = base + "_", 1
        while is_reserved(candidate) or candidate.lower() in taken:
            k += 1
            candidate = f"{base}_{k}"
        kept[name] = candidate
        taken.add(candidate.lower())
    return kept


class Renaming:
    """The renaming :func:`safe_system` applied: one mapping per namespace (identity omitted)."""

    def __init__(self, variables, automata, labels, locations) -> None:
        self.variables: dict[str, str] = variables
        self.automata: dict[str, str] = automata
        self.labels: dict[str, str] = labels
        self.locations: dict[str, dict[str, str]] = locations  # automaton (old name) -> old -> new

    def changes(self) -> list[str]:
        """``what old -> new`` lines, for a comment in the emitted text."""
        out = [f"variable {o} -> {n}" for o, n in self.variables.items() if o != n]
        out += [f"automaton {o} -> {n}" for o, n in self.automata.items() if o != n]
        out += [f"label {o} -> {n}" for o, n in self.labels.items() if o != n]
        for a, table in self.locations.items():
            out += [f"location {a}.{o} -> {n}" for o, n in table.items() if o != n]
        return out

    def __bool__(self) -> bool:
        return bool(self.changes())


def safe_system(system: System) -> tuple[System, Renaming]:
    """``system`` with every name made safe for HyTech and PHAVer (see the module docstring)."""
    variables = _namespace(v.name for v in system.variables)
    automata = _namespace(a.name for a in system.automata)
    labels = _namespace(l for a in system.automata for l in
                        list(a.synclabs) + [t.label for loc in a.locations for t in loc.transitions if t.label])
    locations = {a.name: _namespace([loc.name for loc in a.locations] +
                                    [t.target for loc in a.locations for t in loc.transitions] +
                                    ([a.initial_location] if a.initial_location else []))
                 for a in system.automata}
    renaming = Renaming(variables, automata, labels, locations)
    if not renaming:
        return system, renaming

    def var(name: str) -> str:
        return variables.get(name, name)

    def expr(e: LinExpr) -> LinExpr:
        return replace(e, coeffs=tuple(sorted(((var(n), c) for n, c in e.coeffs))))

    def cons(cs) -> tuple[Constraint, ...]:
        return tuple(replace(c, expr=expr(c.expr)) for c in cs)

    def automaton(a: Automaton) -> Automaton:
        locs = locations[a.name]

        def transition(t: Transition) -> Transition:
            return replace(t, target=locs.get(t.target, t.target), guard=cons(t.guard),
                           label=labels.get(t.label, t.label) if t.label else t.label,
                           resets=tuple(replace(r, var=var(r.var), expr=expr(r.expr)) for r in t.resets))

        return replace(a, name=automata[a.name], synclabs=tuple(labels.get(l, l) for l in a.synclabs),
                       locations=tuple(replace(loc, name=locs[loc.name], invariant=cons(loc.invariant),
                                               rates=cons(loc.rates),
                                               transitions=tuple(transition(t) for t in loc.transitions))
                                       for loc in a.locations),
                       initial_location=locs.get(a.initial_location, a.initial_location)
                       if a.initial_location else a.initial_location,
                       initial_constraints=cons(a.initial_constraints))

    def region(r: Region) -> Region:
        return replace(r, disjuncts=tuple(
            replace(d, locations=tuple((automata.get(a, a), locations.get(a, {}).get(l, l)) for a, l in d.locations),
                    constraints=cons(d.constraints))
            for d in r.disjuncts))

    renamed = replace(system, variables=tuple(replace(v, name=var(v.name)) for v in system.variables),
                      automata=tuple(automaton(a) for a in system.automata),
                      initial=region(system.initial), unsafe=region(system.unsafe))
    return renamed, renaming


__all__ = ["HYTECH_KEYWORDS", "PHAVER_KEYWORDS", "RESERVED", "Renaming", "is_reserved", "safe_system"]
