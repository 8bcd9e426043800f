"""Witnesses of the fixpoint engine: an exact run along a symbolic path, and its exact replay.

:func:`concretise` turns the symbolic path to a hit into a concrete rational run (one global LP
for short paths, :func:`concretise_backward`'s step-by-step LPs for long ones) and returns it
only after :func:`replay` has re-checked it against the automata.  The search
(:mod:`.search`) calls it; nothing here depends on the search's internals beyond the states'
fields (location tuple, mode, jump, parent, entry set).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Iterable, Mapping

from gnc.backends.reach.polyhedra import ppl_constraint
from gnc.ir.automaton import Constraint, RegionDisjunct, System

if TYPE_CHECKING:
    from gnc.backends.reach.search import Product, Search, State


@dataclass(frozen=True, slots=True)
class WitnessStep:
    """One location tuple of a concrete run: entry state, dwell, exit state, and the jump out.

    ``jump_label`` is ``None`` for an unlabelled jump; ``jump_automata`` names the automata that
    move; both are ``None``/``()`` on the last step (the run ends in the unsafe region).
    """

    locations: tuple[tuple[str, str], ...]
    entry: tuple[tuple[str, Fraction], ...]
    dwell: Fraction
    exit: tuple[tuple[str, Fraction], ...]
    jump_label: str | None = None
    jump_automata: tuple[str, ...] = ()
    is_last: bool = False


@dataclass(frozen=True, slots=True)
class Witness:
    """A concrete run into the unsafe region, exact, replayed before it is returned."""

    parameters: tuple[tuple[str, Fraction], ...]
    steps: tuple[WitnessStep, ...]
    margin: Fraction


def _path(search: Search, k: int) -> list[State]:
    out = []
    j: int | None = k
    while j is not None:
        out.append(search.states[j])
        j = search.states[j].parent
    return out[::-1]


def concretise(system: System, product: Product, search: Search, k: int, target: RegionDisjunct) -> Witness | None:
    """An exact rational run along the symbolic path to state ``k`` that ends in ``target``.

    Unknowns per step ``j``: entry ``e_j`` (n), displacement ``delta_j`` (n), dwell ``d_j``; one
    margin ``eps`` shared by all strict constraints, maximised in ``[0, 1]``.  Linear:
    ``e_j, e_j + delta_j in I_j``; ``A delta_j <= b d_j`` for the rate set ``R_j = {A r <= b}``;
    ``G_j(e_j + delta_j)``; ``e_{j+1} = f_j(e_j + delta_j)``; ``e_0`` in the initial disjunct;
    the last exit in ``target``.  Solved exactly (PPL's MIP solver over the rationals).
    """
    path = _path(search, k)
    if len(path) > GLOBAL_WITNESS_STEPS:
        w = concretise_backward(system, product, path, target)
        if w is not None:
            return w
    names = product.space.names
    n = len(names)
    steps = len(path)
    width = 2 * n + 1
    eps = steps * width

    def e(j: int, v: str) -> int:
        return j * width + product.index[v]

    def dl(j: int, v: str) -> int:
        return j * width + n + product.index[v]

    def dw(j: int) -> int:
        return j * width + 2 * n

    rows: list[tuple[dict[int, Fraction], Fraction, str]] = []

    def add(coeffs: dict[int, Fraction], const: Fraction, rel: str) -> None:
        rows.append((coeffs, const, rel))

    def at(c: Constraint, base: Mapping[str, list[tuple[int, Fraction]]]) -> None:
        coeffs: dict[int, Fraction] = {}
        for name, q in c.expr.coeffs:
            for dim, w in base[name]:
                coeffs[dim] = coeffs.get(dim, Fraction(0)) + q * w
        add(coeffs, c.expr.const, c.rel)

    def entry_of(j: int) -> dict[str, list[tuple[int, Fraction]]]:
        return {v: [(e(j, v), Fraction(1))] for v in names}

    def exit_of(j: int) -> dict[str, list[tuple[int, Fraction]]]:
        return {v: [(e(j, v), Fraction(1)), (dl(j, v), Fraction(1))] for v in names}

    init = path[0].init
    assert init is not None
    for c in init.constraints:
        at(c, entry_of(0))
    forced_dwell: set[int] = set()
    for j, st in enumerate(path):
        data = product.data(st.locs)
        for c in data.invariant_constraints:
            at(c, entry_of(j))
            at(c, exit_of(j))
        add({dw(j): Fraction(1)}, Fraction(0), ">=")
        if st.mode == "positive":
            forced_dwell.add(j)
        if data.rate_rays is None or st.mode == "zero":
            add({dw(j): Fraction(1)}, Fraction(0), "=")
            for v in names:
                add({dl(j, v): Fraction(1)}, Fraction(0), "=")
        else:
            for c in data.rates:
                coeffs = {dl(j, v): q for v, q in c.expr.coeffs}
                if c.expr.const != 0:
                    coeffs[dw(j)] = c.expr.const
                # Homogenised: exact for a positive dwell, strictness kept (the margin applies).
                add(coeffs, Fraction(0), c.rel if st.mode == "positive" else
                    {"<": "<=", ">": ">="}.get(c.rel, c.rel))
        if j + 1 < steps:
            jump = path[j + 1].jump
            assert jump is not None
            for c in jump.guard:
                at(c, exit_of(j))
            assigned = dict(jump.resets)
            for v in names:
                if v in assigned:
                    expr = assigned[v]
                    coeffs = {e(j + 1, v): Fraction(1)}
                    for name, q in expr.coeffs:
                        for dim, w in exit_of(j)[name]:
                            coeffs[dim] = coeffs.get(dim, Fraction(0)) - q * w
                    add(coeffs, -expr.const, "=")
                else:
                    add({e(j + 1, v): Fraction(1), e(j, v): Fraction(-1), dl(j, v): Fraction(-1)}, Fraction(0), "=")
    for c in target.constraints:
        at(c, exit_of(steps - 1))

    for _attempt in range(steps + 1):
        sol = _solve_margin(rows, forced_dwell, dw, eps)
        if sol is None:
            return None
        values, margin = sol
        bad = [j for j in range(steps) if values[dw(j)] == 0
               and any(values[dl(j, v)] != 0 for v in names)]
        if not bad:
            break
        forced_dwell.update(bad)  # a zero dwell with a displacement: insist on time passing
    else:
        return None

    out_steps = []
    for j, st in enumerate(path):
        entry = tuple((v, values[e(j, v)]) for v in names)
        ex = tuple((v, values[e(j, v)] + values[dl(j, v)]) for v in names)
        label, movers = None, ()
        last = j + 1 == steps
        if not last:
            jump = path[j + 1].jump
            label = jump.label
            movers = tuple(product.automata[i].name for i, _ in jump.moves)
        locs = tuple((a.name, l) for a, l in zip(product.automata, st.locs))
        out_steps.append(WitnessStep(locs, entry, values[dw(j)], ex, label, movers, last))
    params = tuple((p, values[e(0, p)]) for p in system.parameters)
    w = Witness(params, tuple(out_steps), margin)
    problems = replay(system, w, target)
    if problems:
        return None
    return w


GLOBAL_WITNESS_STEPS = 16
"""Paths up to this many steps get the witness of one LP over the whole run (the largest margin
of all strict constraints at once); longer ones are concretised step by step backwards
(:func:`concretise_backward`, one small LP per step), the global LP being the fallback."""


def concretise_backward(system: System, product: Product, path: list[State], target: RegionDisjunct):
    """An exact run along ``path`` chosen backwards, one small LP per step; ``None`` if it fails.

    Each state keeps its *entry set* ``E_j`` (the polyhedron before the time elapse) and its
    polyhedron is the exact time piece of ``E_j``; the entry set of state ``j + 1`` is the exact
    image of state ``j`` under its jump.  So, from the last step back: given the next entry
    point ``e_{j+1}``, the LP over ``(e_j, delta_j, d_j)`` -- ``e_j in E_j``, the invariant at both
    ends, ``A delta_j <= b d_j`` with the piece's dwell mode, the guard at the exit and the reset
    of the exit equal to ``e_{j+1}`` (at the last step: the exit in ``target``) -- is feasible,
    and its solution with the largest margin of the strict constraints is kept.  The run is
    replayed exactly before it is returned.
    """
    names = product.space.names
    n = len(names)
    idx = product.index
    E, DL, DW, EPS = 0, n, 2 * n, 2 * n + 1
    steps = len(path)
    chosen: list[tuple[list[Fraction], Fraction] | None] = [None] * steps
    nxt: list[Fraction] | None = None
    for j in range(steps - 1, -1, -1):
        st = path[j]
        if st.entry is None:
            return None
        rows: list[tuple[dict[int, Fraction], Fraction, str]] = []

        def at(c: Constraint, exit_: bool) -> None:
            coeffs: dict[int, Fraction] = {}
            for name, q in c.expr.coeffs:
                coeffs[E + idx[name]] = coeffs.get(E + idx[name], Fraction(0)) + q
                if exit_:
                    coeffs[DL + idx[name]] = coeffs.get(DL + idx[name], Fraction(0)) + q
            rows.append((coeffs, c.expr.const, c.rel))

        for c in st.entry.minimized_constraints():
            coeffs = {E + i: Fraction(int(a)) for i, a in enumerate(c.coefficients()) if a != 0}
            rel = "=" if c.is_equality() else (">" if c.is_strict_inequality() else ">=")
            rows.append((coeffs, Fraction(int(c.inhomogeneous_term())), rel))
        data = product.data(st.locs)
        for c in data.invariant_constraints:
            at(c, False)
            at(c, True)
        rows.append(({DW: Fraction(1)}, Fraction(0), ">="))
        forced: set[int] = {0} if st.mode == "positive" else set()
        if data.rate_rays is None or st.mode == "zero":
            rows.append(({DW: Fraction(1)}, Fraction(0), "="))
            for i in range(n):
                rows.append(({DL + i: Fraction(1)}, Fraction(0), "="))
        else:
            for c in data.rates:
                coeffs = {DL + idx[v]: q for v, q in c.expr.coeffs}
                if c.expr.const != 0:
                    coeffs[DW] = c.expr.const
                rows.append((coeffs, Fraction(0), c.rel if st.mode == "positive" else
                             {"<": "<=", ">": ">="}.get(c.rel, c.rel)))
        if nxt is None:
            for c in target.constraints:
                at(c, True)
        else:
            jump = path[j + 1].jump
            assert jump is not None
            for c in jump.guard:
                at(c, True)
            assigned = dict(jump.resets)
            for v in names:
                i = idx[v]
                expr = assigned.get(v)
                if expr is None:
                    rows.append(({E + i: Fraction(1), DL + i: Fraction(1)}, -nxt[i], "="))
                else:
                    coeffs = {}
                    for name, q in expr.coeffs:
                        for d in (E + idx[name], DL + idx[name]):
                            coeffs[d] = coeffs.get(d, Fraction(0)) + q
                    rows.append((coeffs, expr.const - nxt[i], "="))
        for _attempt in range(2):
            sol = _solve_margin(rows, forced, lambda _j: DW, EPS)
            if sol is None:
                return None
            values, margin = sol
            if values[DW] == 0 and any(values[DL + i] != 0 for i in range(n)):
                forced = {0}  # a zero dwell with a displacement: insist on time passing
                continue
            break
        else:
            return None
        chosen[j] = (values, margin)
        nxt = [values[E + i] for i in range(n)]

    out_steps = []
    margin = None
    for j, st in enumerate(path):
        values, m = chosen[j]  # type: ignore[misc]
        margin = m if margin is None else min(margin, m)
        entry = tuple((v, values[E + idx[v]]) for v in names)
        ex = tuple((v, values[E + idx[v]] + values[DL + idx[v]]) for v in names)
        last = j + 1 == steps
        label, movers = None, ()
        if not last:
            jump = path[j + 1].jump
            label = jump.label
            movers = tuple(product.automata[i].name for i, _ in jump.moves)
        locs = tuple((a.name, l) for a, l in zip(product.automata, st.locs))
        out_steps.append(WitnessStep(locs, entry, values[DW], ex, label, movers, last))
    first = chosen[0][0]  # type: ignore[index]
    params = tuple((p, first[E + idx[p]]) for p in system.parameters)
    w = Witness(params, tuple(out_steps), margin if margin is not None else Fraction(0))
    if replay(system, w, target):
        return None
    return w


def _solve_margin(rows, forced_dwell: set[int], dw, eps: int):
    """Maximise ``eps`` over ``rows`` (strict rows get ``+ eps`` slack); exact. ``None``: infeasible."""
    from ppl import MIP_Problem, Variable

    dim = eps + 1
    mip = MIP_Problem(dim)
    has_strict = False
    for coeffs, const, rel in rows:
        c = dict(coeffs)
        if rel in ("<", ">"):
            has_strict = True
            # e < 0  ->  e + eps <= 0 ;  e > 0  ->  e - eps >= 0
            c[eps] = c.get(eps, Fraction(0)) + (1 if rel == "<" else -1)
            rel = "<=" if rel == "<" else ">="
        mip.add_constraint(ppl_constraint(c, const, rel))
    for j in forced_dwell:
        mip.add_constraint(ppl_constraint({dw(j): Fraction(1), eps: Fraction(-1)}, Fraction(0), ">="))
        has_strict = True
    mip.add_constraint(Variable(eps) >= 0)
    mip.add_constraint(Variable(eps) <= 1)
    mip.set_objective_function(Variable(eps))
    mip.set_optimization_mode("maximization")
    status = mip.solve()["status"]
    if status != "optimized":
        return None
    pt = mip.optimizing_point()
    div = Fraction(int(pt.divisor()))
    coef = [Fraction(int(c)) for c in pt.coefficients()] + [Fraction(0)] * dim
    values = [coef[i] / div for i in range(dim)]
    margin = values[eps]
    if has_strict and margin <= 0:
        return None
    return values, margin


def replay(system: System, witness: Witness, target: RegionDisjunct | None = None) -> list[str]:
    """Check a run exactly against ``system``'s semantics; the list of violations (empty: valid).

    Checks: the first entry in an initial disjunct; per step, entry and exit in the invariant,
    ``dwell >= 0`` and a constant rate ``(exit - entry)/dwell`` in the rate set (no displacement
    when ``dwell = 0``, none at all where time cannot pass); each jump a legal joint move (every
    owner of its label moves, the guards hold at the exit, the next entry is the reset image);
    parameters constant; the last exit in ``target`` (or in some unsafe disjunct).
    """
    from gnc.backends.reach.search import Product

    # the search's product when it is the same system (a cache of pure functions of the system:
    # the tuples' data are not built twice); the checks below read only the IR constraints
    product = Product.shared(system)
    names = product.space.names
    problems: list[str] = []
    if not witness.steps:
        return ["the run has no step"]
    order = [a.name for a in product.automata]

    def tup(step: WitnessStep) -> tuple[str, ...]:
        d = dict(step.locations)
        return tuple(d.get(a, "?") for a in order)

    def holds(cs: Iterable[Constraint], vals: Mapping[str, Fraction]) -> bool:
        return all(c.holds(vals) for c in cs)

    first = witness.steps[0]
    entry0 = dict(first.entry)
    if not any(all(dict(first.locations).get(a) == l for a, l in d.locations) and holds(d.constraints, entry0)
               for d in system.initial.disjuncts):
        problems.append("step 0: the entry is not in the initial region")
    for p, v in witness.parameters:
        if entry0.get(p) != v:
            problems.append(f"parameter {p}: the valuation differs from the run's")
    for j, step in enumerate(witness.steps):
        locs = tup(step)
        try:
            data = product.data(locs)
        except KeyError as exc:
            problems.append(f"step {j}: {exc}")
            break
        entry, ex = dict(step.entry), dict(step.exit)
        if not holds(data.invariant_constraints, entry):
            problems.append(f"step {j}: the entry violates the invariant")
        if not holds(data.invariant_constraints, ex):
            problems.append(f"step {j}: the exit violates the invariant")
        if step.dwell < 0:
            problems.append(f"step {j}: negative dwell")
        disp = {v: ex[v] - entry[v] for v in names}
        if step.dwell == 0 or data.rate_rays is None:
            if any(disp[v] != 0 for v in names) or (data.rate_rays is None and step.dwell != 0):
                problems.append(f"step {j}: the state changes without time passing")
        else:
            rate = {v: disp[v] / step.dwell for v in names}
            if not holds(data.rates, rate):
                problems.append(f"step {j}: the rate {rate} is not allowed")
        if j + 1 < len(witness.steps):
            nxt = witness.steps[j + 1]
            target_locs = tup(nxt)
            movers = set(step.jump_automata)
            idx = {a: i for i, a in enumerate(order)}
            moved = [i for i in range(len(order)) if locs[i] != target_locs[i]]
            if not set(order[i] for i in moved) <= movers:
                problems.append(f"step {j}: an automaton changes location without moving")
            found = False
            for jump in data.jumps:
                if jump.label != step.jump_label or jump.target != target_locs or not jump.consistent:
                    continue
                if set(product.automata[i].name for i, _ in jump.moves) != movers:
                    continue
                if not holds(jump.guard, ex):
                    continue
                image = dict(ex)
                for v, expr in jump.resets:
                    image[v] = expr.evaluate(ex)
                if all(image[v] == dict(nxt.entry)[v] for v in names):
                    found = True
                    break
            if not found:
                problems.append(f"step {j}: no joint transition leads from the exit to the next entry")
            del idx
    last = witness.steps[-1]
    regions = [target] if target is not None else list(system.unsafe.disjuncts)
    lex = dict(last.exit)
    if not any(all(dict(last.locations).get(a) == l for a, l in d.locations) and holds(d.constraints, lex)
               for d in regions):
        problems.append("the last exit is not in the unsafe region")
    return problems
