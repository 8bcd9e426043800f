"""``--target phaver``: the lowered automata in PHAVer's language (PHAVer, PHAVerLite).

:func:`to_phaver` translates any hybrid-automaton IR system; :func:`convert` lowers a goal
network first.  The text ends with the reachability question gnc answers (``is the reachable
part of the unsafe region empty?``), so a PHAVer-family tool run on it cross-checks gnc check.

Translation (HyTech semantics into PHAVer's)
--------------------------------------------
PHAVer composes automata over *controlled* variables: an automaton that does not take part in a
jump keeps its controlled variables (``x' == x``), and a variable controlled by two automata would
get both automata's constraints.  So every variable gets one owner: the automaton that constrains
its rate, else the one that resets it, else a ``gnc_store`` automaton with one location (which also
owns parameters, discrete variables and clocks nobody resets).  Other automata read it as an
``input_var``.  A reset by a non-owner becomes a joint jump on a fresh label with a self-loop of the
owner that performs it (``k' == 1`` in Fischer's protocol).  Unlabelled transitions get fresh
labels of their own (PHAVer's interleaving).  Every jump lists its owner's variables explicitly
(``x' == x`` when not reset).  Clocks get ``x' == 1``, parameters and discrete variables
``x' == 0`` in every location.  Out of scope (reported, model skipped): rate constraints on a
variable outside its owner, multi-variable rate constraints across owners, and non-owner resets on
labelled transitions.
"""

from __future__ import annotations


from gnc.analysis.report import StaticReport
from gnc.backends.names import safe_system
from gnc.diagnostics import Diagnostic, GncError, printable
from gnc.ir.linear import format_number, gn_spelling

STORE = "gnc_store"


class Unsupported(Exception):
    """The model uses a feature the PHAVer translation does not cover."""


def _expr(expr, primed: bool = False) -> str:
    parts = []
    for name, c in expr.coeffs:
        nm = name + ("'" if primed else "")
        parts.append(f"{format_number(c)}*{nm}" if c != 1 else nm)
    if expr.const != 0 or not parts:
        parts.append(format_number(expr.const))
    return " + ".join(parts).replace("+ -", "- ")


def _constraint(c, primed: bool = False) -> str:
    return f"{_expr(c.expr, primed)} {gn_spelling(c.rel)} 0"


def _conj(cs, primed: bool = False) -> str:
    return " & ".join(_constraint(c, primed) for c in cs) if cs else "true"


