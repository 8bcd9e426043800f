"""The flight's speed envelope: `gnc check` and `gnc run` say when the built-in rover cannot fly
what was verified (RT044 before the flight, RT045 per leg after it), and stay silent otherwise."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gnc.cli import main
from gnc.pipeline import analyse_file
from gnc.runtime.envelope import envelope_warnings, leg_envelope_warnings, reads_leg_times, speed_envelope_warnings
from gnc.runtime.executive import LegReport, prepare

ROOT = Path(__file__).resolve().parents[2]

# A rover pinned at 0.5 m/s and a first leg whose timeout is exactly its length over that speed:
# the model proves the timeout unreachable, the simulated rover (slip, acceleration) reaches it.
TIGHT = """
type Health = levels FAILED < POOR < FAIR < GOOD
type Pose = vector(x, y)
sensor gps : dgps
sensor ladar : ladar
sensor odometry : odometry
state gps_health : uncontrollable Health estimated by health_vote(gps) initially GOOD
state ladar_health : uncontrollable Health estimated by health_vote(ladar) initially GOOD
state odometry_health : uncontrollable Health estimated by health_vote(odometry) initially GOOD
state position : controllable Pose
    speed in [{lo}, 1/2]
    controlled by waypoint(position)
    estimated by kalman_bank(gps, ladar, odometry)
    initially (0, 0)

site a = (10, 0)
site b = (10, 8)

goal Go : maintain position on route
    elaborates ToA then ToB

goal ToA : achieve position at a within 0.5
    duration [0, {ub}]

goal ToB : achieve position at b within 0.5
    duration [0, 60]
"""


def _mission(tmp_path: Path, lo: str = "1/2", ub: str = "20") -> str:
    path = tmp_path / "tight.gn"
    path.write_text(TIGHT.format(lo=lo, ub=ub))
    return str(path)


def _codes(diagnostics) -> list[str]:
    return [d["code"] for d in diagnostics]


def test_check_warns_that_the_rover_cannot_hold_the_lower_speed(tmp_path, capsys):
    path = _mission(tmp_path)
    assert main(["check", path, "--format", "json"]) == 0  # the model's verdict stands: safe
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "safe"
    assert "RT044" in _codes(data["warnings"])


def test_run_reports_the_departure_that_the_model_does_not_cover(tmp_path, capsys):
    path = _mission(tmp_path)
    assert main(["run", path, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["outcome"] == "safed" and data["failed_goal"] == "ToA"  # the timeout the model excluded
    codes = _codes(data["warnings"])
    assert "RT044" in codes and "RT045" in codes
    departures = [w["message"] for w in data["warnings"] if w["code"] == "RT045"]
    assert any("ToA on leg start->a stopped driving" in m for m in departures)


def test_a_speed_interval_the_rover_sustains_makes_model_and_flight_agree(tmp_path, capsys):
    # lo = 0.44 m/s: the model admits the slow flight, so the timeout is reachable in both
    path = _mission(tmp_path, lo="11/25")
    assert main(["check", path, "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "unsafe" and "RT044" not in _codes(data["warnings"])
    assert main(["run", path, "--format", "json"]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert flown["outcome"] == "safed" and flown["failed_goal"] == "ToA"
    assert not [w for w in flown["warnings"] if w["code"] == "RT045" and "ToA" in w["message"]]


@pytest.mark.parametrize("name, reads", [("two_sites", False), ("sample_return", False), ("timed_survey", True), ("multi_fault", True)])
def test_which_networks_read_leg_times(name, reads):
    assert reads_leg_times(analyse_file(ROOT / "examples" / f"{name}.gn").network) is reads


@pytest.mark.parametrize("name", ["timed_survey", "camera_pan", "multi_fault"])
def test_shipped_timed_missions_fly_inside_the_envelope(name, capsys):
    net = analyse_file(ROOT / "examples" / f"{name}.gn").network
    assert speed_envelope_warnings(net) == []
    assert main(["run", str(ROOT / "examples" / f"{name}.gn"), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert not [w for w in data["warnings"] if w["code"] in ("RT044", "RT045")]


def test_departure_rules_on_synthetic_legs(tmp_path):
    mission = prepare(analyse_file(_mission(tmp_path, lo="1/4")))  # ToA: 10 m in [20, 40] s
    def leg(t_arrived, arrived=True, t_end=None, final_error=0.1):
        return LegReport("ToA", "start->a", 0.5, 0.0, t_end if t_end is not None else (t_arrived or 0.0),
                         arrived, 0.01, final_error, t_arrived)
    assert envelope_warnings(mission, [leg(30.0)]) == []
    assert envelope_warnings(mission, [leg(39.9)]) == []
    late = envelope_warnings(mission, [leg(41.0)])
    assert [d.code for d in late] == ["RT045"] and "arrives within 40.00 s" in late[0].message
    early = envelope_warnings(mission, [leg(15.0)])
    assert [d.code for d in early] == ["RT045"] and "needs at least 20.00 s" in early[0].message
    # stopped (a fault response) 8 s in, 9 m short: the slowest model rover is 2 m along by then
    assert [d.code for d in envelope_warnings(mission, [leg(None, False, 8.0, 9.0)])] == ["RT045"]
    assert envelope_warnings(mission, [leg(None, False, 8.0, 7.5)]) == []


# The route doubles back: the rover turns on the spot by half a turn before it drives Back's 1 m,
# time the model's rover (progressing from the leg's first instant) never spends.
UTURN = TIGHT[:TIGHT.index("site a")] + """
site a = (4, 0)
site b = (3, 0)

