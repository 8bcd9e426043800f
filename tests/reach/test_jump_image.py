"""The jump operator's shortcuts change no successor, and the HY203 filter drops no real hit.

* :func:`gnc.backends.reach.search.jump_image` applies the guard constraints that mention no
  assigned variable after the reset and shares reset images between the jumps of one source
  polyhedron; :func:`~gnc.backends.reach.search.moves_possible` prunes a joint jump when one
  mover's own guard is disjoint from the source.  Both must give exactly the naive image
  ``(f(P & G)) & I'`` (guard, simultaneous reset, target invariant), jump by jump.
* :func:`gnc.backends.reach.vacuity._may_reach` keeps every unsafe disjunct that a path
  exploration of the model reaches (it only drops what the over-approximation proves unreachable).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

pytest.importorskip("ppl")

sys.path.insert(0, str(Path(__file__).parent))
from automata_gen import small_systems  # noqa: E402

from gnc.backends.reach.paths import Limits, PathEngine  # noqa: E402
from gnc.backends.reach.polyhedra import affine_image, constraints_to_ppl, intersect, polyhedron  # noqa: E402
from gnc.backends.reach.search import Product, Search, jump_image, moves_possible, time_pieces  # noqa: E402
from gnc.backends.reach.vacuity import _may_reach, offer_everything  # noqa: E402

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _naive(P, jump, product):
    G = polyhedron(product.space.dim, constraints_to_ppl(jump.guard, product.index))
    image = affine_image(intersect(P, G), jump.resets, product.index, product.space.dim)
    return intersect(image, product.data(jump.target).invariant)


def _sources(system, product, search, depth=2):
    """Some reachable polyhedra: the initial time pieces and their successors' (a few levels)."""
    out = []
    for d in system.initial.disjuncts:
        init = polyhedron(product.space.dim, constraints_to_ppl(d.constraints, product.index))
        for locs in product.all_tuples(d):
            P = intersect(init, product.data(tuple(locs)).invariant)
            if not P.is_empty():
                out += [(tuple(locs), piece) for _, piece in time_pieces(P, product.data(tuple(locs)),
                                                                         product.index, product.space.dim)]
    frontier = list(out)
    for _ in range(depth):
        nxt = []
        for locs, P in frontier:
            for jump in product.data(locs).jumps:
                if not jump.consistent:
                    continue
                Q = _naive(P, jump, product)
                if not Q.is_empty():
                    data = product.data(jump.target)
                    nxt += [(jump.target, piece) for _, piece in time_pieces(Q, data, product.index,
                                                                             product.space.dim)]
        out += nxt[:12]
        frontier = nxt[:12]
    return out


@SETTINGS
@given(small_systems())
def test_jump_image_and_its_pruning_are_the_naive_image(system):
    product = Product(system)
    search = Search(product, discrete_dims=tuple(i for i, k in enumerate(product.space.kinds) if k == "discrete"))
    for locs, P in _sources(system, product, search):
        guards: dict = {}
        images: dict = {}
        guard_ok: dict = {}
        for jump in product.data(locs).jumps:
            if not jump.consistent:
                continue
            naive = _naive(P, jump, product)
            if not moves_possible(P, jump, guard_ok, product, product.data(locs).shared_edges):
                assert naive.is_empty()
                continue
            assert jump_image(P, jump, guards, product, product.space.dim, {}, images) == naive
            assert jump_image(P, jump, {}, product, product.space.dim, {}) == naive


@SETTINGS
@given(small_systems())
def test_the_hy203_filter_keeps_every_disjunct_a_path_reaches(system):
    opened = offer_everything(system)
    limits = Limits(max_states=60, timeout=5.0)
    outcome = PathEngine(opened, limits).explore(stop_at_first=False, watch_blocking=False)
    reached = {h.disjunct for h in outcome.hits}
    kept = set(_may_reach(opened, list(range(len(system.unsafe.disjuncts))), limits))
    assert reached <= kept
