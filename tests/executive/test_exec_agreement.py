"""The flown executive agrees with the verified model: every run is a path of the lowered ``goals`` automaton.

For each fault schedule the configurations the executive entered are mapped to the lowering's
locations (by group and running goals), and every step between them must be a transition of
``lower(report).system.automaton("goals")`` enabled at the run's state (``tests/executive/conformance.py``).
The same property runs on every example and on generated missions in ``test_conformance.py``.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.lowering.automata import SAFING, SUCCESS, lower
from gnc.pipeline import analyse_file
from gnc.runtime.faults import Injection
from gnc.runtime.executive import SAFED, prepare, result_text

from .conformance import model_path

ROOT = Path(__file__).resolve().parents[2]

SCHEDULES = [
    (),
    (("gps", "fail", 5.0),),
    (("gps", "degrade", 16.0),),
    (("gps", "fail", 13.0),),  # late detection: safes at GetToP1's start or just after
    (("ladar", "fail", 4.0),),
    (("odometry", "degrade", 20.0),),
    (("ladar", "fail", 3.0), ("odometry", "fail", 3.0)),  # system POOR during GetToC1
    (("ladar", "fail", 3.0), ("odometry", "fail", 16.0)),  # FAIR ... POOR on the way to p1
    (("gps", "fail", 4.0), ("ladar", "fail", 16.0)),  # to p2, then FAIR -> POOR there
]


@pytest.fixture(scope="module")
def paper():
    report = analyse_file(ROOT / "examples" / "two_sites.gn")
    return report, prepare(report), lower(report)


def check_path(report, lowered, result) -> list[str]:
    return model_path(report, lowered, result)


@pytest.mark.parametrize("schedule", SCHEDULES, ids=lambda s: "+".join(f"{a}_{b}@{c:g}" for a, b, c in s) or "nominal")
def test_executive_runs_are_paths_of_the_goals_automaton(paper, schedule):
    report, mission, lowered = paper
    result = mission.fly([Injection(*i) for i in schedule], seed=3)
    names = check_path(report, lowered, result)
    assert names[-1] in (SUCCESS, SAFING), result_text(result)
    if result.outcome == SAFED:
        assert result.safed_by in {"GetToC1", "GetToP1", "GetToP2", "GetToC2"}


def test_the_check_rejects_a_path_the_model_forbids(paper):
    """A run doctored to reach p1 with a degraded system health must fail the check."""
    report, mission, lowered = paper
    result = mission.fly([Injection("gps", "fail", 5.0)], seed=3)
    assert [v.name for v in result.visits] == ["GetToC1", "GetToP2"]
    p1 = lowered.locations["GetToP1"]
    forged = (result.visits[0], type(result.visits[1])(result.visits[1].t, p1.group, p1.running, ("GetToP1",)))
    import dataclasses

    doctored = dataclasses.replace(result, visits=forged)
    with pytest.raises(AssertionError, match="no enabled transition"):
        check_path(report, lowered, doctored)


def test_agreement_on_a_timed_mission(timed_report):
    report = timed_report(0, 4)
    result = prepare(report).fly()
    assert result.outcome == SAFED and result.failed_goal == "A"
    lowered = lower(report)
    clock = lowered.names["A.clock"]
    timeout = [tr for tr in lowered.system.automaton("goals").location("A").transitions
               if tr.target == SAFING and tr.label is None and any(clock in c.variables for c in tr.guard)]
    assert timeout and all(c.holds({clock: Fraction(4)}) for c in timeout[0].guard if c.variables == (clock,))
    assert result.t_fail == pytest.approx(4.0, abs=0.11)


@pytest.mark.parametrize("schedule", [(), (("ladar", "fail", 1.0),)], ids=["nominal", "ladar_fail"])
def test_guarded_tactics_agree(guarded_report, schedule):
    result = prepare(guarded_report).fly([Injection(*i) for i in schedule])
    names = check_path(guarded_report, lower(guarded_report), result)
    assert names == ["A", "Down" if schedule else "Up", SUCCESS]


def test_two_controllable_variables_agree(camera_report):
    report = camera_report(3)
    result = prepare(report).fly()
    assert check_path(report, lower(report), result) == ["A_Pan", "B", SUCCESS]


@settings(max_examples=8, deadline=None, derandomize=True)
@given(faults=st.lists(st.tuples(st.sampled_from(["gps", "ladar", "odometry"]), st.sampled_from(["fail", "degrade"]),
                                 st.floats(0.0, 26.0).map(lambda t: round(t, 1))), min_size=1, max_size=3),
       seed=st.integers(0, 2**16))
def test_any_fault_schedule_is_a_path_of_the_model(paper, faults, seed):
    report, mission, lowered = paper
    result = mission.fly([Injection(*f) for f in faults], seed=seed)
    names = check_path(report, lowered, result)
    assert names[-1] in (SUCCESS, SAFING)
    assert result.outcome in ("completed", "safed")
