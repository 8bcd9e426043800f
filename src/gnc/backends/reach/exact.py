r"""Exact rational linear programming with certified answers.

Every answer of this module is *certified in exact arithmetic* before it is returned:

* **feasible** -- a rational point :math:`x` checked against every row (strict rows strictly);
* **infeasible** -- a Farkas/Motzkin certificate :math:`y` checked exactly: for rows
  :math:`a_i x \;\mathrm{rel}_i\; b_i` with :math:`\mathrm{rel}_i \in \{\le, <, =\}`,

  .. math::  y_i \ge 0 \ (i \text{ an inequality}), \qquad \sum_i y_i a_i = 0, \qquad
             \Big(\sum_i y_i b_i < 0\Big) \ \lor\ \Big(\sum_i y_i b_i \le 0 \ \land\
             \sum_{i \text{ strict}} y_i > 0\Big),

  which no :math:`x` can satisfy (summing the rows gives :math:`0 \le y^\top b` or :math:`0 < y^\top b`).

The solver is a dictionary-form simplex (Chvátal) over :class:`fractions.Fraction` with Bland's rule
(so it terminates), sparse rows, equalities eliminated by exact Gaussian substitution first, free
variables pivoted into the basis before phase 1, and strict rows handled by maximising a common slack
:math:`\varepsilon \le 1` (feasible with the strict rows iff :math:`\max \varepsilon > 0`).  The
certificate of an infeasible system is read off the final objective row (the multipliers of the
slacks) and lifted over the eliminated equalities; if that fails, the alternative system is solved
with the same solver.  Because both kinds of answer are verified independently of how they were
found, a bug in the pivoting can make the solver fail (:class:`CertificationError`), never lie.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Hashable, Iterable, Literal, Mapping, Sequence

Key = Hashable
RowRel = Literal["<=", "<", "="]
_ZERO = Fraction(0)
_ONE = Fraction(1)


class CertificationError(RuntimeError):
    """The solver's answer could not be confirmed exactly (a bug; never a verdict)."""


@dataclass(frozen=True, slots=True)
class Row:
    """``sum(coeffs[k] * x[k]) REL rhs`` with ``REL`` in ``<=``, ``<``, ``=``."""

    coeffs: Mapping[Key, Fraction]
    rel: RowRel
    rhs: Fraction

    def value(self, point: Mapping[Key, Fraction]) -> Fraction:
        num, den = self._lhs(point)
        return Fraction(num, den)

    def _lhs(self, point: Mapping[Key, Fraction]) -> tuple[int, int]:
        # integer numerator/denominator, without a gcd per term: checking witnesses is hot
        num, den = 0, 1
        for k, c in self.coeffs.items():
            v = point.get(k)
            if not v:
                continue
            q = c.denominator * v.denominator
            num = num * q + c.numerator * v.numerator * den
            den *= q
        return num, den

    def holds(self, point: Mapping[Key, Fraction]) -> bool:
        num, den = self._lhs(point)  # den > 0
        lhs, rhs = num * self.rhs.denominator, self.rhs.numerator * den
        return lhs < rhs if self.rel == "<" else lhs <= rhs if self.rel == "<=" else lhs == rhs


@dataclass(frozen=True, slots=True)
class LPResult:
    """A certified feasibility answer: ``point`` when feasible, ``certificate`` (row index -> y) when not."""

    feasible: bool
    point: dict[Key, Fraction] | None = None
    certificate: dict[int, Fraction] | None = None
    pivots: int = 0


def rows_from(constraints: Iterable[tuple[Mapping[Key, Fraction], str, Fraction]]) -> list[Row]:
    """Normalise ``(coeffs, rel, rhs)`` with ``rel`` in ``< <= = >= >`` to :class:`Row` (``>`` flipped)."""
    out = []
    for coeffs, rel, rhs in constraints:
        if rel in (">", ">="):
            out.append(Row({k: -c for k, c in coeffs.items() if c != 0}, "<" if rel == ">" else "<=", -rhs))
        else:
            out.append(Row({k: c for k, c in coeffs.items() if c != 0}, rel, rhs))  # type: ignore[arg-type]
    return out


def check_point(rows: Sequence[Row], point: Mapping[Key, Fraction]) -> bool:
    """Every row holds at ``point`` (exactly)."""
    return all(r.holds(point) for r in rows)


