"""The fixpoint engine's fast paths agree exactly with the general constructions they replace."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("ppl")

from gnc.backends.reach import polyhedra  # noqa: E402
from gnc.ir.automaton import LinExpr  # noqa: E402

NAMES = ("x", "y", "k")
INDEX = {n: i for i, n in enumerate(NAMES)}

small = st.integers(-3, 3)
rows = st.lists(st.tuples(small, small, st.integers(-6, 6), st.sampled_from(["<=", "<", "="])),
                min_size=0, max_size=4)


def _poly(cons, k0):
    """A polyhedron over (x, y, k) with the discrete-like ``k`` fixed at ``k0``."""
    from ppl import Variable

    x, y, k = (Variable(i) for i in range(3))
    P = polyhedra.polyhedron(3, ())
    for a, b, c, rel in cons:
        e = a * x + b * y + c
        P.add_constraint(e <= 0 if rel == "<=" else (e < 0 if rel == "<" else e == 0))
    P.add_constraint(k == k0)
    return P


@settings(max_examples=60, deadline=None)
@given(rows, st.integers(-2, 2), st.integers(-2, 2), st.integers(1, 3), small, small,
       st.booleans(), st.booleans())
def test_native_reset_image_equals_generator_image(cons, k0, knew, den, a, c, move_x, use_fixed):
    P = _poly(cons, k0)
    resets = [("k", LinExpr.of({}, Fraction(knew, den)))]
    if move_x:  # x := a*y + x + c, an integer map reading the reset variable itself
        resets.append(("x", LinExpr.of({"x": 1, "y": a}, Fraction(c))))
    resets.sort()
    fixed = {"k": Fraction(k0)} if use_fixed else {}
    fast = polyhedra.native_affine_image(P, resets, INDEX, fixed)
    assert fast is not None
    slow = polyhedra.generator_affine_image(P, resets, INDEX, 3)
    assert fast == slow


def test_native_reset_declines_chained_and_rational_maps():
    P = _poly([(1, 0, -1, "<=")], 0)
    chained = [("x", LinExpr.of({"y": 1}, Fraction(0))), ("y", LinExpr.of({"x": 1}, Fraction(0)))]
    assert polyhedra.native_affine_image(P, chained, INDEX, {}) is None
    rational = [("x", LinExpr.of({"y": Fraction(1, 2)}, Fraction(0)))]
    assert polyhedra.native_affine_image(P, rational, INDEX, {}) is None
    # ... and the general path still computes the simultaneous swap exactly
    assert polyhedra.affine_image(P, chained, INDEX, 3) == polyhedra.generator_affine_image(P, chained, INDEX, 3)


def _generator_box(P):
    """The bounding box of ``P``'s closure read off its generators (the reference)."""
    from fractions import Fraction as F

    inf = float("inf")
    d = P.space_dimension()
    lo, hi = [inf] * d, [-inf] * d
    for g in P.minimized_generators():
        c = g.coefficients()
        if g.is_point() or g.is_closure_point():
            for i in range(d):
                v = float(F(int(c[i]), int(g.divisor())))
                lo[i], hi[i] = min(lo[i], v), max(hi[i], v)
        else:
            for i in range(d):
                if c[i] > 0 or (g.is_line() and c[i] != 0):
                    hi[i] = inf
                if c[i] < 0 or (g.is_line() and c[i] != 0):
                    lo[i] = -inf
    return tuple(lo), tuple(hi)


@settings(max_examples=60, deadline=None)
@given(rows, rows, st.integers(-2, 2))
def test_bounding_box_is_the_closure_box_and_a_sound_prefilter(cons, more, k0):
    P = _poly(cons, k0)
    Q = _poly(cons + more, k0)  # Q <= P
    assert polyhedra.bounding_box(P) == _generator_box(P)
    if not Q.is_empty():
        assert polyhedra.box_within(polyhedra.bounding_box(Q), polyhedra.bounding_box(P))