goal Go : maintain position on route
    elaborates Out then Back

goal Out : achieve position at a within 0.2

goal Back : achieve position at b within 0.2
    duration [0, {ub}]
"""


def _uturn(tmp_path: Path, lo: str, ub: str) -> str:
    path = tmp_path / "uturn.gn"
    path.write_text(UTURN.format(lo=lo, ub=ub))
    return str(path)


def test_check_warns_per_leg_when_a_turn_on_the_spot_outlasts_the_models_slowest_arrival(tmp_path, capsys):
    # lo = 1/4 is far below what the rover sustains (no pose-wide RT044), but Back's 1 m after a
    # U-turn takes the rover ~5 s against the model's 4 s: safe in the model, a timeout in flight
    path = _uturn(tmp_path, "1/4", "5")
    assert main(["check", path, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "safe"
    legs = [w["message"] for w in data["warnings"] if w["code"] == "RT044"]
    assert len(legs) == 1 and "Back's leg (4, 0) -> (3, 0)" in legs[0] and "by 180 degrees" in legs[0]
    assert main(["run", path, "--format", "json"]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert flown["outcome"] == "safed" and flown["failed_goal"] == "Back"
    codes = _codes(flown["warnings"])
    assert "RT044" in codes and "RT045" in codes  # said before the flight, and seen after it


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_leg_warning_when_the_model_covers_the_turn(tmp_path, capsys, seed):
    path = _uturn(tmp_path, "1/8", "9")  # the model's slowest rover: 8 s for Back's 1 m
    net = analyse_file(path).network
    legs = [("Out", (0.0, 0.0), (4.0, 0.0)), ("Back", (4.0, 0.0), (3.0, 0.0))]
    assert leg_envelope_warnings(net, legs, (0.0, 0.0), 0.0) == []
    assert main(["run", path, "--format", "json", "--seed", str(seed)]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert flown["outcome"] == "completed"
    assert not [w for w in flown["warnings"] if w["code"] in ("RT044", "RT045")]
    # the same legs with the pose's lower bound at 1/4 (Back: 4 s) are warned about
    faster = analyse_file(_uturn(tmp_path, "1/4", "9")).network
    assert [d.code for d in leg_envelope_warnings(faster, legs, (0.0, 0.0), 0.0)] == ["RT044"]