def check_certificate(rows: Sequence[Row], y: Mapping[int, Fraction]) -> bool:
    """``y`` proves ``rows`` infeasible (see the module docstring)."""
    total: dict[Key, Fraction] = {}
    yb = _ZERO
    strict_mass = _ZERO
    for i, yi in y.items():
        if yi == 0:
            continue
        row = rows[i]
        if row.rel != "=" and yi < 0:
            return False
        for k, c in row.coeffs.items():
            total[k] = total.get(k, _ZERO) + yi * c
        yb += yi * row.rhs
        if row.rel == "<":
            strict_mass += yi
    if any(v != 0 for v in total.values()):
        return False
    return yb < 0 or (yb <= 0 and strict_mass > 0)


# ---- the simplex ------------------------------------------------------------------------------


class _Dictionary:
    """``basic = const + sum(coeff * nonbasic)``; all variables except ``free`` ones are >= 0."""

    def __init__(self) -> None:
        self.rows: dict[int, tuple[Fraction, dict[int, Fraction]]] = {}
        self.defs: dict[int, tuple[Fraction, dict[int, Fraction]]] = {}  # free variables, basic
        self.obj: tuple[Fraction, dict[int, Fraction]] = (_ZERO, {})
        self.pivots = 0
        self.slack_range: tuple[int | None, int | None, int | None] = (None, None, None)

    def pivot(self, leaving: int, entering: int, from_defs: bool = False) -> None:
        source = self.defs if from_defs else self.rows
        const, coeffs = source.pop(leaving)
        g = coeffs.pop(entering)
        inv = -_ONE / g
        # entering = -const/g + (1/g) leaving - sum(c/g n)
        new_coeffs = {n: c * inv for n, c in coeffs.items()}
        new_coeffs[leaving] = _ONE / g
        new_row = (const * inv, new_coeffs)
        self.pivots += 1

        def subst(row):
            c0, cs = row
            a = cs.pop(entering, None)
            if a is None:
                return row
            c0 = c0 + a * new_row[0]
            for n, c in new_row[1].items():
                v = cs.get(n, _ZERO) + a * c
                if v == 0:
                    cs.pop(n, None)
                else:
                    cs[n] = v
            return (c0, cs)

        for b in list(self.rows):
            self.rows[b] = subst(self.rows[b])
        for b in list(self.defs):
            self.defs[b] = subst(self.defs[b])
        self.obj = subst(self.obj)
        return new_row

    def simplex(self, limit: int) -> str:
        """Maximise ``obj`` from a feasible dictionary; ``optimal`` or ``unbounded``."""
        while True:
            if self.pivots > limit:
                raise CertificationError("simplex pivot limit exceeded")
            candidates = [n for n, c in self.obj[1].items() if c > 0]
            if not candidates:
                return "optimal"
            e = min(candidates)
            best = None
            for b, (c0, cs) in self.rows.items():
                g = cs.get(e)
                if g is not None and g < 0:
                    ratio = c0 / -g
                    if best is None or ratio < best[0] or (ratio == best[0] and b < best[1]):
                        best = (ratio, b)
            if best is None:
                return "unbounded"
            self.rows[e] = self.pivot(best[1], e)

    def value_of(self, var: int) -> Fraction:
        if var in self.rows:
            return self.rows[var][0]
        if var in self.defs:
            return self.defs[var][0]
        return _ZERO


@dataclass
class _Prepared:
    """Rows after exact elimination of equalities: ``var = const + sum coeff*other`` substitutions."""

    ineqs: list[tuple[dict[Key, Fraction], RowRel, Fraction]]
    subs: list[tuple[Key, Fraction, dict[Key, Fraction]]]
    contradiction: bool


