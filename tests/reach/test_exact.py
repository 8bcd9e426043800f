"""Exact rational LP: answers agree with HiGHS on random systems and every answer is certified."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.backends.reach.exact import Row, check_certificate, check_point, farkas_certificate, feasible, maximize


def _reference(rows, n):
    """HiGHS on max eps with eps on strict rows (a float oracle, for the comparison only)."""
    from scipy.optimize import linprog

    c = np.zeros(n + 1)
    c[-1] = -1
    a_ub, b_ub, a_eq, b_eq = [], [], [], []
    for r in rows:
        coeffs = [float(r.coeffs.get(j, 0)) for j in range(n)]
        if r.rel == "=":
            a_eq.append(coeffs + [0.0])
            b_eq.append(float(r.rhs))
        else:
            a_ub.append(coeffs + [1.0 if r.rel == "<" else 0.0])
            b_ub.append(float(r.rhs))
    res = linprog(c, A_ub=a_ub or None, b_ub=b_ub or None, A_eq=a_eq or None, b_eq=b_eq or None,
                  bounds=[(None, None)] * n + [(0, 1)], method="highs")
    if res.status != 0:
        return False
    return not any(r.rel == "<" for r in rows) or -res.fun > 1e-9


@st.composite
def systems(draw):
    n = draw(st.integers(1, 4))
    rows = []
    for _ in range(draw(st.integers(1, 7))):
        coeffs = {j: F(draw(st.integers(-3, 3))) for j in range(n)}
        rows.append(Row({j: c for j, c in coeffs.items() if c}, draw(st.sampled_from(["<=", "<", "="])),
                        F(draw(st.integers(-4, 4)), draw(st.integers(1, 3)))))
    return n, rows


@settings(max_examples=300, deadline=None)
@given(systems())
def test_agrees_with_highs_and_is_certified(case):
    n, rows = case
    result = feasible(rows)
    assert result.feasible == _reference(rows, n)
    if result.feasible:
        assert check_point(rows, result.point)
    else:
        assert check_certificate(rows, result.certificate)


def test_strict_boundary():
    # x <= 1 & x >= 1 is feasible; x < 1 & x >= 1 is not, and the certificate uses the strict row
    assert feasible([Row({"x": F(1)}, "<=", F(1)), Row({"x": F(-1)}, "<=", F(-1))]).point == {"x": F(1)}
    rows = [Row({"x": F(1)}, "<", F(1)), Row({"x": F(-1)}, "<=", F(-1))]
    res = feasible(rows)
    assert not res.feasible and check_certificate(rows, res.certificate)
    assert res.certificate[0] > 0


def test_certificate_checker_rejects_wrong_certificates():
    rows = [Row({"x": F(1)}, "<=", F(0)), Row({"x": F(-1)}, "<=", F(-1))]  # x <= 0 & x >= 1
    assert check_certificate(rows, {0: F(1), 1: F(1)})
    assert not check_certificate(rows, {0: F(1)})  # does not cancel x
    assert not check_certificate(rows, {0: F(-1), 1: F(-1)})  # negative multipliers
    assert not check_certificate([Row({"x": F(1)}, "<=", F(1)), Row({"x": F(-1)}, "<=", F(-1))], {0: F(1), 1: F(1)})
    assert farkas_certificate([Row({"x": F(1)}, "<=", F(1))]) is None


def test_equalities_and_free_variables():
    rows = [Row({"x": F(1), "y": F(1)}, "=", F(3)), Row({"x": F(1), "y": F(-1)}, "=", F(1)), Row({"z": F(1)}, "<", F(0))]
    res = feasible(rows)
    assert res.point["x"] == 2 and res.point["y"] == 1 and res.point["z"] < 0


@pytest.mark.parametrize(
    "rows, objective, expected",
    [
        ([Row({0: F(1)}, "<=", F(3)), Row({1: F(1)}, "<=", F(2))], {0: F(1), 1: F(1)}, ("optimal", F(5))),
        ([Row({0: F(1)}, "<=", F(3))], {0: F(-1)}, ("unbounded", None)),
        ([Row({0: F(1)}, "<=", F(3)), Row({0: F(-1)}, "<=", F(-4))], {0: F(1)}, ("infeasible", None)),
        ([Row({0: F(1), 1: F(1)}, "=", F(3)), Row({0: F(1)}, "<=", F(2)), Row({1: F(1)}, "<=", F(2))],
         {0: F(1), 1: F(-1)}, ("optimal", F(1))),
    ],
)
def test_maximize(rows, objective, expected):
    status, point, value = maximize(rows, objective)
    assert (status, value) == expected
    if status == "optimal":
        assert check_point(rows, point)


@st.composite
def large_systems(draw):
    """Chains like path systems: many columns, equalities and strict rows (HiGHS proposes)."""
    n = draw(st.integers(3, 8))
    rows = []
    for _ in range(draw(st.integers(40, 60))):
        support = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3, unique=True))
        coeffs = {j: F(draw(st.integers(-3, 3))) for j in support}
        rows.append(Row({j: c for j, c in coeffs.items() if c}, draw(st.sampled_from(["<=", "<=", "<", "="])),
                        F(draw(st.integers(-6, 12)), draw(st.integers(1, 3)))))
    return n, rows


@settings(max_examples=60, deadline=None)
@given(large_systems())
def test_highs_front_agrees_with_the_exact_simplex_and_is_certified(case):
    from gnc.backends.reach.floatlp import FloatLP

    n, rows = case
    front = FloatLP()
    fast = front.feasible(rows)
    assert fast.feasible == feasible(rows).feasible
    if fast.feasible:
        assert check_point(rows, fast.point)
    else:
        assert check_certificate(rows, fast.certificate)
