"""Counterexamples flown: gnc check --scenario writes a fault scenario, gnc run --scenario flies it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
UNSAFE = ROOT / "examples" / "unsafe"
PAPER = str(ROOT / "examples" / "two_sites.gn")


def _scenario(tmp_path, name, capsys) -> Path:
    path = tmp_path / f"{name}.json"
    assert main(["check", str(UNSAFE / f"{name}.gn"), "--scenario", str(path)]) == 1
    assert "scenario written to" in capsys.readouterr().err
    return path


def test_missing_fault_response_scenario_names_the_degradation_and_reaches_the_region(tmp_path, capsys):
    path = _scenario(tmp_path, "missing_fault_response", capsys)
    data = json.loads(path.read_text())
    assert data["format"] == "gnc-scenario/1" and data["verdict"] == "unsafe"
    assert data["region"]["locations"] == {"goals": "GetToP1", "system_health": "FAIR"}
    assert set(data["parameters"]) == {"alpha", "beta"}
    (deg,) = data["degradations"]
    assert (deg["variable"], deg["from"], deg["to"], deg["location"]) == ("system_health", "GOOD", "FAIR", "GetToP1")
    assert deg["faults"] == [{"sensor": "gps", "mode": "fail"}]  # the rule gives FAIR with gps failed alone
    assert main(["run", str(UNSAFE / "missing_fault_response.gn"), "--scenario", str(path), "--format", "json"]) == 1
    flown = json.loads(capsys.readouterr().out)["scenario"]
    assert flown["reached"] is True and flown["injections"][0].startswith("gps_fail@t=")
    (p,) = flown["placements"]
    assert p["span"][0] <= flown["t_reached"] <= p["span"][1]


def test_tight_timeout_reaches_safing_with_good_health(tmp_path, capsys):
    path = _scenario(tmp_path, "tight_timeout", capsys)
    assert json.loads(path.read_text())["region"]["locations"]["goals"] == "Safing"
    assert main(["run", str(UNSAFE / "tight_timeout.gn"), "--scenario", str(path)]) == 1
    out = capsys.readouterr().out
    assert "scenario: reached the unsafe region (goals=Safing & system_health=GOOD)" in out


def test_slack_timeout_is_a_bound_the_runtime_never_reaches(tmp_path, capsys):
    path = _scenario(tmp_path, "slack_timeout", capsys)
    assert main(["run", str(UNSAFE / "slack_timeout.gn"), "--scenario", str(path)]) == 0
    out = capsys.readouterr().out
    assert "did NOT reach" in out and "a bound the runtime never reaches: GetToC1 ran" in out


def test_a_safe_verdict_writes_no_scenario(tmp_path, capsys):
    path = tmp_path / "s.json"
    assert main(["check", PAPER, "--scenario", str(path)]) == 0
    assert "no scenario was written" in capsys.readouterr().err and not path.exists()


def test_bad_scenarios_are_diagnostics(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["run", PAPER, "--scenario", str(bad)]) == 2
    assert "error[RT040]" in capsys.readouterr().err
    bad.write_text('{"format": "other"}')
    assert main(["run", PAPER, "--scenario", str(bad)]) == 2
    assert "error[RT040]" in capsys.readouterr().err
    path = _scenario(tmp_path, "tight_timeout", capsys)
    assert main(["run", PAPER, "--scenario", str(path)]) == 2  # written for another mission
    assert "error[RT042]" in capsys.readouterr().err
    assert main(["run", str(UNSAFE / "tight_timeout.gn"), "--scenario", str(path), "--inject", "gps_fail@t=1"]) == 2
    assert "error[RT020]" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["missing_fault_response", "tight_timeout", "slack_timeout"])
def test_unsafe_examples_are_unsafe(name, capsys):
    assert main(["check", str(UNSAFE / f"{name}.gn")]) == 1


def test_a_campaign_samples_the_scenarios_unsafe_timing(tmp_path, capsys):
    path = _scenario(tmp_path, "tight_timeout", capsys)
    out = tmp_path / "c"
    assert main(["campaign", str(UNSAFE / "tight_timeout.gn"), "--scenario", str(path), "--times", "1",
                 "--seeds", "2", "--workers", "2", "--format", "json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)["scenario"]
    assert data["runs"] == 2 and data["reached"] == 2 and data["ci95"][1] == 1.0
    from gnc.runtime.store import read_table

    table = read_table(out)  # the nominal runs are these cases (no fault), so the store has 2 rows
    assert len(table) == 2 and all(4.5 <= r["reached"] <= 5.5 for r in table)
    assert main(["campaign", str(UNSAFE / "tight_timeout.gn"), "--scenario", str(path), "--sweep"]) == 2


def test_a_scenario_follows_its_faults_into_the_other_tactic(tmp_path, capsys):
    """The nominal flight takes tactic 1; the counterexample's second degradation is in Wait, which
    only the flight with its first fault (the LADAR degraded: tactic 2) enters.  The flight reaches
    the unsafe set through its FAILED disjunct (the counterexample ends in POOR)."""
    path = _scenario(tmp_path, "other_tactic", capsys)
    data = json.loads(path.read_text())
    assert [d["location"] for d in data["degradations"]] == ["ToA", "Wait"]
    assert {"goals": "Wait", "odometry_health": "FAILED"} in data["region"]["any"]
    assert main(["run", str(UNSAFE / "other_tactic.gn"), "--scenario", str(path), "--format", "json"]) == 1
    flown = json.loads(capsys.readouterr().out)["scenario"]
    assert flown["reached"] is True
    assert [p.get("problem") for p in flown["placements"]] == [None, None]


# Three legs under a timing constraint the model misses only by driving at its slowest speed
# (0.1 m/s): the flight's rover (0.5 m/s) meets it, and the explanation names that constraint
# and its span in the flight, not the timed goals (none of them is the region's cause).
TIMING = """use rover
site a = (8, 0)
site b = (8, 8)
site c = (0, 8)
goal Root : maintain position on route
    elaborates L1 then L2 then L3
goal L1 : achieve position at a within 0.5
    duration [0, 120]
goal L2 : achieve position at b within 0.5
    duration [0, 120]
goal L3 : achieve position at c within 0.5
    duration [0, 120]
timing start(L1) -> end(L3) in [0, 180]
"""


def test_a_missed_timing_constraint_is_explained_by_its_span_in_the_flight(tmp_path, capsys):
    gn = tmp_path / "timing.gn"
    gn.write_text(TIMING)
    path = tmp_path / "timing.json"
    assert main(["check", str(gn), "--scenario", str(path)]) == 1
    capsys.readouterr()
    data = json.loads(path.read_text())
    assert data["timings"] == [{"from": "start(L1)", "to": "end(L3)", "bounds": ["0", "180"]}]
    assert "start(L1) -> end(L3)" in data["region"]["reason"]
    assert main(["run", str(gn), "--scenario", str(path)]) == 0
    out = capsys.readouterr().out
    why = [line for line in out.splitlines() if line.strip().startswith("why:")]
    assert len(why) == 1 and "start(L1) -> end(L3) took" in why[0] and "under its bound of 180 s" in why[0]
