"""Fault models on the command line: several faults with severities, the inject event, detection
latency in the JSON and the warning for an injection after the run's end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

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


def _write(tmp_path, body: str) -> str:
    path = tmp_path / "m.gn"
    path.write_text("use rover\nsite c1 = (3, 0)\n" + body + "\ngoal G : achieve position at c1 within 0.5\n")
    return str(path)


def test_inject_declarations_fly_with_the_mission(tmp_path, capsys):
    path = _write(tmp_path, "inject gps_fail at 2\ninject odometry_noise(3) at 1")
    assert main(["run", path, "--format", "json", "--inject", "ladar_bias(0.05)@t=3"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["injections"] == ["gps_fail@t=2", "odometry_noise(3)@t=1", "ladar_bias(0.05)@t=3"]
    gps = next(f for f in data["faults"] if f["sensor"] == "gps")
    assert gps["detected"] and gps["level"] == "FAILED"
    assert [e["t"] for e in data["events"] if e["kind"] == "inject"] == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("body, code", [
    ("inject gps_explode at 2", "RT002"),
    ("inject gsp_fail at 2", "RT004"),
    ("inject gps_noise(1/2) at 2", "RT007"),
    ("inject gps_fail(1, 2) at 2", "GN190"),
])
def test_bad_inject_declarations(tmp_path, capsys, body, code):
    assert main(["run", _write(tmp_path, body)]) == 2
    err = capsys.readouterr().err
    assert code in err and "m.gn:3" in err


def test_binding_options_are_checked(tmp_path, capsys):
    src = (ROOT / "examples" / "two_sites_scan.gn").read_text()
    bad = tmp_path / "bad.gn"
    bad.write_text(src.replace("ladar(mode = scan)", "ladar(mode = scna)").replace(
        "controlled by waypoint(position)", "controlled by waypoint(position, slipp = 1/10)"))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "RT010" in err and "'scna'" in err and "did you mean 'scan'" in err and "'slipp'" in err


def test_truth_options_change_the_true_rover(tmp_path, capsys):
    src = (ROOT / "examples" / "two_sites.gn").read_text()
    runs = {}
    for name, binding in (("ideal", "truth = ideal"), ("slippery", "slip = 1/5, yaw_slip = 1/5")):
        path = tmp_path / f"{name}.gn"
        text = src.replace("use rover", (ROOT / "stdlib" / "rover.gn").read_text())
        path.write_text(text.replace("controlled by waypoint(position)", f"controlled by waypoint(position, {binding})"))
        assert main(["run", str(path), "--format", "json"]) == 0
        runs[name] = json.loads(capsys.readouterr().out)
    assert runs["ideal"]["outcome"] == "completed"
    # 20% slip against a 2% calibration: slower over the ground, so the run takes longer
    assert runs["slippery"]["t_end"] > runs["ideal"]["t_end"] + 1.0


@pytest.mark.parametrize("fault, sensor", [("ladar_drift(0.02)@t=10", "ladar"), ("odometry_stuck@t=12", "odometry"),
                                           ("gps_intermittent(0.3)@t=8", "gps")])
def test_the_vote_blames_the_right_sensor_and_the_rover_keeps_its_corridor(fault, sensor):
    # The cases: a drifting LADAR once got the healthy GPS voted down and the estimate
    # followed it out of the p1 corridor; a stuck odometer locked the all-sensor filter's gate.
    from gnc.pipeline import analyse_file
    from gnc.runtime.executive import prepare
    from gnc.runtime.faults import parse_injections

    mission = prepare(analyse_file(PAPER))
    for seed in (0, 1):
        result = mission.fly(parse_injections([fault], mission.sensor_names), seed=seed)
        (record,) = result.faults
        assert record["detected"] and record["level"] != "FAILED", (seed, record)
        assert result.wrong_blame == (), (seed, result.wrong_blame)
        # a lowered GPS makes the system health FAIR: the mission re-elaborates to p2, as designed
        site = "p2" if sensor == "gps" else "p1"
        assert result.outcome == "completed" and result.site == site and result.corridor_ok, seed
        c = result.trace.columns
        err = np.hypot(c["est_x"] - c["true_x"], c["est_y"] - c["true_y"])
        assert err[c["leg"] >= 0].max() < 0.3  # inside the p1 corridor's bound
