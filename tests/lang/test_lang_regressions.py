"""Regressions of the front end found while writing the examples (see /work/notes/lang-bugs.md).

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


@pytest.mark.xfail(strict=True, reason="lang-bugs.md #5: a site defined from a later site is silently dropped")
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
    if diag.label is None:
        pytest.xfail("lang-bugs.md #1: no did-you-mean for discrete state variables")
    assert diag.label == "did you mean 'system_health'?"


@pytest.mark.xfail(strict=True, reason="lang-bugs.md #7: a program without goals fails with GN202 on the mission")
def test_a_program_without_goals_is_valid():
    report, codes = _outcome("use rover\nsite c1 = (6, 0)\n")
    assert codes == []


@pytest.mark.xfail(strict=True, reason="lang-bugs.md #11: the caret ignores tab expansion of the quoted line")
def test_the_caret_stands_under_the_span_in_a_line_with_tabs():
    from gnc.diagnostics import render_all

    text = "use rover\nsite c1 = (6, 0)\ngoal G : achieve position at c1\n\tduring\tgps_health >= BLUE\n"
    with pytest.raises(GncError) as info:
        analyse_text(text, "t.gn")
    lines = render_all(info.value.diagnostics, info.value.sources).splitlines()
    quoted, caret = lines[1], lines[2]
    start = caret.index("^")
    assert quoted[start:start + 4] == "BLUE"
