"""Vacuity warnings: blocked labels (HY201), time-locks (HY202), vacuously unreachable regions (HY203)."""

from __future__ import annotations

from pathlib import Path

from gnc.backends.reach import paths
from gnc.backends.reach.vacuity import listeners, offer_everything
from gnc.parser.hytech import read_hytech, read_hytech_file

DATA = Path(__file__).resolve().parents[1] / "data"


def warnings_of(name):
    system = read_hytech_file(str(DATA / name))
    return system, paths.check(system).warnings


def test_fig8_explains_that_health_cannot_degrade_in_gettoc1_and_gettop2():
    system, warnings = warnings_of("fig8.hy")
    blocked = [w for w in warnings if w.code == "HY201"]
    fair = [w for w in blocked if "'Fair'" in w.message]
    assert len(fair) == 1
    msg = fair[0].message
    assert msg == ("health cannot take 'Fair' from GOOD to FAIR while goals is in GetToC1, GetToP2 or Success: "
                   "goals declares 'Fair' but does not offer it there")
    assert "GetToP1" not in msg  # goals offers Fair there (its fault response)
    assert {n.span.line for n in fair[0].notes} >= {23, 30}  # the goals locations GetToC1 and GetToP2
    assert fair[0].span.line == 12 and fair[0].severity == "warning"
    # health is the emitter of Fair and Poor; goals only reacts: no warning about goals being blocked
    assert not any(w.message.startswith("goals cannot") for w in blocked)
    assert listeners(system) == {"Fair": frozenset({1}), "Poor": frozenset({1})}
    # every unsafe region stays unreachable even with the labels offered: no HY203
    assert not any(w.code == "HY203" for w in warnings)


def test_dropped_fault_response_is_flagged_as_vacuous():
    _system, warnings = warnings_of("fig8_no_p1_response.hy")
    vacuous = [w for w in warnings if w.code == "HY203"]
    assert len(vacuous) == 2
    assert all("goals=GetToP1" in w.message for w in vacuous)
    assert {"(health=FAIR & goals=GetToP1)" in w.message for w in vacuous} == {True, False}


def test_blocked_timelock_and_vacuous_region():
    _system, warnings = warnings_of("sync_blocked.hy")
    assert [w.code for w in warnings] == ["HY201", "HY202", "HY203"]
    assert warnings[0].message == ("A cannot take 'go' from Idle to Done while B is in Wait: "
                                   "B declares 'go' but does not offer it there")
    assert "time can pass at most 10" in warnings[1].message


def test_offer_everything_adds_self_loops_only_to_listeners():
    system = read_hytech_file(str(DATA / "fig8.hy"))
    opened = offer_everything(system)
    goals = opened.automaton("goals")
    assert {t.label for t in goals.location("GetToC1").transitions} == {None, "Poor", "Fair"}
    assert opened.automaton("health") == system.automaton("health")


def test_plain_rendezvous_gives_no_listener_warnings():
    text = """
    var x: clock;
    automaton A
    synclabs: go;
    initially P;
    loc P: while True wait {}
      when True sync go goto Q;
    loc Q: while True wait {}
    end
    automaton B
    synclabs: go;
    initially R;
    loc R: while True wait {}
    end
    var i, b: region;
    i := loc[A] = P & loc[B] = R;
    b := loc[A] = Q;
    if empty(reach forward from i endreach & b) then endif;
    """
    result = paths.check(read_hytech(text, "r.hy"))
    assert result.verdict == "safe"
    assert not [w for w in result.warnings if w.code in ("HY201", "HY203")]
