"""The two-phase decision (convex-hull over-approximation, then the exact fixpoint where needed).

* the over-approximation contains every state a random simulation visits (it is one);
* two-phase and exact-only answers are identical: verdict, counterexample (the restricted exact
  search computes the same states in the relevant location tuples) and unsafe parameter region;
* *safe* from phase 1 is never contradicted by an exactly replayed run;
* on the leaking gas burner the widened hull proves the classic inductive invariant.
"""

from __future__ import annotations

import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("ppl")

sys.path.insert(0, str(Path(__file__).parent))
from automata_gen import in_unsafe, simulate, small_systems  # noqa: E402

from gnc.backends.reach import concretise, fixpoint, polyhedra, search  # noqa: E402
from gnc.backends.reach.overapprox import overapproximate  # noqa: E402
from gnc.backends.reach.replay import replay  # noqa: E402
from gnc.parser.hytech import read_hytech, read_hytech_file  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
BOUND = 400


def _phase1(system, closed=False):
    product = search.Product(system)
    passed = search.Search(product, discrete_dims=tuple(
        i for i, k in enumerate(product.space.kinds) if k == "discrete"))
    return product, overapproximate(system, product, passed, search.Targets(product, system), 2000, None,
                                    closed=closed)


def _point(product, values, closed=False):
    from math import lcm

    from ppl import Generator_System, Linear_Expression, Variable, point

    m = 1
    for v in values.values():
        m = lcm(m, v.denominator)
    expr = Linear_Expression(0)
    for i, n in enumerate(product.space.names):
        expr += int(values[n] * m) * Variable(i)
    gs = Generator_System()
    gs.insert(point(expr, m))
    if closed:
        from ppl import C_Polyhedron

        return polyhedra.from_generators(gs, product.space.dim, C_Polyhedron)
    return polyhedra.from_generators(gs, product.space.dim)


@SETTINGS
@given(small_systems(), st.integers(0, 2**32 - 1), st.booleans())
def test_the_hull_contains_every_simulated_state(system, seed, closed):
    """Both variants of phase 1, NNC and closed (:class:`~.overapprox.ClosedView`), contain every run."""
    product, hull = _phase1(system, closed)
    if not hull.complete:
        return
    rng = np.random.default_rng(seed)
    for _ in range(6):
        for visit in simulate(system, rng):
            pt = _point(product, visit.values, closed)
            assert any(locs == visit.locs and H.contains(pt) for (locs, _), H in hull.polyhedra.items()), visit
            if in_unsafe(system, visit):
                assert not hull.safe


@SETTINGS
@given(small_systems())
def test_two_phase_answers_exactly_as_the_exact_fixpoint(system):
    exact = fixpoint.check(system, max_states=BOUND, timeout=5.0, two_phase=False)
    both = fixpoint.check(system, max_states=BOUND, timeout=5.0)
    phase = dict(both.stats.extra)["phase"]
    assert phase in fixpoint.PHASES
    if phase == "over-approximation":
        assert both.verdict == "safe"
        assert exact.verdict != "unsafe"
        assert both.unsafe_parameters == (() if system.parameters else None)
        return
    if exact.verdict == "inconclusive" or both.verdict == "inconclusive":
        return
    assert both.verdict == exact.verdict
    assert both.counterexample == exact.counterexample
    assert both.unsafe_parameters == exact.unsafe_parameters
    if both.counterexample is not None:
        assert replay(system, both.counterexample) == []


def _restricted_on_the_way(system, pops) -> bool:
    """:meth:`~.search.Exploration.restrict` after ``pops`` states of the unrestricted search gives
    what a search restricted from the start gives: the same states in the same order, hits and
    witness (what :func:`~.fixpoint.decide` relies on when phase 1 ends while the search runs; a
    model without parameters).  Returns whether states outside the relevant tuples were stored
    before."""
    _, hull = _phase1(system)
    if not hull.complete or hull.safe or system.parameters:
        return False
    fresh = search.explore(system, max_states=BOUND, timeout=5.0, keep_reach=True, relevant=hull.relevant)
    run = search.Exploration(system, BOUND, 5.0, keep_reach=True)
    run.advance(pops=pops)
    restricted = not run.finished  # (else it is the exact engine's answer, which decide() returns)
    if restricted:
        run.restrict(hull.relevant)
    run.advance()
    late = run.outcome()
    if not (fresh.complete or fresh.witness) or not (late.complete or late.witness):
        return False  # a bound ended one of them
    assert late.verdict == fresh.verdict
    assert late.witness == fresh.witness
    assert late.reached_unsafe == fresh.reached_unsafe
    if restricted and late.witness is None:  # (a witness ends a search early)
        assert late.reach == fresh.reach
        assert late.stats.symbolic_states == fresh.stats.symbolic_states
    return restricted and run.discounted > 0


