"""The exact simplex against an independent exact LP solver (sympy's rational simplex)."""

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.backends.reach.exact import feasible, maximize, rows_from

sympy = pytest.importorskip("sympy")
from sympy.solvers.simplex import InfeasibleLPError, lpmax  # noqa: E402

VARS = ("x", "y", "z")
small = st.integers(-4, 4)


@st.composite
def lps(draw):
    n = draw(st.integers(1, 3))
    names = VARS[:n]
    rows = []
    for _ in range(draw(st.integers(1, 5))):
        coeffs = {v: Fraction(draw(small)) for v in names}
        rel = draw(st.sampled_from(["<=", ">=", "="]))
        rows.append((coeffs, rel, Fraction(draw(st.integers(-6, 6)), draw(st.integers(1, 3)))))
    for v in names:  # a box keeps every objective bounded
        rows.append(({v: Fraction(1)}, "<=", Fraction(10)))
        rows.append(({v: Fraction(1)}, ">=", Fraction(-10)))
    objective = {v: Fraction(draw(small)) for v in names}
    return names, rows, objective


def _sympy(names, rows, objective):
    symbols = {v: sympy.Symbol(v) for v in names}
    cons = []
    for coeffs, rel, rhs in rows:
        lhs = sum(sympy.Rational(c.numerator, c.denominator) * symbols[v] for v, c in coeffs.items())
        r = sympy.Rational(rhs.numerator, rhs.denominator)
        cons.append({"<=": lhs <= r, ">=": lhs >= r, "=": sympy.Eq(lhs, r)}[rel])
    cons = [c for c in cons if c is not sympy.true]
    if any(c is sympy.false for c in cons):
        return None
    f = sum(sympy.Rational(c.numerator, c.denominator) * symbols[v] for v, c in objective.items())
    try:
        value, _ = lpmax(f, cons)
    except InfeasibleLPError:
        return None
    return Fraction(int(value.p), int(value.q))


@settings(max_examples=60, deadline=None)
@given(lps())
def test_exact_simplex_agrees_with_sympy(lp):
    names, rows, objective = lp
    exact_rows = rows_from(rows)
    expected = _sympy(names, rows, objective)
    status, point, value = maximize(exact_rows, objective)
    assert feasible(exact_rows).feasible == (expected is not None)
    if expected is None:
        assert status == "infeasible"
    else:
        assert status == "optimal" and value == expected
