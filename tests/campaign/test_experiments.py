"""Monte Carlo summaries (Wilson intervals), fault combinations and the fault-time sweep's bisection."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.cli import main
from gnc.runtime.campaign import Case, Row
from gnc.runtime.experiments import combination_cases, seeded, summarize, sweep, sweep_grid, wilson

SHORT = str(Path(__file__).parent / "short.gn")


def _row(case: Case, label: str, seed: int = 0, latency=None, alarms=0, where="G1") -> Row:
    outcome, _, rest = label.partition(" ")
    site = rest.removeprefix("at ") if outcome == "completed" else None
    safed_by = rest.removeprefix("by ") if outcome == "safed" else None
    return Row(case.sensor, case.mode, case.t, outcome, site, safed_by, None, True, (), 1.0, 0.0, seed,
               tuple(str(i) for i in case.injections), None, latency, alarms, where if case.sensor else None)


def test_wilson_known_values():
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson(5, 10)
    assert (lo, hi) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    assert wilson(10, 10)[1] == 1.0 and wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson(3, 2)


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_contains_the_rate(kn):
    k, n = kn
    lo, hi = wilson(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_summarize_groups_by_case_and_counts():
    case = Case("gps", "fail", 5.0)
    rows = [_row(case, "safed by G", s, latency=0.5 + 0.1 * s, alarms=int(s == 3)) for s in range(4)]
    rows.append(_row(case, "completed at p2", 4))
    rows.append(_row(Case(None, None, None), "completed at p1", 0))
    summary = summarize(rows)
    assert [s["runs"] for s in summary] == [5, 1]
    first = summary[0]
    assert list(first["outcomes"]) == ["safed by G", "completed at p2"]
    assert first["outcomes"]["safed by G"]["rate"] == 0.8
    assert first["outcomes"]["safed by G"]["ci95"] == list(wilson(4, 5))
    assert first["latency"]["detected"] == 4 and first["latency"]["min"] == 0.5
    assert first["latency"]["median"] == pytest.approx(0.65) and first["latency"]["max"] == pytest.approx(0.8)
    assert first["false_alarms"] == {"total": 1, "runs_with": 1, "rate": 0.2, "ci95": list(wilson(1, 5))}
    assert summary[1]["latency"] is None


def test_seeded_and_combinations():
    cases = [Case("gps", "fail", 1.0)]
    assert seeded(cases, 7, 1) == cases
    assert [c.seed for c in seeded(cases, 7, 3)] == [7, 8, 9]
    combos = combination_cases(["gps", "ladar", "odometry"], ["fail", "degrade"], [1.0, 2.0, 3.0], 2)
    # 6 faults, ordered pairs on distinct sensors: 6 * 4 = 24; increasing time pairs: 3
    assert len(combos) == 24 * 3
    assert all(len(c.injections) == 2 and c.injections[0].t < c.injections[1].t for c in combos)
    assert all(c.injections[0].sensor != c.injections[1].sensor for c in combos)
    pairs = {(c.injections[0].sensor, c.injections[1].sensor) for c in combos}
    assert ("gps", "ladar") in pairs and ("ladar", "gps") in pairs


class FakeRunner:
    """Outcome a step function of the injection time: label k on [b_k, b_{k+1})."""

    seed = 0

    def __init__(self, bounds, labels):
        self.bounds, self.labels, self.calls = bounds, labels, 0

    def run(self, cases):
        self.calls += len(cases)
        out = []
        for c in cases:
            k = sum(1 for b in self.bounds if c.t >= b)
            out.append(_row(c, self.labels[k], where="G"))
        return out


def test_sweep_brackets_every_boundary_within_the_resolution():
    runner = FakeRunner([3.33, 7.071, 7.9], ["completed at p2", "safed by P1", "completed at p1", "timeout"])
    res = sweep(runner, ["gps"], ["fail"], duration=10.0, step=1.0, resolution=0.05)
    iv = [(i.lo, i.hi, i.label.split(",")[0]) for i in res.intervals]
    assert [i[2] for i in iv] == ["completed at p2", "safed by P1", "completed at p1", "timeout"]
    for (lo, hi, _), true in zip(iv[1:], [3.33, 7.071, 7.9]):
        assert true <= lo <= true + 0.05 + 1e-9
    assert iv[0][0] == 0.0 and iv[-1][1] == 10.0
    assert len(res.boundaries) == 3 and res.runs == runner.calls


def test_event_times_catch_a_window_narrower_than_the_grid():
    runner = FakeRunner([12.9, 13.6], ["completed at p2", "safed by P1", "safed by P1 later"])
    blind = sweep(runner, ["gps"], ["fail"], 20.0, step=1.0, resolution=0.1)
    assert [i.label.split(",")[0] for i in blind.intervals] == ["completed at p2", "safed by P1", "safed by P1 later"]
    runner = FakeRunner([13.6, 13.9], ["a", "b", "a"])  # a window [13.6, 13.9) between two grid points
    missed = sweep(runner, ["gps"], ["fail"], 20.0, step=1.0, resolution=0.1)
    assert [i.label.split(",")[0] for i in missed.intervals] == ["a"]
    found = sweep(runner, ["gps"], ["fail"], 20.0, step=1.0, resolution=0.1, event_times=[13.9])
    labels = [(i.lo, i.hi, i.label.split(",")[0]) for i in found.intervals]
    assert [lab for *_, lab in labels] == ["a", "b", "a"]
    assert 13.6 <= labels[1][0] <= 13.7 and 13.9 <= labels[1][1] <= 14.0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.5, 19.5), min_size=0, max_size=4, unique=True))
def test_sweep_finds_boundaries_separated_by_more_than_the_step(bounds):
    bounds = sorted(round(b, 3) for b in bounds)
    if any(b - a <= 1.0 for a, b in zip(bounds, bounds[1:])):
        return
    labels = [f"L{k}" for k in range(len(bounds) + 1)]
    res = sweep(FakeRunner(bounds, labels), ["s"], ["fail"], 20.0, step=1.0, resolution=0.1)
    assert len(res.intervals) == len(bounds) + 1
    for iv, b in zip(res.intervals[1:], bounds):
        assert b <= iv.lo <= b + 0.1 + 1e-9


def test_sweep_grid_has_the_uniform_grid_and_points_before_events():
    g = sweep_grid(5.0, 1.0, [3.6])
    assert g == [0.0, 1.0, 2.0, 3.0, 3.1, 3.55, 4.0, 4.5, 4.95]


def test_monte_carlo_cli(capsys):
    assert main(["campaign", SHORT, "--times", "1", "--seeds", "2", "--sensors", "gps", "--modes", "fail",
                 "--workers", "2", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["rows"]) == 2 + 2 and {r["seed"] for r in data["rows"]} == {0, 1}
    fault = next(s for s in data["summary"] if s["injections"])
    assert fault["runs"] == 2 and sum(o["count"] for o in fault["outcomes"].values()) == 2
    assert fault["latency"]["detected"] == 2 and 0 < fault["latency"]["min"] < 3
    assert main(["campaign", SHORT, "--times", "1", "--seeds", "2", "--sensors", "gps", "--modes", "fail",
                 "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "95% CI" in out and "gps_fail@t=" in out


def test_faults_2_cli(capsys):
    assert main(["campaign", SHORT, "--times", "2", "--faults", "2", "--sensors", "gps,ladar", "--modes", "fail",
                 "--workers", "2", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert len(rows) == 1 + 2  # (gps, ladar) and (ladar, gps) at (t1, t2)
    assert sorted(len(r["injections"]) for r in rows) == [0, 2, 2]


@pytest.mark.parametrize("argv, code", [
    (["--sensors", "gpz"], "RT020"), (["--modes", "melt"], "RT002"), (["--modes", "fail(2)"], "RT007"), (["--seeds", "0"], "RT020"),
    (["--faults", "4"], "RT020"), (["--sweep", "--faults", "2"], "RT020"), (["--resume"], "RT020"),
])
def test_bad_options_are_diagnostics(capsys, argv, code):
    assert main(["campaign", SHORT, *argv]) == 2
    assert f"error[{code}]" in capsys.readouterr().err


def test_sweep_cli_on_the_short_mission(capsys):
    """gps fail on the short mission: p2 early, the late window just before GetToP1 starts, safing after."""
    assert main(["campaign", SHORT, "--sweep", "--sensors", "gps", "--modes", "fail", "--sweep-step", "2",
                 "--workers", "2", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    intervals = data["sweep"]["intervals"]
    labels = [i["label"] for i in intervals]
    assert labels[0] == "completed at p2, fault during GetToC1"
    late = [i for i in intervals if i["late"] == "GetToP1"]
    assert len(late) == 1 and late[0]["hi"] - late[0]["lo"] < 2.0
    assert any(lab == "safed by GetToP1, fault during GetToP1" for lab in labels)