def to_phaver(system) -> tuple[str, list[str]]:
    """PHAVer text for ``system`` (automata, composition, reach, the emptiness test) and the
    composition order of the automata.  Keywords and case-only clashes are renamed first
    (:func:`gnc.backends.names.safe_system`, the same names as the HyTech text)."""
    system, renaming = safe_system(system)
    kinds = {v.name: v.kind for v in system.variables}
    names = [v.name for v in system.variables]
    automata = list(system.automata)
    owner: dict[str, str] = {}
    for a in automata:
        for loc in a.locations:
            for c in loc.rates:
                vs = c.expr.variables
                for v in vs:
                    if kinds[v] in ("clock", "discrete", "parameter"):
                        continue
                    if owner.setdefault(v, a.name) != a.name:
                        raise Unsupported(f"the rate of {v} is constrained by two automata")
                if len({owner.get(v) for v in vs if kinds[v] not in ("clock", "discrete", "parameter")}) > 1:
                    raise Unsupported("a rate constraint over variables of two automata")
    writers: dict[str, list[str]] = {}
    for a in automata:
        for loc in a.locations:
            for t in loc.transitions:
                for r in t.resets:
                    writers.setdefault(r.var, [])
                    if a.name not in writers[r.var]:
                        writers[r.var].append(a.name)
    for v in names:
        if v not in owner:
            w = writers.get(v, [])
            owner[v] = w[0] if len(w) == 1 else STORE
    # fresh labels: one per unlabelled transition; joint "store" jumps for non-owner resets
    fresh = 0
    store_loops: list[tuple[str, str, list]] = []  # (label, owner, resets)
    plan: dict[int, tuple[str, list, list]] = {}  # id(t) -> (label, own resets, foreign resets)
    extra_labels: dict[str, set[str]] = {a.name: set() for a in automata}
    extra_labels[STORE] = set()
    for a in automata:
        for loc in a.locations:
            for t in loc.transitions:
                own = [r for r in t.resets if owner[r.var] == a.name]
                foreign = [r for r in t.resets if owner[r.var] != a.name]
                label = t.label
                if label is None:
                    fresh += 1
                    label = f"gnc_tau{fresh}"
                    extra_labels[a.name].add(label)
                elif foreign:
                    raise Unsupported(f"a labelled transition of {a.name} resets {foreign[0].var}, owned elsewhere")
                by_owner: dict[str, list] = {}
                for r in foreign:
                    by_owner.setdefault(owner[r.var], []).append(r)
                for o, rs in by_owner.items():
                    store_loops.append((label, o, rs))
                    extra_labels[o].add(label)
                plan[id(t)] = (label, own, foreign)

    def reads(a_name: str, cons_sources) -> set[str]:
        out = set()
        for cs in cons_sources:
            for c in cs:
                out.update(c.expr.variables if hasattr(c, "expr") else ())
        return out

    out: list[str] = ["// generated by gnc from the hybrid-automaton IR"]
    out += [f"// renamed: {change}" for change in renaming.changes()]
    out.append("")
    # The store automaton always exists: it also holds the initial constraints, which may mention
    # the variables of several automata (PHAVer wants them declared where they are used).
    order = [a.name for a in automata] + [STORE]
    init = system.initial.disjuncts
    if len(init) != 1:
        raise Unsupported("an initial region with several disjuncts")
    init_locs = dict(init[0].locations)
    for a in automata:
        if a.name not in init_locs:
            raise Unsupported(f"the initial region leaves the location of {a.name} open")

    def wait_of(a_name: str, rates) -> str:
        parts = []
        for v in names:
            if owner[v] != a_name:
                continue
            if kinds[v] == "clock":
                parts.append(f"{v}' == 1")
            elif kinds[v] in ("discrete", "parameter"):
                parts.append(f"{v}' == 0")
        for c in rates:
            if any(kinds[v] in ("clock", "discrete", "parameter") for v in c.expr.variables):
                continue
            parts.append(_constraint(c, primed=True))
        return " & ".join(parts) if parts else "true"

    def do_of(a_name: str, resets, extra_exprs=()) -> str:
        assigned = {r.var: r.expr for r in resets}
        parts = []
        for v in names:
            if owner[v] != a_name:
                continue
            parts.append(f"{v}' == {_expr(assigned[v])}" if v in assigned else f"{v}' == {v}")
        return " & ".join(parts) if parts else "true"

    def header(a_name: str, synclabs, used: set[str]) -> list[str]:
        contr = [v for v in names if owner[v] == a_name]
        inputs = sorted(v for v in used if owner.get(v) != a_name)
        lines = [f"automaton {a_name}"]
        if contr:
            lines.append(f"contr_var: {', '.join(contr)};")
        if inputs:
            lines.append(f"input_var: {', '.join(inputs)};")
        labels = list(synclabs) + sorted(extra_labels[a_name])
        # PHAVer's grammar wants at least one label; an unused one is harmless
        lines.append(f"synclabs: {', '.join(labels) if labels else 'gnc_none'};")
        return lines

    for a in automata:
        used: set[str] = set()
        body: list[str] = []
        for loc in a.locations:
            used.update(v for c in loc.invariant for v in c.expr.variables)
            body.append(f"loc {loc.name}: while {_conj(loc.invariant)} wait {{ {wait_of(a.name, loc.rates)} }};")
            for t in loc.transitions:
                label, own, _ = plan[id(t)]
                used.update(v for c in t.guard for v in c.expr.variables)
                used.update(v for r in own for v in r.expr.variables)
                body.append(f"  when {_conj(t.guard)} sync {label} do {{ {do_of(a.name, own)} }} goto {t.target};")
        body.append(f"initially: {init_locs[a.name]} & true;")
        body.append("end")
        out += header(a.name, a.synclabs, used) + body + [""]
    used = set(v for _, _, rs in store_loops for r in rs for v in r.expr.variables)
    used.update(v for c in init[0].constraints for v in c.expr.variables)
    body = [f"loc s0: while true wait {{ {wait_of(STORE, ())} }};"]
    for label, o, rs in store_loops:
        if o != STORE:
            raise Unsupported("a foreign reset of a variable owned by an automaton")
        body.append(f"  when true sync {label} do {{ {do_of(STORE, rs)} }} goto s0;")
    body.append(f"initially: s0 & {_conj(init[0].constraints)};")
    body.append("end")
    out += header(STORE, (), used) + body + [""]
    out.append(f"gnc_sys = {' & '.join(order)};")
    out.append("gnc_reach = gnc_sys.reachable;")
    pieces = []
    for d in system.unsafe.disjuncts:
        locs = dict(d.locations)
        pat = "~".join(locs.get(n, "$") if n != STORE else "$" for n in order)
        pieces.append(f"{pat} & {_conj(d.constraints)}")
    if not pieces:
        pieces = ["~".join("$" for _ in order) + " & false"]
    out.append(f"gnc_bad = gnc_sys.{{ {', '.join(pieces)} }};")
    out += ["gnc_res = gnc_reach;", "gnc_res.intersection_assign(gnc_bad);", 'echo "GNC-RESULT";',
            "gnc_res.is_empty;"]
    return "\n".join(out) + "\n", order



def convert(report: StaticReport) -> str:
    from gnc.lowering.automata import lower

    try:
        text, _ = to_phaver(lower(report).system)
    except Unsupported as exc:
        raise GncError(Diagnostic("GN310", f"the PHAVer target cannot express this model: {exc}",
                                  report.network.verify.span)) from None
    return f"// {printable(report.network.file)}: goal network lowered to linear hybrid automata by gnc\n" + text


def convert_system(system, file: str) -> str:
    """A HyTech model translated to PHAVer (``gnc compile model.hy --target phaver``)."""
    try:
        text, _ = to_phaver(system)
    except Unsupported as exc:
        raise GncError(Diagnostic("GN310", f"the PHAVer target cannot express this model: {exc}")) from None
    return f"// {printable(file)}: HyTech model translated to PHAVer by gnc\n" + text