@SETTINGS
@given(small_systems(), st.integers(0, 30))
def test_a_search_restricted_on_the_way_computes_what_a_restricted_search_computes(system, pops):
    _restricted_on_the_way(system, pops)


def test_restricting_on_the_way_where_the_relevant_tuples_are_fewer():
    """A safe model whose hull meets the unsafe region, with tuples that cannot lead there: restrict
    after every number of states taken from the waiting list; the reached sets are equal state by
    state."""
    system = read_hytech_file(str(ROOT / "tests" / "data" / "hull_spurious.hy"))
    dropped = [_restricted_on_the_way(system, pops) for pops in range(8)]
    assert any(dropped)  # states outside the relevant tuples were stored, then skipped
    assert fixpoint.check(system).verdict == "safe"


@SETTINGS
@given(small_systems())
def test_a_closed_phase_one_proof_is_never_contradicted(system):
    _product, hull = _phase1(system, closed=True)
    if not (hull.complete and hull.safe):
        return
    exact = fixpoint.check(system, max_states=BOUND, timeout=5.0, two_phase=False)
    assert exact.verdict != "unsafe"


def test_closed_phase_one_answers_the_lowered_multi_fault_mission():
    from gnc.lowering.automata import lower
    from gnc.pipeline import analyse_file

    system = lower(analyse_file(ROOT / "examples" / "multi_fault.gn")).system
    assert fixpoint.closed_first(system)
    _product, hull = _phase1(system, closed=True)
    assert hull.complete and hull.safe
    assert not fixpoint.closed_first(read_hytech_file(str(ROOT / "examples" / "hytech" / "fischer_safe.hy")))


def test_phase_one_answers_the_shipped_safe_models():
    res = fixpoint.check(read_hytech_file(str(ROOT / "examples" / "hytech" / "fischer_safe.hy")))
    assert res.verdict == "safe" and dict(res.stats.extra)["phase"] == "over-approximation"
    res = fixpoint.check(read_hytech_file(str(ROOT / "examples" / "hytech" / "fischer_unsafe.hy")))
    assert res.verdict == "unsafe" and dict(res.stats.extra)["phase"] == "exact"
    assert replay(read_hytech_file(str(ROOT / "examples" / "hytech" / "fischer_unsafe.hy")), res.counterexample) == []


def test_widening_proves_the_gas_burner_invariant():
    system = read_hytech_file(str(ROOT / "examples" / "hytech" / "gas_burner.hy"))
    product, hull = _phase1(system)
    assert hull.complete and hull.safe and hull.widened > 0
    # the inductive invariant 31 y <= t + 30 holds in every bucket (after k leaks y <= k and
    # t >= y + 30 (k - 1)), which gives 20 y <= t once t >= 60
    from ppl import Variable

    y, t = (Variable(product.space.names.index(n)) for n in ("y", "t"))
    for H in hull.polyhedra.values():
        worst = H.maximize(31 * y - t)
        assert worst["bounded"] and Fraction(int(worst["sup_n"]), int(worst["sup_d"])) <= 30


def test_a_counting_loop_terminates_by_widening():
    text = """var n: discrete; x: clock;
automaton a
synclabs: ;
initially L & n = 0 & x = 0;
loc L: while x <= 1 wait {}
  when x = 1 do {n' = n + 1, x' = 0} goto L;
end
var init_reg, bad: region;
init_reg := loc[a] = L & n = 0 & x = 0;
bad := n < 0;
if empty(reach forward from init_reg endreach & bad) then prints "ok"; endif;
"""
    system = read_hytech(text, "count.hy")
    res = fixpoint.check(system, max_states=500)
    assert res.verdict == "safe" and dict(res.stats.extra)["phase"] == "over-approximation"
    assert fixpoint.check(system, max_states=500, two_phase=False).verdict == "inconclusive"


@SETTINGS
@given(small_systems())
def test_backward_concretisation_finds_a_replayed_run_wherever_the_global_lp_does(system):
    exact = fixpoint.explore(system, max_states=BOUND, timeout=5.0)
    if exact.witness is None:
        return
    old = concretise.GLOBAL_WITNESS_STEPS
    concretise.GLOBAL_WITNESS_STEPS = 0
    try:
        product = search.Product(system)
        calls = []
        real = concretise.concretise_backward

        def spy(*args):
            w = real(*args)
            calls.append(w)
            return w

        concretise.concretise_backward = spy
        try:
            out = fixpoint.explore(system, max_states=BOUND, timeout=5.0)
        finally:
            concretise.concretise_backward = real
    finally:
        concretise.GLOBAL_WITNESS_STEPS = old
    del product
    assert calls and calls[-1] is not None  # the step-by-step run exists whenever the global one does
    assert out.witness is not None and fixpoint.replay(system, out.witness) == []
    assert len(out.witness.steps) == len(exact.witness.steps)
