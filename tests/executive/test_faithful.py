"""Faithful lowering, or a refusal: for each class of construct the model once got wrong, a mission
whose verdict (``gnc check``) and flight (``gnc run``) must agree with what the mission means."""

from __future__ import annotations

from pathlib import Path

import pytest

from gnc.backends.reach.policy import Budget, decide
from gnc.diagnostics import GncError
from gnc.lowering.automata import LoweringError, lower
from gnc.pipeline import analyse_text
from gnc.runtime.faults import Injection
from gnc.runtime.executive import COMPLETED, SAFED, prepare

from .conformance import model_path

ROOT = Path(__file__).resolve().parents[2]


def report_of(text: str):
    return analyse_text("use rover\n" + text, str(ROOT / "examples" / "faithful.gn"))


def check(text: str) -> tuple[str, str | None]:
    """The verdict and the reason of the region a counterexample reaches."""
    lowered = lower(report_of(text))
    result = decide(lowered.system, "fixpoint", Budget(timeout=60))
    reason = lowered.unsafe_reasons[result.counterexample.unsafe_disjunct] if result.counterexample else None
    return result.verdict, reason


def fly(text: str, injections=(), seed: int = 0):
    report = report_of(text)
    result = prepare(report).fly([Injection(*i) for i in injections], seed=seed)
    model_path(report, lower(report), result)  # and it is a path of the model
    return result


DWELL_MISSES = """site c1 = (6, 0)
goal Tour : maintain position on route
    elaborates ToC1 then Dwell
goal ToC1 : achieve position at c1 within 0.5
goal Dwell : maintain position where x >= 7 and x <= 9 and y >= -1 and y <= 1
    duration [5, 10]
"""


def test_a_where_region_that_misses_the_site_is_unsafe_and_safes_in_flight():
    verdict, reason = check(DWELL_MISSES)
    assert verdict == "unsafe" and "leaves the region of Dwell" in reason
    r = fly(DWELL_MISSES)
    assert r.outcome == SAFED and r.safed_by == "Dwell" and "at its start" in r.reason


GEOFENCE = """site c1 = (6, 0)
goal ToC1 : achieve position at c1 within 0.5
    during position.x >= 1
"""


def test_a_continuous_during_that_excludes_the_start_is_a_violation():
    verdict, reason = check(GEOFENCE)
    assert verdict == "unsafe" and "leaves the region of ToC1" in reason
    r = fly(GEOFENCE)
    assert r.outcome == SAFED and r.t_fail == 0.0


HOLD = """site c1 = (6, 0)
goal Tour : maintain position on route
    elaborates ToC1 then Back
goal ToC1 : achieve position at c1 within 0.5
    duration [80, 200]
goal Back : achieve position at (0, 0) within 0.5
verify
    unsafe home_again : active(Back) and position.x <= 1
"""


def test_holding_at_a_reached_target_until_the_lower_bound():
    """Formerly the model time-locked on arrival (speed >= 1/10 forces motion) and every run died:
    a vacuous safe.  Now it holds at c1 until 80 s, then drives back and reaches the unsafe set."""
    lowered = lower(report_of(HOLD))
    assert "ToC1_Hold" in lowered.holds
    verdict, reason = check(HOLD)
    assert verdict == "unsafe" and "home_again" in reason
    r = fly(HOLD)
    assert r.outcome == COMPLETED and r.t_end >= 80.0


DEADLINE = """site c1 = (6, 0)
site c2 = (6, 6)
goal Tour : maintain position on route
    elaborates A then B
goal A : achieve position at c1 within 0.5
goal B : achieve position at c2 within 0.5
timing start(A) -> end(B) in [0, {hi}]
"""


@pytest.mark.parametrize("hi,want", [(60, "unsafe"), (120, "safe")])
def test_a_mission_deadline_over_a_sequence_is_enforced(hi, want):
    verdict, reason = check(DEADLINE.format(hi=hi))
    assert verdict == want
    if want == "unsafe":
        assert "timing constraint" in reason


def test_the_executive_safes_when_a_deadline_is_missed():
    r = fly(DEADLINE.format(hi=15))  # the rover cruises at 0.5 m/s: 12 m take more than 15 s
    assert r.outcome == SAFED and "missed" in r.reason and r.t_fail == pytest.approx(15.0, abs=0.11)
    assert fly(DEADLINE.format(hi=120)).outcome == COMPLETED


def test_a_timing_lower_bound_holds_the_boundary():
    text = DEADLINE.format(hi=200).replace("in [0, 200]", "in [40, 200]")
    r = fly(text)
    assert r.outcome == COMPLETED and r.t_end >= 40.0
    assert check(text)[0] == "safe"


INCLUSIVE = """site c1 = (8, 0)
goal A : achieve position at c1 within 0.5
    duration [0, {ub}]
"""


def test_a_duration_bound_met_exactly_is_not_a_timeout():
    assert check(INCLUSIVE.format(ub=80))[0] == "safe"  # slowest arrival: 8 m at 1/10 m/s = 80 s
    verdict, reason = check(INCLUSIVE.format(ub=79))
    assert verdict == "unsafe" and "A times out" in reason


def test_a_timeout_without_a_degradation_model_is_unsafe():
    """No 'verify' degradation model: nothing justifies safing, so the slow run's timeout is unsafe
    (formerly: 0 unsafe regions and a safe verdict while 'gnc run' safed it with every sensor healthy)."""
    text = INCLUSIVE.format(ub=60)
    verdict, reason = check(text)
    assert verdict == "unsafe" and "times out" in reason
    assert any("no fault justified safing" in r for r in lower(report_of(text)).unsafe_reasons)


