"""The hybrid-automaton IR: linear hybrid automata with exact rational coefficients.

API note (stable; new names are added, existing ones are not renamed)
--------------------------------------------------------------------
Every element is a frozen, slotted dataclass carrying ``span: Span | None`` as its last field;
spans never take part in equality or hashing, so ``a == b`` compares meaning only.
Coefficients are :class:`fractions.Fraction`.

* :class:`~gnc.ir.linear.LinExpr` -- the linear expression of both IRs (:mod:`gnc.ir.linear`, with
  the relations and :func:`~gnc.ir.linear.format_number`).
* :class:`Constraint` -- ``expr REL 0`` with ``REL`` in ``< <= = >= >`` (HyTech's relations).
  :func:`constraint` builds ``lhs REL rhs`` from two expressions/numbers/variable names.
  ``Constraint.holds(values)`` checks it exactly.  In a location's ``rates`` a constraint's variables
  name derivatives (``x`` in a rate constraint means ``dx``); :func:`rate_interval` and
  :func:`rate_equals` build the usual ``dx in [a, b]`` / ``dx = c``.
* :class:`Variable` ``(name, kind)``, ``kind`` in :data:`VARIABLE_KINDS`.
* :class:`Reset` ``(var, expr)`` -- ``var' = expr`` (``expr`` over the pre-jump values).
* :class:`Transition` ``(target, guard, label, resets)``; ``label=None`` interleaves
  (optional ``target_span``/``label_span`` narrow the diagnostics).
* :class:`Location` ``(name, invariant, rates, transitions)``.
* :class:`Automaton` ``(name, synclabs, locations, initial_location, initial_constraints)`` with
  ``location(name)`` and ``location_names``.
* :class:`RegionDisjunct` ``(locations, constraints)`` -- ``locations`` is a tuple of
  ``(automaton, location)`` pairs; automata not named are unconstrained (any location).
* :class:`Region` ``(disjuncts)`` -- a finite union; ``Region(())`` is empty (``False``).
* :class:`System` ``(variables, automata, initial, unsafe)`` with ``variable(name)``,
  ``automaton(name)``, ``parameters``, ``names`` and :meth:`System.validate` (semantic checks that
  return diagnostics; the HyTech reader runs them, programmatic producers should too).

* :func:`format_constraint` prints ``s >= alpha`` style text that reads back to the same
  constraint (the HyTech writer, :mod:`gnc.backends.hytech_writer`, relies on it).

Semantics are in ``docs/semantics.md``; the checker is :func:`gnc.backends.reach.paths.check`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Iterable, Literal, Mapping, get_args

from gnc.diagnostics import Diagnostic, Span
from gnc.ir.linear import RELATIONS, LinExpr, Number, Rel, format_expr, format_number, span_field, to_expr

VariableKind = Literal["analog", "clock", "discrete", "parameter", "stopwatch", "integrator"]
VARIABLE_KINDS: tuple[str, ...] = get_args(VariableKind)


@dataclass(frozen=True, slots=True)
class Constraint:
    """``expr REL 0``: one linear (in)equality, strict for ``<`` and ``>``."""

    expr: LinExpr
    rel: Rel
    span: Span | None = span_field()

    def __post_init__(self) -> None:
        if self.rel not in RELATIONS:
            raise ValueError(f"unknown relation {self.rel!r}; expected one of {RELATIONS}")

    @property
    def strict(self) -> bool:
        return self.rel in ("<", ">")

    @property
    def variables(self) -> tuple[str, ...]:
        return self.expr.variables

    def holds(self, values: Mapping[str, Fraction]) -> bool:
        v = self.expr.evaluate(values)
        return {"<": v < 0, "<=": v <= 0, "=": v == 0, ">=": v >= 0, ">": v > 0}[self.rel]

    def margin(self, values: Mapping[str, Fraction]) -> Fraction:
        """Signed distance-like slack (positive inside; ``-|v|`` for equalities)."""
        v = self.expr.evaluate(values)
        if self.rel in ("<", "<="):
            return -v
        if self.rel in (">", ">="):
            return v
        return -abs(v)

    def negated(self) -> tuple["Constraint", ...]:
        """The complement as a union of constraints (two for an equality)."""
        if self.rel == "=":
            return (Constraint(self.expr, "<", self.span), Constraint(self.expr, ">", self.span))
        neg = {"<": ">=", "<=": ">", ">=": "<", ">": "<="}[self.rel]
        return (Constraint(self.expr, neg, self.span),)  # type: ignore[arg-type]

    def substitute(self, mapping: Mapping[str, LinExpr]) -> "Constraint":
        return Constraint(self.expr.substitute(mapping), self.rel, self.span)

    def __str__(self) -> str:
        return format_constraint(self)


def constraint(lhs: "LinExpr | Number | str", rel: Rel, rhs: "LinExpr | Number | str" = 0,
               span: Span | None = None) -> Constraint:
    """``lhs REL rhs`` as a :class:`Constraint` (``expr = lhs - rhs``).  Names are variables."""
    diff = to_expr(lhs) - to_expr(rhs)
    return Constraint(LinExpr(diff.coeffs, diff.const), rel, span)


def format_constraint(c: Constraint, prefix: str = "") -> str:
    """``s >= alpha``, ``x <= y - 2``, ``1 <= x``: readable and exactly reversible.

    Terms with positive coefficients go left, the others (negated) right with the constant, so
    reading the text back gives the same ``expr REL 0`` (the relation is never flipped).  With no
    positive term the constant goes left (``1 <= x``); a constraint without variables is ``c REL 0``.
    """
    if c.expr.is_constant():
        return f"{format_number(c.expr.const)} {c.rel} 0"
    pos = LinExpr(tuple((n, k) for n, k in c.expr.coeffs if k > 0))
    neg = LinExpr(tuple((n, -k) for n, k in c.expr.coeffs if k < 0))
    if pos.coeffs:
        rhs = LinExpr(neg.coeffs, -c.expr.const)
        return f"{format_expr(pos, prefix)} {c.rel} {format_expr(rhs, prefix)}"
    return f"{format_number(c.expr.const)} {c.rel} {format_expr(neg, prefix)}"


def rate_interval(var: str, lo: Number, hi: Number, span: Span | None = None) -> tuple[Constraint, Constraint]:
    """``dvar in [lo, hi]`` as two rate constraints."""
    return (constraint(var, ">=", lo, span), constraint(var, "<=", hi, span))


def rate_equals(var: str, value: Number, span: Span | None = None) -> Constraint:
    """``dvar = value`` as a rate constraint."""
    return constraint(var, "=", value, span)


@dataclass(frozen=True, slots=True)
class Variable:
    name: str
    kind: VariableKind = "analog"
    span: Span | None = span_field()

    def __post_init__(self) -> None:
        if self.kind not in VARIABLE_KINDS:
            raise ValueError(f"unknown variable kind {self.kind!r}; expected one of {VARIABLE_KINDS}")


@dataclass(frozen=True, slots=True)
class Reset:
    """``var' = expr`` on a jump; ``expr`` reads the values just before the jump."""

    var: str
    expr: LinExpr
    span: Span | None = span_field()


