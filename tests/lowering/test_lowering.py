"""The lowering of goal networks to hybrid automata, on the paper's mission and variants."""

from pathlib import Path

import pytest

from gnc.backends.hytech_writer import write_hytech
from gnc.lowering.automata import lower
from gnc.pipeline import analyse_text

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "examples" / "two_sites.gn").read_text()


def lowered(text: str = PAPER):
    return lower(analyse_text(text, str(ROOT / "examples" / "mission.gn")))


def rates(location):
    return {str(c) for c in location.rates}


def test_paper_mission_gives_fig8_automata():
    system = lowered().system
    goals = system.automaton("goals")
    health = system.automaton("system_health")
    assert goals.location_names == ("GetToC1", "GetToP1", "GetToP2", "Success", "Safing")
    assert health.location_names == ("GOOD", "FAIR", "POOR")
    assert set(goals.synclabs) == set(health.synclabs) == {"Fair", "Poor"}
    assert goals.initial_location == "GetToC1" and health.initial_location == "GOOD"
    # Fig. 8's flows: dx in [1/10, 1], dy = 0 to c1; dy in [1/10, 1] to p1; dy in [-1, -1/10] to p2.
    assert rates(goals.location("GetToC1")) == {"x >= 1/10", "x <= 1", "y = 0"}
    assert rates(goals.location("GetToP1")) == {"y >= 1/10", "y <= 1", "x = 0"}
    assert rates(goals.location("GetToP2")) == {"y >= -1", "y <= -1/10", "x = 0"}
    assert [str(c) for c in goals.location("GetToC1").invariant] == ["x <= 6"]
    assert [str(c) for c in health.location("GOOD").invariant] == ["s <= alpha"]
    assert [str(c) for c in health.location("GOOD").transitions[0].guard] == ["s >= alpha"]


def test_uncontrollable_events_are_never_blocked():
    system = lowered().system
    for automaton in system.automata:
        if automaton.name == "goals":
            for location in automaton.locations:
                assert location.offered_labels == frozenset(automaton.synclabs), location.name


def test_fault_responses_follow_the_goals():
    goals = lowered().system.automaton("goals")

    def on(location, label):
        return {t.target for t in goals.location(location).transitions if t.label == label}

    assert on("GetToC1", "Fair") == {"GetToC1"} and on("GetToC1", "Poor") == {"Safing"}
    assert on("GetToP1", "Fair") == {"Safing"}
    assert on("GetToP2", "Fair") == {"GetToP2"} and on("GetToP2", "Poor") == {"Safing"}


def test_unsafe_set_is_the_papers_four_regions():
    unsafe = lowered().system.unsafe
    regions = {tuple(sorted(d.locations)) for d in unsafe.disjuncts}
    assert regions == {
        (("goals", "GetToC1"), ("system_health", "POOR")),
        (("goals", "GetToP1"), ("system_health", "FAIR")),
        (("goals", "GetToP1"), ("system_health", "POOR")),
        (("goals", "GetToP2"), ("system_health", "POOR")),
        (("goals", "Safing"), ("system_health", "GOOD")),
    }


def test_hytech_text_reads_back_to_the_same_system(tmp_path):
    from gnc.parser.hytech import read_hytech

    system = lowered().system
    again = read_hytech(write_hytech(system), str(tmp_path / "m.hy"))
    assert again.automata == system.automata
    assert set(again.unsafe.disjuncts) == set(system.unsafe.disjuncts)


@pytest.mark.parametrize("engine", ["paths", "fixpoint"])
def test_paper_mission_is_safe(engine):
    from gnc.backends.reach.policy import Budget, decide

    result = decide(lowered().system, engine, Budget())
    assert result.verdict == "safe"


def test_a_timeout_safes_without_a_fault():
    from gnc.backends.reach.policy import Budget, decide

    text = PAPER.replace("goal GetToC1 : achieve position at c1 within 0.5",
                         "goal GetToC1 : achieve position at c1 within 0.5\n    duration [0, 30]")
    low = lowered(text)
    result = decide(low.system, "paths", Budget())
    assert result.verdict == "unsafe"
    last = result.counterexample.steps[-1]
    # a timeout is safing that no fault justifies: the state where the timeout edge fires is unsafe
    assert dict(last.locations) == {"goals": "GetToC1", "system_health": "GOOD"}
    assert "GetToC1 times out" in low.unsafe_reasons[result.counterexample.unsafe_disjunct]


def test_a_missing_fault_response_is_found():
    from gnc.backends.reach.policy import Budget, decide

    # GetToP1 no longer requires GOOD while it runs, but its tactic needs GOOD to start: the
    # user's unsafe set (GetToP1 active while not GOOD) is now reachable.
    text = PAPER.replace("    before system_health == GOOD\n    during system_health == GOOD\n",
                         "    before system_health == GOOD\n")
    text += "    unsafe p1_degraded : active(GetToP1) and system_health != GOOD\n"
    result = decide(lowered(text).system, "paths", Budget())
    assert result.verdict == "unsafe"


def test_on_fail_ignore_covers_concurrent_conditions_and_boundaries():
    text = PAPER.replace("goal GetToP2 : achieve position at p2 within 0.5\n    during system_health >= FAIR\n",
                         "goal GetToP2 : achieve position at p2 within 0.5\n    during system_health >= FAIR\n"
                         "    on fail ignore\n")
    low = lowered(text)
    goals = low.system.automaton("goals")
    p2 = goals.location("GetToP2")
    assert {t.target for t in p2.transitions if t.label == "Poor"} == {"GetToP2"}  # no fault response
    assert {t.target for t in p2.transitions if t.label is None} == {"Success"}  # ends whatever the level
    # ... yet the derived unsafe set still says GetToP2 runs while POOR: the checker finds it.
    from gnc.backends.reach.policy import Budget, decide

    assert decide(low.system, "paths", Budget()).verdict == "unsafe"
