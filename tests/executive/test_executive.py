"""The goal executive on the paper's mission (Section V.A acceptance) and on small timed/other missions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gnc.diagnostics import GncError
from gnc.pipeline import analyse_file, analyse_text
from gnc.runtime.faults import Injection
from gnc.runtime.executive import (
    COMPLETED,
    SAFED,
    TIMEOUT,
    ExecutiveConfig,
    prepare,
    result_text,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "two_sites.gn"


@pytest.fixture(scope="module")
def mission():
    return prepare(analyse_file(PAPER))


def _fly(mission, *injections, seed=0, **config):
    return mission.fly([Injection(*i) for i in injections], seed=seed, config=ExecutiveConfig(**config))


def test_world_comes_from_the_mission(mission):
    legs = {leg.name: leg.half_width for leg in mission.world.legs}
    assert legs == {"start->c1": 0.5, "c1->p1": 0.3, "c1->p2": 0.5}  # the goals' 'within'
    assert mission.sensor_names == ("gps", "ladar", "odometry")
    assert mission.usv_sensor == {"gps_health": "gps", "ladar_health": "ladar", "odometry_health": "odometry"}


def test_nominal_reaches_p1(mission):
    r = _fly(mission)
    assert r.outcome == COMPLETED
    assert r.reached == ("c1", "p1")
    assert r.achieved == ("GetToC1", "GetToC2", "GetToP1")
    assert [v.name for v in r.visits] == ["GetToC1", "GetToP1"]
    assert r.corridor_ok and all(leg.arrived for leg in r.legs)
    assert r.legs[-1].final_error <= 0.1 + 0.05  # the goal's tolerance, on the estimate; truth close
    assert r.failed_goal is None and r.final_levels["system_health"] == "GOOD"
    assert 15.0 < r.t_end < 40.0


@pytest.mark.parametrize("sensor", ["ladar", "odometry"])
@pytest.mark.parametrize("mode, t", [("fail", 3.0), ("fail", 18.0), ("degrade", 3.0)])
def test_ladar_or_odometry_faults_still_reach_p1(mission, sensor, mode, t):
    r = _fly(mission, (sensor, mode, t))
    assert r.outcome == COMPLETED, result_text(r)
    assert r.site == "p1" and r.corridor_ok
    assert r.final_levels["system_health"] == "GOOD"
    if mode == "fail":  # the monitor saw it: the fault was real, and harmless by the mission's rule
        assert r.final_levels[f"{sensor}_health"] == "FAILED"


@pytest.mark.parametrize("mode", ["fail", "degrade"])
def test_gps_fault_before_getto_p1_reelaborates_to_p2(mission, mode):
    r = _fly(mission, ("gps", mode, 5.0))
    assert r.outcome == COMPLETED, result_text(r)
    assert r.reached == ("c1", "p2")
    assert [v.name for v in r.visits] == ["GetToC1", "GetToP2"]
    kinds = [(e.kind, e.goal) for e in r.events]
    assert ("fail", "GetToP1.before") in kinds
    assert ("reelaborate", "GetToC2") in kinds
    elaborated = [e.message for e in r.events if e.kind == "elaborate" and e.goal == "GetToC2"]
    assert elaborated == ["GetToC2 elaborated with tactic 2 (GetToP2)"]
    assert r.corridor_ok


@pytest.mark.parametrize("mode", ["fail", "degrade"])
def test_gps_fault_after_getto_p1_started_safes(mission, mode):
    r = _fly(mission, ("gps", mode, 16.0))
    assert r.outcome == SAFED, result_text(r)
    assert r.failed_goal == "GetToP1.during" and r.safed_by == "GetToP1"
    assert 16.0 < r.t_fail < 18.0  # detection latency of the health vote
    assert "system_health is" in r.reason
    assert [v.name for v in r.visits] == ["GetToC1", "GetToP1", "Safing"]
    assert r.reached == ("c1",)
    assert r.trace.columns["true_v"][-1] == 0.0  # stopped and holding
    assert not r.legs[-1].arrived and r.corridor_ok


def test_gps_failure_just_before_the_switch_is_detected_late_and_safes(mission):
    # The paper saw one such run: the fault precedes start(GetToP1) but its detection follows it.
    nominal_switch = next(v.t for v in _fly(mission).visits if v.name == "GetToP1")
    r = _fly(mission, ("gps", "fail", nominal_switch - 0.5))
    assert r.outcome == SAFED and r.safed_by == "GetToP1"
    assert r.t_fail > nominal_switch - 0.5


def test_same_seed_same_run_other_seed_other_noise(mission):
    a = _fly(mission, ("gps", "degrade", 6.0), seed=7)
    b = _fly(mission, ("gps", "degrade", 6.0), seed=7)
    c = _fly(mission, ("gps", "degrade", 6.0), seed=8)
    assert [str(e) for e in a.events] == [str(e) for e in b.events]
    for name, col in a.trace.columns.items():
        np.testing.assert_array_equal(col, b.trace.columns[name], err_msg=name)
    assert not np.array_equal(a.trace.columns["est_x"], c.trace.columns["est_x"])
    assert c.outcome == a.outcome == COMPLETED and c.site == "p2"


def test_trace_has_locations_and_levels(mission):
    r = _fly(mission, ("gps", "fail", 16.0))
    cols = r.trace.columns
    assert len(cols["t"]) == len(cols["location"]) == len(cols["level_system_health"])
    assert [r.visits[i].name for i in np.unique(cols["location"])] == ["GetToC1", "GetToP1", "Safing"]
    assert cols["location"][-1] == 2
    health = ["FAILED", "POOR", "FAIR", "GOOD"]
    assert cols["level_system_health"][0] == health.index("GOOD")
    assert cols["level_system_health"][-1] == health.index("FAIR")
    assert cols["level_gps_health"][-1] == health.index("FAILED")


def test_unknown_sensor_is_a_diagnostic(mission):
    with pytest.raises(GncError) as info:
        mission.fly([Injection("gsp", "fail", 3.0)])
    assert [d.code for d in info.value.diagnostics] == ["RT004"]
    assert "did you mean 'gps'" in info.value.diagnostics[0].help


@pytest.fixture()
def timed(timed_report):
    return lambda lb, ub: prepare(timed_report(lb, ub))


def test_timed_goal_times_out_and_safes(timed):
    r = timed(0, 3).fly()
    assert r.outcome == SAFED and r.failed_goal == "A"
    assert "timed out" in r.reason and r.t_fail == pytest.approx(3.0, abs=0.11)
    assert any(e.kind == "timeout" for e in r.events)


def test_timed_goal_waits_for_its_lower_bound(timed):
    early = timed(0, 60).fly()
    assert early.outcome == COMPLETED and early.reached == ("c1", "c2")
    arrival = early.visits[1].t  # start of B = end of A
    late = timed(arrival + 4.0, 60).fly()
    assert late.outcome == COMPLETED
    assert late.visits[1].t == pytest.approx(arrival + 4.0, abs=0.11)


def test_entry_constraint_violated_at_a_boundary_safes(timed):
    # gps degraded long before B starts: B's 'during gps_health >= FAIR' fails at B's start (step 4).
    r = timed(0, 60).fly([Injection("gps", "degrade", 1.0)])
    assert r.final_levels["gps_health"] == "POOR"
    assert r.outcome == SAFED and r.failed_goal == "B.during" and r.safed_by == "B"
    assert "at its start" in r.reason and r.reached == ("c1",)
    assert r.t_fail == r.visits[-1].t and r.t_fail > 5.0


def test_faults_the_rule_does_not_read_do_not_stop_a_goal(timed):
    r = timed(0, 60).fly([Injection("ladar", "fail", 1.0), Injection("odometry", "fail", 1.0)])
    assert r.final_levels["ladar_health"] == r.final_levels["odometry_health"] == "FAILED"
    assert r.outcome == COMPLETED and r.reached == ("c1", "c2") and r.corridor_ok


def test_budget_ends_a_run_with_timeout(mission):
    r = _fly(mission, max_time=5.0)
    assert r.outcome == TIMEOUT and r.t_end == pytest.approx(5.0, abs=0.11)


def test_tactic_guard_is_read_on_the_estimated_levels(guarded_report):
    mission = prepare(guarded_report)
    nominal = mission.fly()
    assert nominal.outcome == COMPLETED and nominal.reached == ("c1", "up")
    r = mission.fly([Injection("ladar", "fail", 1.0)])
    assert r.outcome == COMPLETED and r.reached == ("c1", "down")
    assert "Choose: tactic 1 (Up) is not viable: its guard is false" in [e.message for e in r.events]
    assert {leg.name for leg in mission.world.legs} == {"start->c1", "c1->up", "c1->down"}


def test_second_controllable_variable_completes_with_the_slower_goal(camera_report):
    quick = prepare(camera_report(1)).fly()
    slow = prepare(camera_report(3)).fly()
    for r in (quick, slow):
        assert r.outcome == COMPLETED and r.achieved == ("A", "Pan", "B") and r.reached == ("c1", "c2")
        assert [v.name for v in r.visits] == ["A_Pan", "B"]
    # rate 1/4 rad/s: 3 rad (within 1/20) takes 11.8 s, longer than the drive to c1 (~8 s)
    assert slow.visits[1].t == pytest.approx((3 - 0.05) / 0.25, abs=0.11)
    assert quick.visits[1].t < slow.visits[1].t
    cam = slow.trace.columns["csv_camera"]
    assert np.all(np.diff(cam) <= 0.25 * 0.1 + 1e-12) and cam[-1] == pytest.approx(2.95, abs=0.03)


def test_runtime_limits_are_diagnostics():
    text = "use rover\nstate mast : controllable Pose initially (0, 0)\nsite a = (1, 0)\n" \
           "goal G : achieve position at a within 0.5\n"
    with pytest.raises(GncError) as info:
        prepare(analyse_text(text, str(ROOT / "examples" / "two_poses.gn")))
    assert [d.code for d in info.value.diagnostics] == ["RT011"]


def test_changes_outside_the_verified_model_are_noted(mission, timed):
    paper = _fly(mission, ("ladar", "fail", 3.0))
    assert mission.modelled == {"system_health", "gps_health", "ladar_health", "odometry_health"}
    assert not any("verified model" in e.message for e in paper.events)
    r = timed(0, 60).fly([Injection("ladar", "fail", 1.0)])  # no verify block: nothing is modelled
    notes = [e.message for e in r.events if "verified model" in e.message]
    assert notes and notes[0].startswith("ladar_health changed")


RELAY = """use rover
site mast = (4, 0)
state nav : dependent Health =
    GOOD if gps_health == GOOD and ladar_health >= FAIR
    FAIR if gps_health >= FAIR or odometry_health >= FAIR
    POOR otherwise