@dataclass(frozen=True, slots=True)
class Transition:
    """A jump of one automaton from the location that holds it to ``target``."""

    target: str
    guard: tuple[Constraint, ...] = ()
    label: str | None = None
    resets: tuple[Reset, ...] = ()
    span: Span | None = span_field()
    #: narrower spans of the target name and of the label (for diagnostics); optional
    target_span: Span | None = span_field()
    label_span: Span | None = span_field()


@dataclass(frozen=True, slots=True)
class Location:
    """A location: a convex invariant, rate constraints (over derivatives) and outgoing jumps."""

    name: str
    invariant: tuple[Constraint, ...] = ()
    rates: tuple[Constraint, ...] = ()
    transitions: tuple[Transition, ...] = ()
    span: Span | None = span_field()

    @property
    def offered_labels(self) -> frozenset[str]:
        return frozenset(t.label for t in self.transitions if t.label is not None)


@dataclass(frozen=True, slots=True)
class Automaton:
    name: str
    synclabs: tuple[str, ...] = ()
    locations: tuple[Location, ...] = ()
    initial_location: str | None = None
    initial_constraints: tuple[Constraint, ...] = ()
    span: Span | None = span_field()

    @property
    def location_names(self) -> tuple[str, ...]:
        return tuple(loc.name for loc in self.locations)

    def location(self, name: str) -> Location:
        for loc in self.locations:
            if loc.name == name:
                return loc
        raise KeyError(f"automaton {self.name!r} has no location {name!r}")


@dataclass(frozen=True, slots=True)
class RegionDisjunct:
    """A location constraint (a partial tuple) with a conjunction of linear constraints."""

    locations: tuple[tuple[str, str], ...] = ()
    constraints: tuple[Constraint, ...] = ()
    span: Span | None = span_field()


@dataclass(frozen=True, slots=True)
class Region:
    """A finite union of :class:`RegionDisjunct`; no disjunct means the empty region."""

    disjuncts: tuple[RegionDisjunct, ...] = ()
    span: Span | None = span_field()

    @staticmethod
    def true() -> "Region":
        return Region((RegionDisjunct(),))

    @staticmethod
    def false() -> "Region":
        return Region(())