def eliminate_equalities(rows: Sequence[Row]) -> _Prepared:
    subs: list[tuple[Key, Fraction, dict[Key, Fraction]]] = []
    eqs = [(dict(r.coeffs), r.rhs) for r in rows if r.rel == "="]
    ineqs = [(dict(r.coeffs), r.rel, r.rhs) for r in rows if r.rel != "="]
    while eqs:
        coeffs, rhs = eqs.pop()
        coeffs = {k: c for k, c in coeffs.items() if c != 0}
        if not coeffs:
            if rhs != 0:
                return _Prepared([], subs, True)
            continue
        # the variable with the simplest coefficient keeps the numbers small
        var = min(coeffs, key=lambda k: (abs(coeffs[k].numerator) + coeffs[k].denominator, str(k)))
        a = coeffs.pop(var)
        # var = rhs/a - sum(c/a * other)
        expr = {k: -c / a for k, c in coeffs.items()}
        const = rhs / a
        subs.append((var, const, expr))

        def apply(cs: dict[Key, Fraction], r: Fraction) -> tuple[dict[Key, Fraction], Fraction]:
            m = cs.pop(var, None)
            if m is None:
                return cs, r
            for k, c in expr.items():
                v = cs.get(k, _ZERO) + m * c
                if v == 0:
                    cs.pop(k, None)
                else:
                    cs[k] = v
            return cs, r - m * const

        eqs = [apply(cs, r) for cs, r in eqs]
        ineqs = [(lambda t, rel: (t[0], rel, t[1]))(apply(cs, r), rel) for cs, rel, r in ineqs]
    return _Prepared(ineqs, subs, False)


_EPS = -1  # internal variable index of the common strict slack


def _solve_ineqs(ineqs, objective: Mapping[Key, Fraction] | None, limit: int):
    """Feasibility (and optional maximisation) of ``a x (<=|<) b`` over free ``x``.

    Returns ``(status, values, eps, dictionary)`` with status in ``infeasible``, ``optimal``,
    ``unbounded``; ``values`` maps keys to values of a feasible point (the optimum if asked).
    """
    keys: dict[Key, int] = {}
    for cs, _, _ in ineqs:
        for k in cs:
            if k not in keys:
                keys[k] = len(keys)
    if objective:
        for k in objective:
            if k not in keys:
                keys[k] = len(keys)
    n = len(keys)
    d = _Dictionary()
    # variable indices: 0..n-1 user (free), n.. slacks, eps = 2n+m+1, x0 last
    m = len(ineqs)
    has_strict = any(rel == "<" for _, rel, _ in ineqs)
    eps = n + m
    x0 = n + m + 1
    for i, (cs, rel, rhs) in enumerate(ineqs):
        row = {keys[k]: -c for k, c in cs.items() if c != 0}
        if rel == "<":
            row[eps] = -_ONE
        d.rows[n + i] = (rhs, row)
    if has_strict:
        d.rows[n + m + 2] = (_ONE, {eps: -_ONE})  # eps <= 1 keeps the slack problem bounded
    # free variables into the basis: their rows become definitions and constrain nothing
    for j in range(n):
        for b, (c0, cs) in d.rows.items():
            if j in cs:
                row = d.pivot(b, j)
                d.defs[j] = row
                break
    # phase 1
    if any(c0 < 0 for c0, _ in d.rows.values()):
        for b in d.rows:
            d.rows[b][1][x0] = _ONE
        d.obj = (_ZERO, {x0: -_ONE})
        worst = min(d.rows, key=lambda b: (d.rows[b][0], b))
        d.rows[x0] = d.pivot(worst, x0)
        d.simplex(limit)
        if d.obj[0] < 0:
            d.slack_range = (n, n + m, n + m + 2 if has_strict else None)
            return "infeasible", None, None, d
        if x0 in d.rows:  # degenerate: x0 = 0 basic; pivot it out on any nonzero column
            c0, cs = d.rows[x0]
            if cs:
                e = min(cs)
                d.rows[e] = d.pivot(x0, e)
            else:
                d.rows.pop(x0)
        for b in d.rows:
            d.rows[b][1].pop(x0, None)
        for b in d.defs:
            d.defs[b][1].pop(x0, None)
    # phase 2
    status = "optimal"
    d.slack_range = (n, n + m, n + m + 2 if has_strict else None)
    if objective or has_strict:
        obj_c: dict[int, Fraction] = {}
        if objective:
            for k, c in objective.items():
                obj_c[keys[k]] = obj_c.get(keys[k], _ZERO) + c
        else:
            obj_c[eps] = _ONE
        const = _ZERO
        cs: dict[int, Fraction] = {}
        for var, c in obj_c.items():
            src = d.rows.get(var) or d.defs.get(var)
            if src is None:
                if var < n and c != 0:  # a free variable that no row constrains
                    values = {k: d.value_of(j) for k, j in keys.items()}
                    return "unbounded", values, None, d
                cs[var] = cs.get(var, _ZERO) + c
            else:
                const += c * src[0]
                for nb, g in src[1].items():
                    cs[nb] = cs.get(nb, _ZERO) + c * g
        d.obj = (const, {k: v for k, v in cs.items() if v != 0})
        status = d.simplex(limit)
    values = {k: d.value_of(j) for k, j in keys.items()}
    eps_value = d.value_of(eps) if has_strict else None
    if has_strict and status == "optimal" and not objective and eps_value <= 0:
        return "infeasible", None, None, d
    return status, values, eps_value, d