goal ToMast : achieve position at mast within 0.6
    during nav >= POOR
verify
    gps_health degrades anytime
"""


@pytest.mark.parametrize("sensor, noted", [("gps", []), ("odometry", ["odometry_health"])])
def test_a_dependent_variable_follows_the_variables_it_reads(sensor, noted):
    """``nav`` reads the degrading ``gps_health``: the model evaluates its rule, so a GPS fault that
    lowers ``nav`` is inside the model; an odometry fault is outside it, and the note names the
    unmodelled ``odometry_health`` (not ``nav``, which only follows it)."""
    relay = prepare(analyse_text(RELAY, str(ROOT / "examples" / "relay.gn")))
    assert relay.modelled == {"gps_health"}
    r = relay.fly([Injection(sensor, "fail", 2.0)], seed=1)
    assert any(e.message.startswith("nav ") for e in r.events) == (sensor == "gps")
    notes = [e.message.split()[0] for e in r.events if "verified model" in e.message]
    assert notes == noted


def test_a_sensor_health_read_directly_is_not_covered_by_a_degrading_system_health():
    """``system_health`` degrading stands for the sensors' healths only where its rule reads them: a
    ``before gps_health == GOOD`` sees GOOD for ever in the model, so a GPS fault leaves the model's
    assumptions (found by the conformance property: the flight took a tactic the model never has)."""
    text = """use rover
