"""The two engines agree on generated automata; counterexamples replay; simulations stay inside.

* verdicts (on acyclic products, which the path engine enumerates to the end; cyclic ones are
  left to the fixpoint-only properties below): where both engines conclude, they say the same; where one finds an (exactly replayed)
  counterexample, the other never says *safe*;
* the unsafe parameter regions of the two engines contain the same sampled parameter points;
* every counterexample of either engine replays exactly (the shared replay and the fixpoint's own);
* random simulations (an independent sampler of the IR semantics) never visit a state outside the
  fixpoint's reached set, and never reach the unsafe region of a model called *safe*.
"""

from __future__ import annotations

from fractions import Fraction

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("ppl")

sys.path.insert(0, str(Path(__file__).parent))  # the generator module beside this file (importlib mode)
from automata_gen import in_unsafe, simulate, small_systems  # noqa: E402

from gnc.backends.reach import fixpoint  # noqa: E402
from gnc.backends.reach.paths import Limits  # noqa: E402
from gnc.backends.reach.paths import check as paths_check  # noqa: E402
from gnc.backends.reach.replay import replay  # noqa: E402

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
BOUND = 400


def _both(system):
    a = paths_check(system, Limits(max_states=BOUND, timeout=2.0), vacuity=False)
    b = fixpoint.check(system, max_states=BOUND, timeout=2.0)
    return a, b


@SETTINGS
@given(small_systems(acyclic=True))
def test_engines_agree_on_verdicts(system):
    assert not system.validate()
    a, b = _both(system)
    if "inconclusive" not in (a.verdict, b.verdict):
        assert a.verdict == b.verdict, (a.verdict, b.verdict, a.reason, b.reason)
    for r, other in ((a, b), (b, a)):
        if r.verdict == "unsafe":
            assert other.verdict != "safe"
            assert r.counterexample is not None
            assert replay(system, r.counterexample) == []


@SETTINGS
@given(small_systems(acyclic=True), st.integers(0, 2**32 - 1))
def test_unsafe_parameter_regions_agree(system, seed):
    if not system.parameters:
        return
    a, b = _both(system)
    if not (a.verdict != "inconclusive" and b.verdict != "inconclusive"
            and a.unsafe_parameters_complete and b.unsafe_parameters_complete):
        return
    rng = np.random.default_rng(seed)

    def member(region, point) -> bool:
        return any(all(c.holds(point) for c in conj) for conj in (region or ()))

    # p ranges over [0, 3] in the generated initial regions; sample there and on the grid of halves,
    # where the generated constants put the region boundaries.
    points = [Fraction(int(k), 2) for k in range(7)] + [Fraction(int(rng.integers(0, 300)), 100) for _ in range(10)]
    for p in points:
        assert member(a.unsafe_parameters, {"p": p}) == member(b.unsafe_parameters, {"p": p}), (
            p, a.unsafe_parameters, b.unsafe_parameters)


@SETTINGS
@given(small_systems())
def test_fixpoint_witnesses_replay_both_ways(system):
    out = fixpoint.explore(system, max_states=BOUND, timeout=5.0)
    if out.witness is None:
        return
    assert fixpoint.replay(system, out.witness) == []
    res = fixpoint.check(system, max_states=BOUND, timeout=5.0)
    assert replay(system, res.counterexample) == []


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_systems(), st.integers(0, 2**32 - 1))
def test_simulations_stay_in_the_reached_set(system, seed):
    out = fixpoint.explore(system, max_states=BOUND, timeout=5.0, keep_reach=True)
    if not out.complete:
        return
    rng = np.random.default_rng(seed)
    for _ in range(8):
        for visit in simulate(system, rng):
            assert out.reach_contains(visit.locs, visit.values), (visit, out.verdict)
            if in_unsafe(system, visit):
                assert out.verdict == "unsafe"


def test_generated_systems_are_mostly_decided():
    """Guard against a vacuous agreement test: most generated systems get a verdict from both."""
    decided = total = 0
    unsafe = 0

    @settings(max_examples=30, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
    @given(small_systems(acyclic=True))
    def count(system):
        nonlocal decided, total, unsafe
        a, b = _both(system)
        total += 1
        decided += a.verdict != "inconclusive" and b.verdict != "inconclusive"
        unsafe += b.verdict == "unsafe"

    count()
    assert total >= 20
    assert decided >= 3 * total // 4, (decided, total)
    assert 0 < unsafe < total, (unsafe, total)
