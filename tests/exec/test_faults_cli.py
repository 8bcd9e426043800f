"""Fault models on the command line: several faults with severities, the inject event, detection
latency in the JSON and the warning for an injection after the run's end."""

from __future__ import annotations

import json
from pathlib import Path

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = str(ROOT / "examples" / "two_sites.gn")


def test_faults_inject_event_latency_and_late_warning(capsys):
    code = main(["run", PAPER, "--format", "json", "--inject", "gps_fail@t=4", "--inject", "odometry_bias(0.3)@t=6",
                 "--inject", "ladar_fail@t=500"])
    assert code == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    injected = [e for e in data["events"] if e["kind"] == "inject"]
    assert [(e["t"], e["message"]) for e in injected] == [
        (4.0, "fault gps_fail injected into gps"), (6.0, "fault odometry_bias(0.3) injected into odometry")]
    gps, odo, late = data["faults"]
    assert gps["detected"] and gps["level"] == "FAILED" and 0.0 < gps["latency"] <= 1.5
    assert gps["t_detect"] == round(4.0 + gps["latency"], 6)
    assert odo["mode"] == "bias" and odo["severity"] == 0.3 and odo["effective"]
    assert not late["effective"] and not late["detected"]
    assert [w["code"] for w in data["warnings"]] == ["RT008"]
    assert "warning[RT008]" in captured.err and "ladar_fail@t=500" in captured.err
    assert any(e["kind"] == "warning" for e in data["events"])


def test_bad_severity_is_exit_2(capsys):
    assert main(["run", PAPER, "--inject", "gps_noise(0.5)@t=3"]) == 2
    assert "RT007" in capsys.readouterr().err