site a = (4, 0)
state system_health : dependent Health =
    GOOD if gps_health == GOOD and ladar_health >= FAIR
    FAIR if ladar_health >= FAIR
    POOR otherwise
goal Mission : maintain position on route
    elaborates Go
goal Go : achieve position
    tactic Careful
    tactic Plain
goal Careful : achieve position at a within 0.5
    before gps_health == GOOD
goal Plain : achieve position at a within 0.5
verify
    system_health degrades GOOD -> FAIR at s >= 10, FAIR -> POOR at s >= 20, ds in [0, 1], s = 0 initially
"""
    from gnc.lowering.automata import lower

    report = analyse_text(text, str(ROOT / "examples" / "direct.gn"))
    assert [n.split()[0] for n in lower(report).notes] == ["'gps_health'"]  # the check says so too
    m = prepare(report)
    assert m.modelled == {"system_health", "ladar_health"}
    r = m.fly([Injection("gps", "fail", 0.0)], seed=0)
    assert [e.message.split()[0] for e in r.events if "verified model" in e.message] == ["gps_health"]


def test_a_region_left_by_the_estimate_is_a_fault_and_the_model_says_unsafe():
    """Formerly the executive only noted a region left by the estimate and the model drove the centre
    line, so the two agreed on 'completed' and 'safe' while the rover did cross y = 0.  A region is a
    constraint: the executive safes, and the model (a corridor leg: any path within it) is unsafe."""
    text = """use rover
