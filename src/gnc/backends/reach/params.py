r"""The unsafe parameter region: projections of unsafe paths onto the parameters, simplified.

For each path system that reaches the unsafe region, the set of parameter valuations admitting such
a run is its projection onto the parameter columns, computed by Fourier--Motzkin elimination in
exact arithmetic: equalities are substituted first; each inequality pair with opposite signs on the
eliminated column :math:`x` combines as :math:`(-c)\,(a x + \dots \le b) + a\,(c x + \dots \le d)`
(strict if either is strict); after every elimination redundant rows are dropped (row :math:`r`
is redundant when the others together with its negation are infeasible, decided exactly).  The
region is the union of these projections, with conjunctions that another one contains removed.
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd
from typing import Sequence

from gnc.backends.reach import exact
from gnc.backends.reach.exact import Row
from gnc.ir.automaton import Constraint, LinExpr

_ZERO = Fraction(0)


class Budget(Exception):
    """A projection outgrew its row or time budget (the region is then reported incomplete)."""


class _Counter:
    def __init__(self, deadline: float | None = None, max_rows: int = 300) -> None:
        self.lps = 0
        self.deadline = deadline
        self.max_rows = max_rows

    def feasible(self, rows) -> bool:
        self.lps += 1
        self.check(len(rows))
        return exact.feasible(rows, certify=False).feasible

    def check(self, rows: int) -> None:
        import time

        if rows > self.max_rows:
            raise Budget(f"a projection grew beyond {self.max_rows} rows")
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise Budget("out of time")


def _negate(r: Row) -> list[Row]:
    neg = {k: -c for k, c in r.coeffs.items()}
    if r.rel == "<=":
        return [Row(neg, "<", -r.rhs)]
    if r.rel == "<":
        return [Row(neg, "<=", -r.rhs)]
    return [Row(r.coeffs, "<", r.rhs), Row(neg, "<", -r.rhs)]


def _normalise(r: Row) -> Row | None:
    """Scale to coprime integers; ``None`` for a trivially true row."""
    coeffs = {k: c for k, c in r.coeffs.items() if c != 0}
    if not coeffs:
        return None
    den = 1
    for c in list(coeffs.values()) + [r.rhs]:
        den = den * c.denominator // gcd(den, c.denominator)
    ints = [int(c * den) for c in coeffs.values()] + [int(r.rhs * den)]
    g = 0
    for v in ints:
        g = gcd(g, abs(v))
    g = g or 1
    scale = Fraction(den, g)
    if r.rel == "=":
        first = coeffs[min(coeffs, key=repr)]
        if first < 0:
            scale = -scale
    return Row({k: c * scale for k, c in coeffs.items()}, r.rel, r.rhs * scale)


def _dominance(rows: list[Row]) -> list[Row]:
    """Normalised rows without syntactic redundancy: of parallel rows ``a x <= b`` keep the tightest."""
    best: dict[tuple, Row] = {}
    eqs: list[Row] = []
    for r in rows:
        n = _normalise(r)
        if n is None:
            continue
        if n.rel == "=":
            if n not in eqs:
                eqs.append(n)
            continue
        key = tuple(sorted(n.coeffs.items(), key=lambda kv: repr(kv[0])))
        old = best.get(key)
        if old is None or n.rhs < old.rhs or (n.rhs == old.rhs and n.rel == "<"):
            best[key] = n
    return eqs + list(best.values())


_LP_PRUNE_AT = 24  # rows; below this, exact LP redundancy removal waits for the end


def _drop_redundant(rows: list[Row], counter: _Counter, force: bool = True) -> list[Row]:
    kept = _dominance(rows)
    if not force and len(kept) <= _LP_PRUNE_AT:
        return kept
    i = 0
    while i < len(kept):
        r = kept[i]
        others = kept[:i] + kept[i + 1:]
        if r.rel != "=" and all(not counter.feasible(others + [neg]) for neg in _negate(r)):
            kept = others
        else:
            i += 1
    return kept


def project(rows: Sequence[Row], keep: set, counter: _Counter | None = None) -> list[Row]:
    """Exact projection of ``rows`` onto the columns in ``keep`` (Fourier--Motzkin)."""
    counter = counter or _Counter()
    # equalities are substituted away first, always eliminating a column that is not kept
    current = _eliminate_unkept_equalities(list(rows), keep)
    current = _drop_redundant(current, counter, force=False)
    while True:
        cols = {k for r in current for k in r.coeffs if k not in keep}
        if not cols:
            return _drop_redundant(current, counter)
        def cost(k):
            pos = sum(1 for r in current if r.coeffs.get(k, 0) > 0)
            neg = sum(1 for r in current if r.coeffs.get(k, 0) < 0)
            return (pos * neg - pos - neg, repr(k))
        x = min(cols, key=cost)
        pos = [r for r in current if r.coeffs.get(x, 0) > 0]
        neg = [r for r in current if r.coeffs.get(x, 0) < 0]
        rest = [r for r in current if r.coeffs.get(x, 0) == 0]
        for p in pos:
            for n in neg:
                a, c = p.coeffs[x], n.coeffs[x]
                coeffs: dict = {}
                for k, v in p.coeffs.items():
                    coeffs[k] = coeffs.get(k, _ZERO) + (-c) * v
                for k, v in n.coeffs.items():
                    coeffs[k] = coeffs.get(k, _ZERO) + a * v
                coeffs.pop(x, None)
                rhs = (-c) * p.rhs + a * n.rhs
                rel = "<" if "<" in (p.rel, n.rel) else "<="
                coeffs = {k: v for k, v in coeffs.items() if v != 0}
                if not coeffs:
                    if (rel == "<" and not _ZERO < rhs) or (rel == "<=" and not _ZERO <= rhs):
                        return [Row({}, "<", _ZERO)]
                    continue
                rest.append(Row(coeffs, rel, rhs))
        counter.check(len(rest))
        current = _drop_redundant(rest, counter, force=False)
        if not any(k not in keep for r in current for k in r.coeffs):
            return _drop_redundant(current, counter)


def _eliminate_unkept_equalities(rows: list[Row], keep: set) -> list[Row]:
    rows = list(rows)
    while True:
        target = None
        for i, r in enumerate(rows):
            if r.rel == "=":
                unkept = [k for k in r.coeffs if k not in keep and r.coeffs[k] != 0]
                if unkept:
                    target = (i, min(unkept, key=repr))
                    break
        if target is None:
            return rows
        i, var = target
        r = rows.pop(i)
        a = r.coeffs[var]
        expr = {k: -c / a for k, c in r.coeffs.items() if k != var}
        const = r.rhs / a
        out = []
        for s in rows:
            m = s.coeffs.get(var)
            if m is None:
                out.append(s)
                continue
            cs = {k: v for k, v in s.coeffs.items() if k != var}
            for k, c in expr.items():
                cs[k] = cs.get(k, _ZERO) + m * c
            out.append(Row({k: v for k, v in cs.items() if v != 0}, s.rel, s.rhs - m * const))
        rows = out


def _included(inner: list[Row], outer: list[Row], counter: _Counter) -> bool:
    return all(not counter.feasible(inner + [neg]) for r in outer for neg in _negate(r))


def parameter_region(systems: Sequence[Sequence[Row]], parameters: Sequence[str], deadline: float | None = None,
                     max_rows: int = 300) -> tuple[tuple[tuple[Constraint, ...], ...], int, bool]:
    """The union of the projections of ``systems`` onto the parameter columns ``("p", name)``.

    Returns the region (a tuple of conjunctions of :class:`Constraint` over parameter names), the
    number of LPs solved, and whether it is complete (``False`` when a projection ran out of its
    row budget or of time: the region then holds only the projections that finished).
    """
    counter = _Counter(deadline, max_rows)
    keep = {("p", p) for p in parameters}
    conjunctions: list[list[Row]] = []
    complete = True
    for rows in systems:
        try:
            proj = project(rows, keep, counter)
            if not counter.feasible(proj):
                continue
            if any(_included(proj, other, counter) for other in conjunctions):
                continue
            conjunctions = [c for c in conjunctions if not _included(c, proj, counter)] + [proj]
        except Budget:
            complete = False
            if counter.deadline is not None:
                import time

                if time.monotonic() > counter.deadline:
                    break
    region = tuple(tuple(_to_constraint(r) for r in conj) for conj in conjunctions)
    return region, counter.lps, complete


def _to_constraint(r: Row) -> Constraint:
    expr = LinExpr.of({k[1]: c for k, c in r.coeffs.items()}, -r.rhs)
    rel = r.rel
    if expr.coeffs and expr.coeffs[0][1] < 0:  # `a >= 2` reads better than `2 <= a`
        expr, rel = -expr, {"<=": ">=", "<": ">", "=": "="}[rel]
    return Constraint(expr, rel)  # type: ignore[arg-type]
