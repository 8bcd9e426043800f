"""Unit tests of the polyhedral fixpoint engine: exact time elapse, bounds, witnesses, blocking."""

from __future__ import annotations

from fractions import Fraction

import pytest

pytest.importorskip("ppl")

from gnc.backends.reach import fixpoint  # noqa: E402
from gnc.backends.reach.replay import replay  # noqa: E402
from gnc.parser.hytech import read_hytech  # noqa: E402

UNBOUNDED = """
var x: analog; c: clock;
automaton A
synclabs: ;
initially L & x = 0;
loc L: while True wait {{dx {rate}}}
end
var init_reg, bad: region;
init_reg := loc[A] = L & x = 0 & c = 0;
bad := loc[A] = L & {bad};
if empty(reach forward from init_reg endreach & bad) then prints "safe"; endif;
"""


@pytest.mark.parametrize("rate", [">= 1", "> 0"])
def test_no_displacement_without_time_for_unbounded_or_strict_rates(rate):
    # cone(R) from R's generators would contain the direction (1, 0) -- x moving while the clock
    # stands still -- which no run has: the engine must split zero and positive dwell exactly.
    system = read_hytech(UNBOUNDED.format(rate=rate, bad="x >= 1 & c = 0"))
    assert fixpoint.check(system).verdict == "safe"
    # ... while any positive time does reach it, with an exact witness
    system = read_hytech(UNBOUNDED.format(rate=rate, bad="x >= 1 & c <= 1/100 & c > 0"))
    res = fixpoint.check(system)
    assert res.verdict == "unsafe"
    assert replay(system, res.counterexample) == []
    step = res.counterexample.steps[-1]
    assert Fraction(0) < step.dwell <= Fraction(1, 100)


COUNTER = """
var x: clock; n: discrete;
automaton A
synclabs: ;
initially L & x = 0 & n = 0;
loc L: while x <= 1 wait {}
  when x = 1 do {x' = 0, n' = n + 1} goto L;
end
var init_reg, bad: region;
init_reg := loc[A] = L & x = 0 & n = 0;
bad := loc[A] = L & n < 0;
if empty(reach forward from init_reg endreach & bad) then prints "safe"; endif;
"""


def test_a_bound_gives_inconclusive_never_safe():
    # the exact fixpoint alone (the two-phase default proves this one safe by widening)
    system = read_hytech(COUNTER)
    res = fixpoint.check(system, max_states=50, two_phase=False)
    assert res.verdict == "inconclusive"
    assert "50" in res.reason
    res = fixpoint.check(system, max_states=10**9, timeout=0.2, two_phase=False)
    assert res.verdict == "inconclusive"
    assert "time" in res.reason


def test_a_reachable_counter_value_is_found_with_its_run():
    system = read_hytech(COUNTER.replace("n < 0", "n = 5 & x = 1/2"))
    res = fixpoint.check(system)
    assert res.verdict == "unsafe"
    assert replay(system, res.counterexample) == []
    assert len(res.counterexample.steps) == 6
    assert dict(res.counterexample.steps[-1].exit) == {"x": Fraction(1, 2), "n": Fraction(5)}


BLOCKING = """
var x: clock;
automaton A
synclabs: go;
initially A0;
loc A0: while True wait {}
  when x >= 1 sync go goto A1;
loc A1: while True wait {}
end
automaton B
synclabs: go;
initially B0;
loc B0: while True wait {}
  when True goto B1;
loc B1: while True wait {}
  {offer}
end
var init_reg, bad: region;
init_reg := loc[A] = A0 & loc[B] = B0 & x = 0;
bad := loc[A] = A1;
if empty(reach forward from init_reg endreach & bad) then prints "safe"; endif;
"""


def test_a_declared_label_not_offered_blocks_the_partner():
    blocked = read_hytech(BLOCKING.replace("{offer}", ""))
    assert fixpoint.check(blocked).verdict == "safe"
    offered = read_hytech(BLOCKING.replace("{offer}", "when True sync go goto B1;"))
    res = fixpoint.check(offered)
    assert res.verdict == "unsafe"
    jump = res.counterexample.steps[-2].jump
    assert jump.label == "go" and jump.automata == ("A", "B")


def test_parameter_region_is_exact_on_the_railroad():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "hytech" / "railroad_param.hy"
    system = read_hytech(path.read_text(), str(path))
    res = fixpoint.check(system)
    assert res.verdict == "unsafe" and res.unsafe_parameters_complete
    (conj,) = res.unsafe_parameters
    for alpha, unsafe in ((Fraction(49, 5), True), (Fraction(489, 50), False), (Fraction(10), True)):
        assert all(c.holds({"alpha": alpha}) for c in conj) == unsafe


TANKS = """
var x1, x2: analog; c: clock; d: parameter;
automaton pump
synclabs: ;
initially fill1 & x1 = 4 & x2 = 4;
loc fill1: while x2 >= 2 wait {dx1 = 2, dx2 = -2}
  when x2 = 2 do {c' = 0} goto sw2;
loc sw2: while c <= d wait {dx1 = 2, dx2 = -2}
  when c = d goto fill2;
loc fill2: while x1 >= 2 wait {dx1 = -1, dx2 = 1}
  when x1 = 2 do {c' = 0} goto sw1;
loc sw1: while c <= d wait {dx1 = -1, dx2 = 1}
  when c = d goto fill1;
end
var init_reg, final_reg, reached: region;
init_reg := loc[pump] = fill1 & x1 = 4 & x2 = 4 & c = 0 & d >= 0 & d <= 3;
final_reg := x1 < 0 | x2 < 0;
reached := reach forward from init_reg endreach;
if empty(reached & final_reg) then prints "safe"; else prints "unsafe"; endif;
"""


def test_parameter_region_constraints_are_reduced():
    """PPL keeps the strict ``2*d > 2`` of an NNC polyhedron unreduced; the region reads ``d > 1``
    (tank 2 falls at 2 from level 2 for the switching delay d)."""
    from gnc.ir.automaton import format_constraint

    res = fixpoint.check(read_hytech(TANKS))
    assert res.verdict == "unsafe" and res.unsafe_parameters_complete
    assert [sorted(format_constraint(c) for c in conj) for conj in res.unsafe_parameters] == [["3 >= d", "d > 1"]]