site c1 = (3, 0)
goal Tour : maintain position on route
    elaborates A with Fence
goal A : achieve position at c1 within 0.5
goal Fence : maintain position where position.y <= 0
"""
    report = analyse_text(text, str(ROOT / "examples" / "fence.gn"))
    r = prepare(report).fly()
    assert r.outcome == SAFED and r.safed_by == "Fence" and "left the region of Fence" in r.reason
    from gnc.backends.reach.policy import Budget, decide
    from gnc.lowering.automata import lower

    lowered = lower(report)
    result = decide(lowered.system, "fixpoint", Budget())
    assert result.verdict == "unsafe"
    assert "leaves the region of Fence" in lowered.unsafe_reasons[result.counterexample.unsafe_disjunct]


def test_leaving_the_corridor_is_reported_on_the_truth():
    text = """use rover
site c1 = (3, 0)
site c2 = (3, 1)
goal Tour : maintain position on route
    elaborates A then B
goal A : achieve position at c1 within 1/2
goal B : achieve position at c2 within 1/1000
"""
    r = prepare(analyse_text(text, str(ROOT / "examples" / "narrow.gn"))).fly()
    assert r.outcome == COMPLETED  # the executive cannot see the truth; the report can
    assert [leg.left_corridor for leg in r.legs] == [False, True] and not r.corridor_ok
    assert r.legs[1].max_deviation > 1e-3
    assert "LEFT THE CORRIDOR" in result_text(r)


@pytest.mark.parametrize("args, code", [("(hz = 10, sigma = 1/100)", None), ("(hzz = 10)", "RT010")])
def test_sensor_options(args, code):
    text = f"""type Health = levels FAILED < POOR < FAIR < GOOD
sensor gps : dgps{args}
sensor odo : odometry
state gps_health : uncontrollable Health estimated by health_vote(gps) initially GOOD
state position : controllable vector(x, y) speed in [1/10, 1] initially (0, 0)
site a = (2, 0)
goal G : achieve position at a within 1/2
    during gps_health >= FAIR
"""
    report = analyse_text(text, str(ROOT / "examples" / "options.gn"))
    if code:
        with pytest.raises(GncError) as info:
            prepare(report)
        assert [d.code for d in info.value.diagnostics] == [code] and "did you mean 'hz'" in \
            info.value.diagnostics[0].help
        return
    mission = prepare(report)
    gps = mission.sensors()[0]
    assert (gps.name, gps.rate_hz, gps.sigma) == ("gps", 10.0, 0.01)
    r = mission.fly()
    assert r.outcome == COMPLETED and r.reached == ("a",)  # two sensors: a 3-filter bank
    assert len(r.trace.filters) == 3
