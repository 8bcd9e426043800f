"""The front end on small programs: parse, resolve, schedule, restrictions (exact expectations)."""

from fractions import Fraction

import pytest

from gnc.diagnostics import GncError
from gnc.ir import goalnet as ir
from gnc.pipeline import analyse_text

HEADER = """
type Health = levels FAILED < POOR < FAIR < GOOD
state position : controllable vector(x, y) speed in [1/10, 1] initially (0, 0)
state health : uncontrollable Health initially GOOD
site a = (1, 0)
site b = (2, 0)
site c = (3, 0)
"""


def codes(text: str) -> list[str]:
    with pytest.raises(GncError) as info:
        analyse_text(HEADER + text, "t.gn")
    return [d.code for d in info.value.diagnostics]


def test_paper_mission_groups_match_fig6():
    from pathlib import Path

    report = analyse_text(Path("examples/two_sites.gn").read_text(), "examples/two_sites.gn")
    groups = [set(g.goals) for g in report.schedule.groups]
    assert groups[0] == {"BeAt1or2", "GetToC1", "GetToC1.during", "GetToP1.before"}
    assert {"GetToP1", "GetToP2", "GetToC2"} <= groups[1]
    assert report.schedule.contexts["GetToP2"][0].tactic == 2
    assert report.network.states["position"].speed == (Fraction(1, 10), Fraction(1))


def test_decimal_literals_are_exact():
    report = analyse_text(HEADER + "goal G : achieve position at a within 0.3\n", "t.gn")
    assert report.network.goals["G"].constraint.corridor == Fraction(3, 10)


def test_before_goal_spans_the_preceding_sibling():
    report = analyse_text(HEADER + """
goal Root : maintain position on route elaborates A then B then C
goal A : achieve position at a
goal B : achieve position at b
goal C : achieve position at c before health == GOOD
""", "t.gn")
    s = report.schedule
    before = "C.before"
    assert s.start(before) == s.start("B") and s.end(before) == s.start("C")


def test_before_goal_of_first_goal_is_an_instant():
    report = analyse_text(HEADER + "goal A : achieve position at a before health == GOOD\n", "t.gn")
    assert report.schedule.start("A.before") == report.schedule.end("A.before")
    assert report.schedule.instants


def test_timed_goals_order_points_through_durations():
    report = analyse_text(HEADER + """
goal Drive : achieve position at a duration [0, 5]
goal Wait : maintain health >= POOR duration [3, 8]
goal Both : maintain position on route elaborates Drive with Wait
""", "t.gn")
    # The two goals share start and end (parallel): the durations must intersect.
    assert report.valid


def test_non_unique_ordering_is_reported():
    assert codes("""
goal A : maintain health >= POOR
goal B : maintain health >= FAILED
goal C : maintain position where x <= 10
goal D : maintain position where x <= 11
goal Root : maintain health >= FAILED elaborates (A then B) with (C then D)
""") == ["GN202"]


def test_inconsistent_durations():
    assert codes("""
goal A : achieve position at a duration [5, 6]
goal B : maintain health >= POOR duration [1, 2]
goal Root : maintain position on route elaborates A with B
""") == ["GN201"]


def test_splitability_violation():
    assert codes("""
goal Outer : achieve position elaborates A then B
goal A : achieve position at a
goal B : achieve position at b
""") == ["GN210"]


def test_alternative_tactics_need_no_order_between_their_time_points():
    """end(A) (tactic 1) and end(C), end(D) (tactic 2) never occur in one run: no GN202 between
    them, and tactic 1's point does not split tactic 2's goals (no GN210)."""
    report = analyse_text(HEADER + """
goal Root : maintain position on route elaborates Pick
goal Pick : maintain position on route
    tactic A then B when health == GOOD
    tactic C then D then E
goal A : achieve position at a
goal B : achieve position at b
goal C : achieve position at b
goal D : maintain position where x >= 1 and x <= 3
    duration [1, 2]
goal E : achieve position at c
""", "t.gn")
    assert report.valid
    rank = report.schedule.rank
    assert rank[ir.TimePoint("end", "A")] not in {rank[ir.TimePoint("end", g)] for g in "CD"}


