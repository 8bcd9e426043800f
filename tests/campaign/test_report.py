"""Pictures and the HTML report: per-run figure, campaign summary figure, self-contained page."""

from __future__ import annotations

import base64
import re
from pathlib import Path

from gnc.cli import main
from gnc.pipeline import analyse_file
from gnc.runtime.campaign import Row
from gnc.runtime.faults import parse_injection
from gnc.runtime.executive import prepare
from gnc.runtime.report import plot_run, plot_summary, representative

SHORT = str(Path(__file__).parent / "short.gn")
PNG = b"\x89PNG\r\n\x1a\n"


def test_plot_run_marks_the_events(tmp_path):
    mission = prepare(analyse_file(SHORT))
    result = mission.fly([parse_injection("gps_fail@t=1")], seed=0)
    from gnc.runtime.report import _events

    kinds = [k for k, _ in _events(result)]
    assert kinds[0] == "inject" and "health" in kinds
    data = plot_run(result, mission.world, tmp_path / "run.png", title="t")
    assert data.startswith(PNG) and (tmp_path / "run.png").read_bytes() == data


def test_events_of_a_late_fault_include_detection_and_safing():
    mission = prepare(analyse_file(SHORT))
    result = mission.fly([parse_injection("gps_fail@t=5.55")], seed=0)
    from gnc.runtime.report import _events

    kinds = dict(_events(result))
    assert kinds["inject"] == 5.55 and kinds["health"] > 5.55 and kinds["safing"] >= kinds["health"]


def _row(sensor, t, label):
    outcome, _, rest = label.partition(" ")
    return Row(sensor, "fail", t, outcome, rest.removeprefix("at ") if outcome == "completed" else None,
               rest.removeprefix("by ") if outcome == "safed" else None, None, True, (), 1.0, 0.0, 0,
               (f"{sensor}_fail@t={t:g}",), None, None, 0, "G")


def test_plot_summary_and_representative_runs():
    rows = [Row(None, None, None, "completed", "p1", None, None, True, (), 1.0, 0.0)]
    rows += [_row("gps", t, "completed at p2" if t < 3 else "safed by P1") for t in (1.0, 2.0, 3.0, 4.0)]
    assert plot_summary(rows).startswith(PNG)
    picked = representative(rows)
    assert [r.t for r in picked] == [None, 1.0, 3.0]


def test_campaign_report_is_one_self_contained_page(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["campaign", SHORT, "--times", "2", "--sensors", "gps", "--workers", "2", "--out", str(out),
                 "--report"]) == 0
    assert "report" in capsys.readouterr().out
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) >= 3 and all(base64.b64decode(i).startswith(PNG) for i in images)
    assert not re.search(r'(src|href)="(?!data:)', page)  # nothing to fetch
    assert "Representative runs" in page and "All runs" in page and "gps_fail@t=" in page


def test_report_file_without_out(tmp_path, capsys):
    page = tmp_path / "r.html"
    assert main(["campaign", SHORT, "--times", "1", "--sensors", "odometry", "--modes", "fail", "--workers", "1",
                 "--report", str(page)]) == 0
    assert page.read_text().count("data:image/png;base64,") >= 2
    assert main(["campaign", SHORT, "--report"]) == 2  # no file and no --out
    assert "error[RT020]" in capsys.readouterr().err
