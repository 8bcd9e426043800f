"""``polyhedra.covered_by``: is a polyhedron inside a union of polyhedra (the exact test that stops
the search once every admitted parameter valuation is unsafe)?  Against a grid that decides it."""

from __future__ import annotations

from fractions import Fraction
from itertools import product as cartesian

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("ppl")

from gnc.backends.reach.polyhedra import covered_by  # noqa: E402


def _box(bounds):
    """An NNC box in 2-D: per axis (lo, lo_strict, hi, hi_strict), integer bounds."""
    from ppl import NNC_Polyhedron, Variable

    P = NNC_Polyhedron(2, "universe")
    for i, (lo, ls, hi, hs) in enumerate(bounds):
        v = Variable(i)
        P.add_constraint(v > lo if ls else v >= lo)
        P.add_constraint(v < hi if hs else v <= hi)
    return P


def _inside(point, bounds) -> bool:
    for x, (lo, ls, hi, hs) in zip(point, bounds):
        if (x <= lo if ls else x < lo) or (x >= hi if hs else x > hi):
            return False
    return True


interval = st.tuples(st.integers(0, 4), st.booleans(), st.integers(0, 4), st.booleans())
box = st.tuples(interval, interval)

# integer bounds: the points k and k + 1/2 represent every cell of the arrangement
GRID = [Fraction(k, 2) for k in range(-1, 11)]


@settings(max_examples=150, deadline=None)
@given(box, st.lists(box, max_size=4))
def test_covered_by_agrees_with_the_grid(target, pieces):
    expected = all(any(_inside(p, b) for b in pieces) for p in cartesian(GRID, GRID) if _inside(p, target))
    assert covered_by(_box(target), [_box(b) for b in pieces]) == expected


def test_covered_by_examples():
    whole = _box(((0, False, 4, False), (0, False, 4, False)))
    left = _box(((0, False, 2, False), (0, False, 4, False)))
    right_open = _box(((2, True, 4, False), (0, False, 4, False)))
    right = _box(((2, False, 4, False), (0, False, 4, False)))
    assert covered_by(whole, [left, right_open]) and covered_by(whole, [right, left])
    assert not covered_by(whole, [_box(((0, False, 2, True), (0, False, 4, False))), right_open])  # x = 2 missing
    assert not covered_by(whole, [])