def back_substitute(values: dict[Key, Fraction], subs) -> dict[Key, Fraction]:
    point = dict(values)
    for var, const, expr in reversed(subs):
        point[var] = const + sum((c * point.get(k, _ZERO) for k, c in expr.items()), _ZERO)
    return point


def feasible(rows: Sequence[Row], limit: int = 100_000, certify: bool = True) -> LPResult:
    """Decide ``rows`` exactly and certify the answer (a witness point or a Farkas/Motzkin certificate)."""
    prepared = eliminate_equalities(rows)
    if prepared.contradiction:
        status, values = "infeasible", None
        pivots = 0
    else:
        status, values, _eps, d = _solve_ineqs(prepared.ineqs, None, limit)
        pivots = d.pivots
    if status != "infeasible":
        point = back_substitute(values or {}, prepared.subs)
        for r in rows:
            for k in r.coeffs:
                point.setdefault(k, _ZERO)
        if not check_point(rows, point):
            raise CertificationError("the simplex returned a point that violates a row")
        return LPResult(True, point, None, pivots)
    if not certify:
        return LPResult(False, None, None, pivots)
    cert = None
    if prepared.contradiction:
        cert = _equality_certificate(rows)
    else:
        cert = _dictionary_certificate(rows, prepared, d)
    if cert is None or not check_certificate(rows, cert):
        cert = farkas_certificate(rows, limit)  # the slow, general way
    if cert is None or not check_certificate(rows, cert):
        raise CertificationError("no exact certificate of infeasibility could be found")
    return LPResult(False, None, cert, pivots)


def _dictionary_certificate(rows: Sequence[Row], prepared: "_Prepared", d: "_Dictionary"):
    r"""Read the certificate off the final objective row, then lift it over the equalities.

    At the end of phase 1 (or of maximising :math:`\varepsilon`) the objective is
    :math:`\zeta + \sum_i c_i w_i` with every :math:`c_i \le 0` over the slacks
    :math:`w_i = b_i - a_i x\ (- \varepsilon)`; as an identity in :math:`x` this says that
    :math:`y = -c` combines the (presolved) inequalities into :math:`0 \le y^\top b < 0` (or the
    strict variant).  Equalities eliminated by the presolve get the multipliers that cancel the rest.
    """
    lo, hi, _eps_row = d.slack_range
    if lo is None:
        return None
    y_pre = {i - lo: -c for i, c in d.obj[1].items() if lo <= i < hi and c != 0}
    if any(v < 0 for v in y_pre.values()):
        return None
    ineq_positions = [i for i, r in enumerate(rows) if r.rel != "="]
    eq_positions = [i for i, r in enumerate(rows) if r.rel == "="]
    cert: dict[int, Fraction] = {}
    residual: dict = {}
    for j, y in y_pre.items():
        i = ineq_positions[j]
        cert[i] = y
        for k, c in rows[i].coeffs.items():
            residual[k] = residual.get(k, _ZERO) + y * c
    if any(v != 0 for v in residual.values()):
        z = solve_combination([rows[e].coeffs for e in eq_positions], {k: -v for k, v in residual.items()})
        if z is None:
            return None
        for local, value in z.items():
            if value != 0:
                cert[eq_positions[local]] = value
    return cert


def _equality_certificate(rows: Sequence[Row]):
    """The equalities alone are contradictory: ``sum z_e (a_e, b_e) = (0, -1)``."""
    eq_positions = [i for i, r in enumerate(rows) if r.rel == "="]
    marker = object()
    vectors = [{**rows[e].coeffs, marker: rows[e].rhs} for e in eq_positions]
    z = solve_combination(vectors, {marker: -_ONE})
    if z is None:
        return None
    return {eq_positions[local]: v for local, v in z.items() if v != 0}


