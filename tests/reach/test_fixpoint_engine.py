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


# A thermostat whose clock t never stops: its exact reach set is infinite (every cycle a new t
# range), so completing the unsafe parameter region can never finish.  The witness (x above 24
# once h > 24) is found after two states.
THERMOSTAT = """
var x, t: analog; h: parameter;
automaton therm
synclabs: ;
initially off & x = 20;
loc off: while x >= 18 wait {{dx in [-2, -1], dt = 1}}
  when x <= 19 goto on;
loc on: while x <= h wait {{dx in [1, 3], dt = 1}}
  when x >= 21 goto off;
end
var init_reg, bad: region;
init_reg := loc[therm] = off & x = 20 & t = 0 & {h};
bad := x > {bad};
if empty(reach forward from init_reg endreach & bad) then prints "safe"; endif;
"""


def test_the_search_stops_when_every_admitted_parameter_valuation_is_unsafe():
    # h is a parameter with one admitted value: the first hit's region is all of it, complete
    system = read_hytech(THERMOSTAT.format(h="h = 23", bad="22"))
    res = fixpoint.check(system, max_states=5000)
    assert res.verdict == "unsafe" and replay(system, res.counterexample) == []
    assert res.unsafe_parameters_complete
    assert res.stats.symbolic_states < 10
    assert [[str(c) for c in cj] for cj in res.unsafe_parameters] == [["h = 23"]]
    # two pieces that only together cover the admitted [21, 25]: complete too
    text = THERMOSTAT.format(h="h >= 21 & h <= 25", bad="30").replace(
        "bad := x > 30;", "bad := loc[therm] = off & h <= 23 | loc[therm] = on & h >= 23;")
    system = read_hytech(text)
    res = fixpoint.check(system, max_states=5000)
    assert res.verdict == "unsafe" and res.unsafe_parameters_complete and res.stats.symbolic_states < 10
    assert len(res.unsafe_parameters) == 2


def test_an_infinite_reach_set_answers_unsafe_with_a_region_marked_incomplete():
    system = read_hytech(THERMOSTAT.format(h="h >= 21 & h <= 25", bad="24"))
    res = fixpoint.check(system)
    assert res.verdict == "unsafe" and replay(system, res.counterexample) == []
    assert not res.unsafe_parameters_complete
    assert "after the first witness" in res.reason and "--complete-region" in res.reason
    from gnc.backends.reach.search import REGION_EXTRA, REGION_FACTOR

    assert res.stats.symbolic_states <= REGION_FACTOR * 10 + REGION_EXTRA
    assert [[str(c) for c in cj] for cj in res.unsafe_parameters] == [["25 >= h", "h > 24"]]
    # without the region's budget the search runs to --max-states
    res = fixpoint.check(system, max_states=1500, region_budget=False)
    assert res.verdict == "unsafe" and not res.unsafe_parameters_complete
    assert res.stats.symbolic_states == 1500 and "1500 symbolic states" in res.reason
