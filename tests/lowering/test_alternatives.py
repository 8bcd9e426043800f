"""Tactics of different shapes: a configuration spans the time points of the tactic not taken."""

from pathlib import Path

from gnc.lowering.automata import lower
from gnc.pipeline import analyse_file, analyse_text

ROOT = Path(__file__).resolve().parents[2]

# Near's Snap may end 1 to 5 s after it starts; Far's end(ToC) falls inside Snap's interval in the
# order of time points.  When that point was a boundary of Near's configuration too, the model
# could wait there until Snap's timeout: a counterexample no flight has (the executive crosses at
# once).  The configuration now spans it.
PHOTO = """use rover
site a = (4, 0)
site b = (8, 0)
site c = (8, 4)
state camera : controllable real rate in [1/10, 1/2] initially 0
goal Root : maintain position on route
    elaborates ToA then Shoot then Home
goal ToA : achieve position at a within 0.5
goal Shoot : maintain position on route
    tactic Near when ladar_health == GOOD
    tactic Far
goal Near : maintain position on route
    elaborates (ToB with PanUp) then Snap
goal ToB : achieve position at b within 0.5
goal PanUp : achieve camera at 1
goal Snap : maintain position where x >= 7 and x <= 9 and y >= -1 and y <= 1
    duration [1, 5]
goal Far : maintain position on route
    elaborates ToC then (HoldC with PanFar)
goal ToC : achieve position at c within 0.5
goal HoldC : maintain position where x >= 7 and x <= 9 and y >= 3 and y <= 5
    duration [2, 30]
goal PanFar : achieve camera at 2
goal Home : achieve position at a within 1
verify
    ladar_health degrades anytime
"""


def _decide(report):
    from gnc.backends.reach.policy import Budget, decide

    return decide(lower(report).system, "fixpoint", Budget(max_states=20_000, timeout=60)).verdict


def test_a_configuration_spans_the_other_tactics_time_points():
    report = analyse_text(PHOTO, str(ROOT / "examples" / "photo.gn"))
    lowered = lower(report)
    configurations = sorted(n for n in lowered.locations if n not in lowered.holds)
    assert configurations == ["HoldC_PanFar", "Home", "Home_2", "Snap", "ToA", "ToB_PanUp", "ToC"]
    assert _decide(report) == "safe"  # no timeout of Snap while waiting at a boundary of Far's


def test_each_tactic_flies_its_own_configurations():
    from gnc.runtime.faults import Injection
    from gnc.runtime.executive import prepare

    mission = prepare(analyse_text(PHOTO, str(ROOT / "examples" / "photo.gn")))
    near = mission.fly([], seed=1)
    far = mission.fly([Injection("ladar", "degrade", 1.0)], seed=1)
    assert [v.name for v in near.visits] == ["ToA", "ToB_PanUp", "Snap", "Home"]
    assert [v.name for v in far.visits] == ["ToA", "ToC", "HoldC_PanFar", "Home_2"]
    assert near.outcome == far.outcome == "completed"


def test_the_shipped_example_has_one_location_per_goal_stretch():
    lowered = lower(analyse_file(ROOT / "examples" / "alternatives.gn"))
    configurations = sorted(n for n in lowered.locations if n not in lowered.holds)
    assert configurations == ["B1ToC", "B2ToC", "Return", "ToA", "ToB1", "ToB2", "Wait"]