@dataclass(frozen=True, slots=True)
class System:
    """Variables, automata composed in parallel, the initial region and the unsafe region."""

    variables: tuple[Variable, ...]
    automata: tuple[Automaton, ...]
    initial: Region
    unsafe: Region
    span: Span | None = span_field()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables if v.kind == "parameter")

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"no variable {name!r}")

    def automaton(self, name: str) -> Automaton:
        for a in self.automata:
            if a.name == name:
                return a
        raise KeyError(f"no automaton {name!r}")

    def validate(self) -> list[Diagnostic]:
        """Semantic checks (codes ``HY1xx``); an empty list means the system is well formed."""
        return _validate_system(self)


def _validate_system(system: System) -> list[Diagnostic]:
    out: list[Diagnostic] = []

    def err(code: str, message: str, span: Span | None, help: str | None = None) -> None:
        out.append(Diagnostic(code, message, span, help=help))

    kinds: dict[str, str] = {}
    for v in system.variables:
        if v.name in kinds:
            err("HY105", f"variable '{v.name}' is declared twice", v.span)
        kinds[v.name] = v.kind

    def check_vars(names: Iterable[str], span: Span | None, what: str) -> None:
        for n in names:
            if n not in kinds:
                from gnc.diagnostics import did_you_mean

                err("HY101", f"undeclared variable '{n}' in {what}", span, did_you_mean(n, kinds))

    automata: dict[str, Automaton] = {}
    for a in system.automata:
        if a.name in automata:
            err("HY105", f"automaton '{a.name}' is declared twice", a.span)
        automata[a.name] = a
        seen_locs: set[str] = set()
        for loc in a.locations:
            if loc.name in seen_locs:
                err("HY105", f"location '{loc.name}' is declared twice in automaton '{a.name}'", loc.span)
            seen_locs.add(loc.name)
        if len(set(a.synclabs)) != len(a.synclabs):
            err("HY105", f"a synchronisation label is declared twice in automaton '{a.name}'", a.span)
        if a.initial_location is not None and a.initial_location not in seen_locs:
            err("HY102", f"unknown initial location '{a.initial_location}' of automaton '{a.name}'", a.span)
        for c in a.initial_constraints:
            check_vars(c.variables, c.span or a.span, "the initial condition")
        for loc in a.locations:
            for c in loc.invariant:
                check_vars(c.variables, c.span or loc.span, f"the invariant of '{loc.name}'")
            for c in loc.rates:
                check_vars(c.variables, c.span or loc.span, f"the rates of '{loc.name}'")
                for n in c.variables:
                    kind = kinds.get(n)
                    if kind in ("parameter", "discrete", "clock"):
                        fixed = "1" if kind == "clock" else "0"
                        if not (len(c.expr.coeffs) == 1 and c.rel in ("=", "<=", ">=")
                                and -c.expr.const / c.expr.coeffs[0][1] == int(fixed)):
                            err("HY106", f"the rate of {kind} '{n}' is fixed at {fixed}", c.span or loc.span)
            for t in loc.transitions:
                if t.target not in seen_locs:
                    from gnc.diagnostics import did_you_mean

                    err("HY102", f"unknown location '{t.target}' in automaton '{a.name}'", t.target_span or t.span,
                        did_you_mean(t.target, seen_locs))
                if t.label is not None and t.label not in a.synclabs:
                    err("HY103", f"label '{t.label}' is not in the synclabs of automaton '{a.name}'",
                        t.label_span or t.span,
                        f"add it to 'synclabs:' of '{a.name}'")
                for c in t.guard:
                    check_vars(c.variables, c.span or t.span, "a guard")
                assigned: set[str] = set()
                for r in t.resets:
                    check_vars((r.var,) + r.expr.variables, r.span or t.span, "a reset")
                    if r.var in assigned:
                        err("HY115", f"variable '{r.var}' is assigned twice on one jump", r.span or t.span)
                    assigned.add(r.var)
                    if kinds.get(r.var) == "parameter":
                        err("HY107", f"parameter '{r.var}' cannot be assigned (parameters are constant)",
                            r.span or t.span)

    location_sets: dict[str, frozenset[str]] = {}
    for what, region in (("initial", system.initial), ("unsafe", system.unsafe)):
        for d in region.disjuncts:
            for aut, loc in d.locations:
                if aut not in automata:
                    err("HY108", f"unknown automaton '{aut}' in the {what} region", d.span)
                elif loc not in (location_sets.get(aut)
                                 or location_sets.setdefault(aut, frozenset(automata[aut].location_names))):
                    err("HY102", f"unknown location '{loc}' of automaton '{aut}' in the {what} region", d.span)
            for c in d.constraints:
                check_vars(c.variables, c.span or d.span, f"the {what} region")
    return out