def test_time_points_of_one_tactic_are_still_ordered_across_the_other_tactics_points():
    """Inside tactic 1, (A then B) with (C then D) leaves end(A) and end(C) unordered: GN202, even
    though tactic 2's points may fall between them in the order tried."""
    assert "GN202" in codes("""
goal Pick : maintain position on route
    tactic (A then B) with (C then D)
    tactic E then F
goal A : achieve position at a
goal B : achieve position at b
goal C : maintain health >= POOR duration [1, 5]
goal D : maintain health >= POOR duration [1, 5]
goal E : achieve position at b
goal F : achieve position at c
""")


def test_a_tactic_still_cannot_split_a_goal_it_runs_with():
    """Only the points of an alternative tactic are exempt: Pick's own achieve goal is split."""
    assert codes("""
goal Pick : achieve position
    tactic A then B
    tactic C
goal A : achieve position at a
goal B : achieve position at b
goal C : achieve position at c
""") == ["GN210"]


def test_level_mergeability():
    assert codes("""
goal A : achieve position at a during health == GOOD
goal Keep : maintain health <= FAIR
goal Root : maintain position on route elaborates A with Keep
""") == ["GN220"]


def test_alternative_tactics_are_not_merged():
    report = analyse_text(HEADER + """
goal Pick : achieve position tactic A tactic B
goal A : achieve position at a during health == GOOD
goal B : achieve position at b during health <= FAIR
""", "t.gn")
    assert report.valid


def test_continuous_mergeability_uses_exact_witness():
    report = analyse_text(HEADER + """
goal Fence : maintain position where x <= 3 and y >= -1
goal A : achieve position at c
goal Root : maintain position on route elaborates A with Fence
""", "t.gn")
    assert report.valid
    assert codes("""
goal Fence : maintain position where x <= 2
goal A : achieve position at c
goal Root : maintain position on route elaborates A with Fence
""") == ["GN221"]


def test_names_and_types_all_reported_at_once():
    assert codes("""
goal A : achieve postion at a
goal B : achieve position at d
goal C : maintain health >= BLUE
goal D : maintain health >= FAIR elaborates Missing
""") == ["GN124", "GN120", "GN151", "GN125"]


def test_a_goal_with_an_error_is_still_declared_for_timing_constraints():
    """A timing constraint on a goal whose own declaration failed reports only that failure, not
    a second, wrong 'unknown goal'; a goal that is really unknown still is GN125."""
    assert codes("""
goal A : achieve position at a within -1
goal Root : maintain position on route elaborates A
timing start(A) -> end(A) in [0, 10]
""") == ["GN152"]
    assert codes("""
goal A : achieve position at a
goal Root : maintain position on route elaborates A
timing start(A) -> end(Nope) in [0, 10]
""") == ["GN125"]


def test_elaboration_cycle_and_double_use():
    assert codes("""
goal A : maintain position on route elaborates B
goal B : maintain position on route elaborates A
""") == ["GN127"]
    assert codes("""
goal A : maintain position on route elaborates C
goal B : maintain position on route elaborates C
goal C : achieve position at a
""") == ["GN126"]


def test_degradation_must_lower_level():
    assert codes("""
verify
    param alpha
    health degrades POOR -> GOOD at s >= alpha, ds in [0, 1], s = 0 initially
""") == ["GN181"]


def test_linear_only():
    assert codes("goal A : maintain position where x * y <= 1\n") == ["GN173"]


def test_unsafe_sets_resolve_goals_and_clocks():
    report = analyse_text(HEADER + """
goal A : achieve position at a
verify
    param alpha in [0, 10]
    health degrades GOOD -> FAIR at s >= alpha, ds in [0, 1], s = 0 initially
    unsafe late : active(A) and s >= 2 and health == FAIR
""", "t.gn")
    unsafe = report.network.verify.unsafe[0]
    assert unsafe.name == "late"
    assert isinstance(unsafe.when, ir.AllOf)
    assert report.network.verify.params[0].hi == 10
