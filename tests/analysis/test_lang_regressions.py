"""Regressions of the front end found while writing the examples.

Each test states the behaviour the language reference documents; a known bug is a strict xfail,
so its fix shows up as XPASS and the marker is removed.
"""

from __future__ import annotations

import pytest

from gnc.diagnostics import GncError
from gnc.pipeline import analyse_text


def _outcome(text: str):
    try:
        return analyse_text(text, "t.gn"), []
    except GncError as exc:
        return None, [d.code for d in exc.diagnostics]


def test_a_site_defined_from_a_later_site_is_resolved_or_reported():
    report, codes = _outcome("use rover\nsite a = b + (1, 0)\nsite b = (1, 1)\ngoal G : achieve position at a\n")
    # Either the forward reference resolves (G is kept) or resolution reports it (a GN1xx code).
    assert any(c.startswith("GN1") for c in codes) or (report is not None and "G" in report.network.goals)


def test_constants_may_be_used_before_their_declaration():
    report, codes = _outcome("use rover\nsite a = (k, 0)\nconst k = 3/2\ngoal G : achieve position at a\n")
    assert codes == []
    assert report.network.goals["G"].constraint.point == (3 / 2, 0)


def test_a_misspelt_discrete_variable_in_a_condition_has_a_hint():
    text = ("use rover\nstate system_health : dependent Health =\n    GOOD if gps_health == GOOD\n"
            "    POOR otherwise\ngoal G : maintain position where x <= 1\n    during sytem_health >= FAIR\n")
    with pytest.raises(GncError) as info:
        analyse_text(text, "t.gn")
    (diag,) = info.value.diagnostics
    assert diag.code == "GN120"
    assert diag.label == "did you mean 'system_health'?"


def test_a_program_without_goals_is_valid():
    report, codes = _outcome("use rover\nsite c1 = (6, 0)\n")
    assert codes == []


def test_the_caret_stands_under_the_span_in_a_line_with_tabs():
    from gnc.diagnostics import render_all

    text = "use rover\nsite c1 = (6, 0)\ngoal G : achieve position at c1\n\tduring\tgps_health >= BLUE\n"
    with pytest.raises(GncError) as info:
        analyse_text(text, "t.gn")
    lines = render_all(info.value.diagnostics, info.value.sources).splitlines()
    quoted, caret = lines[1], lines[2]
    start = caret.index("^")
    assert quoted[start:start + 4] == "BLUE"


def test_an_exact_timing_bound_over_a_sequence_is_valid():
    text = ("use rover\ngoal G0 : maintain position where x <= 1\n    elaborates G1 then G2\n"
            "goal G1 : maintain position where x <= 1\ngoal G2 : maintain position where x <= 1\n"
            "timing start(G0) -> end(G0) in [1, 1]\n")
    report, codes = _outcome(text)
    assert codes == []
    assert len(report.schedule.classes) == 3


def test_a_thousand_legs_in_one_sequence():  # no RecursionError
    legs = [f"L{i}" for i in range(1000)]
    text = ("use rover\ngoal R : maintain position on route\n    elaborates " + " then ".join(legs) + "\n"
            + "".join(f"goal {leg} : achieve position at ({i}, 0)\n" for i, leg in enumerate(legs)))
    report, codes = _outcome(text)
    assert codes == []
    assert len(report.schedule.classes) == 1001


def test_an_exact_duration_is_not_an_instant():
    report, codes = _outcome("use rover\ngoal G0 : maintain position where x <= 1\n    duration [1, 1]\n")
    assert codes == []
    assert report.schedule.start("G0") < report.schedule.end("G0")