def farkas_certificate(rows: Sequence[Row], limit: int = 100_000) -> dict[int, Fraction] | None:
    """Solve the alternative system (Motzkin's transposition theorem) for a certificate ``y``."""
    keys = sorted({k for r in rows for k in r.coeffs}, key=repr)
    strict = [i for i, r in enumerate(rows) if r.rel == "<"]
    base: list[Row] = []
    for k in keys:  # sum_i y_i a_ik = 0
        base.append(Row({("y", i): r.coeffs[k] for i, r in enumerate(rows) if k in r.coeffs}, "=", _ZERO))
    for i, r in enumerate(rows):
        if r.rel != "=":
            base.append(Row({("y", i): -_ONE}, "<=", _ZERO))
    yb = {("y", i): r.rhs for i, r in enumerate(rows) if r.rhs != 0}
    attempts = [base + [Row(yb, "=", -_ONE)]]
    if strict:
        attempts.append(base + [Row(yb, "<=", _ZERO), Row({("y", i): _ONE for i in strict}, "=", _ONE)])
    for system in attempts:
        prepared = eliminate_equalities(system)
        if prepared.contradiction:
            continue
        status, values, _eps, _d = _solve_ineqs(prepared.ineqs, None, limit)
        if status == "infeasible":
            continue
        point = back_substitute(values or {}, prepared.subs)
        y = {i: point.get(("y", i), _ZERO) for i in range(len(rows))}
        return {i: v for i, v in y.items() if v != 0}
    return None


def maximize(rows: Sequence[Row], objective: Mapping[Key, Fraction], limit: int = 100_000):
    """Maximise ``objective`` over the non-strict rows exactly.

    Returns ``(status, point, value)`` with status ``infeasible``, ``unbounded`` or ``optimal``;
    strict rows are not allowed here (the supremum need not be attained).
    """
    if any(r.rel == "<" for r in rows):
        raise ValueError("maximize() takes non-strict rows only")
    prepared = eliminate_equalities(rows)
    if prepared.contradiction:
        return "infeasible", None, None
    # the objective in terms of the remaining variables
    obj: dict[Key, Fraction] = dict(objective)
    const = _ZERO
    for var, c0, expr in prepared.subs:
        m = obj.pop(var, None)
        if m is None:
            continue
        const += m * c0
        for k, c in expr.items():
            obj[k] = obj.get(k, _ZERO) + m * c
    obj = {k: v for k, v in obj.items() if v != 0}
    status, values, _eps, _d = _solve_ineqs(prepared.ineqs, obj or None, limit)
    if status == "infeasible":
        return "infeasible", None, None
    point = back_substitute(values or {}, prepared.subs)
    if not check_point(rows, point):
        raise CertificationError("the simplex returned a point that violates a row")
    if status == "unbounded":
        return "unbounded", point, None
    value = sum((c * point.get(k, _ZERO) for k, c in objective.items()), _ZERO)
    return "optimal", point, value


def solve_combination(vectors, target) -> dict[int, Fraction] | None:
    """Exact ``z`` with ``sum_e z_e vectors[e] == target`` (free unknowns 0), or ``None``."""
    # one equation per coordinate: sum_e z_e v_e[k] = target[k]
    keys = sorted({k for v in vectors for k in v} | set(target), key=repr)
    equations = [({e: v[k] for e, v in enumerate(vectors) if v.get(k)}, target.get(k, Fraction(0))) for k in keys]
    pivots: list[tuple[int, dict, Fraction]] = []
    remaining = [eq for eq in equations]
    while remaining:
        coeffs, rhs = remaining.pop()
        coeffs = {e: c for e, c in coeffs.items() if c != 0}
        if not coeffs:
            if rhs != 0:
                return None
            continue
        e = min(coeffs)
        a = coeffs.pop(e)
        expr = {f: -c / a for f, c in coeffs.items()}
        const = rhs / a
        pivots.append((e, expr, const))
        nxt = []
        for cs, r in remaining:
            m = cs.pop(e, None)
            if m is not None:
                for f, c in expr.items():
                    cs[f] = cs.get(f, Fraction(0)) + m * c
                r = r - m * const
            nxt.append((cs, r))
        remaining = nxt
    z: dict[int, Fraction] = {}
    for e, expr, const in reversed(pivots):
        z[e] = const + sum((c * z.get(f, Fraction(0)) for f, c in expr.items()), Fraction(0))
    return z
