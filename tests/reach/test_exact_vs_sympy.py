"""The exact simplex against an independent exact oracle (vertex enumeration in sympy's exact algebra)."""

import itertools
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.backends.reach.exact import feasible, maximize, rows_from

sympy = pytest.importorskip("sympy")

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


def _vertex_oracle(names, rows, objective):
    """Exact optimum by vertex enumeration, with sympy's exact linear algebra.

    The box makes the polytope bounded, so it is empty iff it has no vertex, and a linear
    objective attains its maximum at a vertex: solve every choice of ``n`` rows as equalities
    (sympy, exact), keep the solutions that satisfy every row, take the best.  (sympy's own
    ``lpmax`` returned points violating the constraints on this family, so it is not used.)
    """
    n = len(names)
    ineqs = []
    for coeffs, rel, rhs in rows:
        a = [sympy.Rational(coeffs.get(v, 0).numerator, coeffs.get(v, 0).denominator) for v in names]
        b = sympy.Rational(rhs.numerator, rhs.denominator)
        if rel in ("<=", "="):
            ineqs.append((a, b))
        if rel in (">=", "="):
            ineqs.append(([-c for c in a], -b))
    best = None
    for subset in itertools.combinations(ineqs, n):
        matrix = sympy.Matrix([a for a, _ in subset])
        if matrix.rank() < n:
            continue
        point = matrix.LUsolve(sympy.Matrix([b for _, b in subset]))
        if all(sum(c * x for c, x in zip(a, point)) <= b for a, b in ineqs):
            value = sum(sympy.Rational(objective[v].numerator, objective[v].denominator) * x
                        for v, x in zip(names, point))
            best = value if best is None else max(best, value)
    return None if best is None else Fraction(int(best.p), int(best.q))


@settings(max_examples=60, deadline=None)
@given(lps())
def test_exact_simplex_agrees_with_sympy(lp):
    names, rows, objective = lp
    exact_rows = rows_from(rows)
    expected = _vertex_oracle(names, rows, objective)
    status, point, value = maximize(exact_rows, objective)
    assert feasible(exact_rows).feasible == (expected is not None)
    if expected is None:
        assert status == "infeasible"
    else:
        assert status == "optimal" and value == expected