UNRELATED = """site c1 = (10, 0)
goal A : achieve position at c1 within 0.5
    duration [0, 60]
    during gps_health >= FAIR
verify
    gps_health degrades anytime
    odometry_health degrades GOOD -> FAIR at s >= 5,
        ds in [1, 1],
        s = 0 initially
"""


def test_a_degradation_no_failed_goal_reads_does_not_justify_safing():
    """The odometry step at t = 5 used to 'justify' a gps-only mission's timeout at 60 s."""
    verdict, reason = check(UNRELATED)
    assert verdict == "unsafe" and "A times out" in reason


REVERSED = """site c1 = (6, 0)
state sh : dependent Health =
    GOOD if gps_health == GOOD
    POOR otherwise
goal A : achieve position at c1 within 0.5
    during sh == GOOD
verify
    param alpha in [10, 20]
    param beta in [0, 5]
    gps_health degrades GOOD -> FAIR at s >= alpha,
        FAIR -> POOR at s >= beta,
        ds in [0, 1],
        s = 0 initially
"""


def test_thresholds_that_cannot_be_ordered_are_refused_not_vacuously_safe():
    with pytest.raises(LoweringError) as err:
        lower(report_of(REVERSED))
    assert err.value.diagnostics[0].code == "GN306" and "empty" in err.value.diagnostics[0].message


TIP = """site c1 = (6, 0)
state arm : controllable real rate in [1/10, 1/2] initially 0
state tip : dependent real = arm + 1/2
goal Tour : maintain position on route
    elaborates (A with Reach)
goal A : achieve position at c1 within 0.5
goal Reach : achieve arm at 2 tolerance 1/10
verify
    unsafe too_far : tip >= {limit}
"""


@pytest.mark.parametrize("limit,want", [("3", "safe"), ("5/2", "unsafe")])
def test_a_continuous_dependent_variable_in_an_unsafe_set(limit, want):
    assert check(TIP.format(limit=limit))[0] == want  # formerly: internal error (ill-formed system)


def test_a_verification_parameter_in_a_where_region_is_lowered_and_refused_in_flight():
    text = """site c1 = (6, 0)
goal Tour : maintain position on route
    elaborates A then Dwell
goal A : achieve position at c1 within 0.5
goal Dwell : maintain position where x <= lim
    duration [1, 2]
verify
    param lim in [5, 10]
"""
    assert check(text)[0] == "unsafe"  # for lim < 6
    with pytest.raises(GncError) as err:
        prepare(report_of(text))
    assert err.value.diagnostics[0].code == "RT011"  # formerly: KeyError


def test_concurrent_targets_at_different_points_are_refused_by_both():
    text = """goal Both : achieve position
    elaborates (A with B)
goal A : achieve position at (5, 0) tolerance 1/10
goal B : achieve position at (5.2, 0) tolerance 1/10
"""
    with pytest.raises(LoweringError) as err:
        lower(report_of(text))
    assert err.value.diagnostics[0].code == "GN305"
    with pytest.raises(GncError) as err:
        prepare(report_of(text))
    assert err.value.diagnostics[0].code == "GN305"


def test_the_corridor_is_a_region_the_model_may_drive_anywhere_in():
    text = (ROOT / "examples" / "corridor_watch.gn").read_text().replace("use rover\n", "")
    assert check(text)[0] == "safe"
    assert check(text.replace("at p within 0.5", "at p within 1"))[0] == "unsafe"
    r = fly(text, [("gps", "degrade", 8.0)], seed=2)
    assert r.outcome in (COMPLETED, SAFED)


def test_a_maintain_goal_past_its_upper_bound_times_out_in_both():
    """Formerly only achieve goals timed out: a maintain goal whose group could not end by its upper
    bound time-locked the model (vacuous safe) and overran in flight."""
    text = """site c1 = (20, 0)
goal Tour : maintain position on route
    elaborates A with Watch
goal A : achieve position at c1 within 0.5
goal Watch : maintain gps_health >= POOR
    duration [0, 10]
"""
    verdict, reason = check(text)
    assert verdict == "unsafe" and "Watch times out" in reason
    r = fly(text)
    assert r.outcome == SAFED and r.safed_by == "Watch" and r.t_fail == pytest.approx(10.0, abs=0.11)


def test_a_tolerance_wider_than_the_next_corridor_is_refused():
    text = """site c1 = (6, 0)
site c2 = (6, 5)
goal Tour : maintain position on route
    elaborates A then B
goal A : achieve position at c1 within 0.5 tolerance 1
goal B : achieve position at c2 within 0.2
verify
    unsafe up : active(B) and position.y >= 6
"""
    with pytest.raises(LoweringError) as err:
        lower(report_of(text))
    assert err.value.diagnostics[0].code == "GN305" and "time-lock" in err.value.diagnostics[0].message


def test_a_site_at_1e30_is_a_diagnostic_not_a_crash():
    text = """site c1 = (1e30, 0)
goal Tour : maintain position on route
    elaborates A with Fence
goal A : achieve position at c1 within 0.5
goal Fence : maintain position where x <= 1e30 - 1/20
"""
    with pytest.raises(GncError) as err:
        report_of(text)
    assert err.value.diagnostics[0].code == "GN222"


def test_a_time_lock_makes_safe_inconclusive():
    from gnc.backends.reach.result import CheckResult
    from gnc.diagnostics import Diagnostic
    from gnc.backends.reach.guards import vacuity_guard

    lock = Diagnostic("HY202", "time-lock in (goals=A)", None, severity="warning")
    assert vacuity_guard(CheckResult("safe", warnings=(lock,))).verdict == "inconclusive"
    assert vacuity_guard(CheckResult("unsafe", warnings=(lock,))).verdict == "unsafe"
    assert vacuity_guard(CheckResult("safe")).verdict == "safe"
