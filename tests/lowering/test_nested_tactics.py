"""A nested choice is judged when it is made — in the lowered model and in the executive alike."""

from pathlib import Path

from gnc.lowering.automata import lower
from gnc.pipeline import analyse_file

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "nested_tactics.gn"


def test_lowering_keeps_the_outer_tactic_when_an_inner_one_is_viable():
    goals = lower(analyse_file(EXAMPLE)).system.automaton("goals")
    exits = {t.target: [str(c) for c in t.guard] for t in goals.location("ToA").transitions if t.label is None}
    assert exits == {"ToB1": ["x >= 4", "gps_health_level = 3"], "ToB2": ["x >= 4", "gps_health_level <= 2"]}


def test_executive_takes_the_inner_alternative():
    from gnc.runtime.faults import parse_injections
    from gnc.runtime.executive import prepare

    mission = prepare(analyse_file(EXAMPLE))
    result = mission.fly(parse_injections(["gps_degrade@t=1"], sensors=mission.sensor_names), seed=0)
    assert result.outcome == "completed" and result.site == "b2"
