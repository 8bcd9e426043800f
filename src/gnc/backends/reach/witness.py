r"""Counterexample points far from the constraint boundaries, made exact.

The float LP (cvxpy, HiGHS or Clarabel behind it) maximises a Chebyshev-like margin:

.. math::  \max_{x, m}\ m \quad\text{s.t.}\quad a_i x + m \lVert a_i \rVert_2 \le b_i \ (\text{inequalities}),
           \qquad a_i x = b_i \ (\text{equalities}), \qquad m \le 1,\ \lVert x \rVert_\infty \le 10^6,

the inequalities that the first pass finds tight being kept as equalities (they are implied
equalities of the polyhedron).  The float point is then made exact: the tight rows are solved in
:class:`~fractions.Fraction` arithmetic for some variables (Gaussian elimination), the others take
rounded rational values (``limit_denominator``), and the point is checked against every row.  If any
step fails, :func:`robust_point` returns ``None`` and the caller uses an exact simplex vertex; no
answer rests on the float solution.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

from gnc.backends.reach.exact import Row, check_point

_TIGHT = 1e-7


def robust_point(rows: Sequence[Row], denominators: int = 1000) -> dict | None:
    try:
        import cvxpy as cp
        import numpy as np
    except ImportError:  # cvxpy is a dependency, but a witness can still be found exactly
        return None
    keys = sorted({k for r in rows for k in r.coeffs}, key=repr)
    if not keys:
        return {} if check_point(rows, {}) else None
    index = {k: i for i, k in enumerate(keys)}
    n = len(keys)
    A = np.zeros((len(rows), n))
    b = np.array([float(r.rhs) for r in rows])
    for i, r in enumerate(rows):
        for k, c in r.coeffs.items():
            A[i, index[k]] = float(c)
    eq = [i for i, r in enumerate(rows) if r.rel == "="]
    ineq = [i for i, r in enumerate(rows) if r.rel != "="]
    tight: set[int] = set()
    x_val = None
    for _round in range(3):
        x = cp.Variable(n)
        m = cp.Variable()
        cons = [m <= 1, cp.abs(x) <= 1e6]
        eq_rows = eq + sorted(tight)
        if eq_rows:
            cons.append(A[eq_rows] @ x == b[eq_rows])
        free = [i for i in ineq if i not in tight]
        if free:
            norms = np.maximum(np.linalg.norm(A[free], axis=1), 1e-12)
            cons.append(A[free] @ x + m * norms <= b[free])
        prob = cp.Problem(cp.Maximize(m), cons)
        try:
            prob.solve()
        except cp.error.SolverError:
            return None
        if prob.status not in ("optimal", "optimal_inaccurate") or x.value is None:
            return None
        x_val = x.value
        if m.value is not None and m.value > _TIGHT:
            break
        # a zero margin: some inequalities are implied equalities; keep those tight and retry
        slack = b - A @ x_val
        newly = {i for i in free if slack[i] <= _TIGHT * max(1.0, abs(b[i]))}
        if not newly or newly <= tight:
            break
        tight |= newly
    if x_val is None:
        return None
    # Second stage: among points with half the best margin, the one closest to the origin (1-norm),
    # so that unbounded regions do not give needlessly huge numbers.
    if m.value is not None and m.value > _TIGHT:
        target = float(m.value) / 2
        x2 = cp.Variable(n)
        cons2 = [cp.abs(x2) <= 1e6]
        eq_rows = eq + sorted(tight)
        if eq_rows:
            cons2.append(A[eq_rows] @ x2 == b[eq_rows])
        free = [i for i in ineq if i not in tight]
        if free:
            norms = np.maximum(np.linalg.norm(A[free], axis=1), 1e-12)
            cons2.append(A[free] @ x2 + target * norms <= b[free])
        prob2 = cp.Problem(cp.Minimize(cp.norm1(x2)), cons2)
        try:
            prob2.solve()
            if prob2.status in ("optimal", "optimal_inaccurate") and x2.value is not None:
                x_val = x2.value
        except cp.error.SolverError:
            pass
    slack = b - A @ x_val
    active = eq + [i for i in ineq if slack[i] <= _TIGHT * max(1.0, abs(b[i]))]
    # the simplest rationals first: 3 rather than 2999/1000 when both are inside
    for den in (1, 2, 10, 100, denominators, 10**6):
        point = exact_on_active(rows, keys, active, x_val, den)
        if point is not None and check_point(rows, point):
            return point
    return None


def exact_on_active(rows, keys, active, x_val, denominators) -> dict | None:
    """Solve the active rows exactly for pivot variables; round the others."""
    system = [(dict(rows[i].coeffs), rows[i].rhs) for i in active]
    pivots: list[tuple[object, dict, Fraction]] = []
    remaining = system
    while remaining:
        coeffs, rhs = remaining.pop()
        coeffs = {k: c for k, c in coeffs.items() if c != 0}
        if not coeffs:
            if rhs != 0:
                return None
            continue
        var = max(coeffs, key=lambda k: abs(coeffs[k]))
        a = coeffs.pop(var)
        expr = {k: -c / a for k, c in coeffs.items()}
        const = rhs / a
        pivots.append((var, expr, const))
        nxt = []
        for cs, r in remaining:
            m = cs.pop(var, None)
            if m is not None:
                for k, c in expr.items():
                    cs[k] = cs.get(k, Fraction(0)) + m * c
                r = r - m * const
            nxt.append((cs, r))
        remaining = nxt
    pivot_vars = {p[0] for p in pivots}
    point = {}
    for i, k in enumerate(keys):
        if k not in pivot_vars:
            point[k] = Fraction(float(x_val[i])).limit_denominator(denominators)
    for var, expr, const in reversed(pivots):
        point[var] = const + sum((c * point.get(k, Fraction(0)) for k, c in expr.items()), Fraction(0))
    return point
