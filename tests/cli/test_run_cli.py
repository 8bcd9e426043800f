"""``gnc run`` and ``gnc campaign`` from the command line: exit codes, JSON shape, trace and plot files."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import pytest

from gnc.cli import main
from gnc.pipeline import analyse_file
from gnc.runtime.campaign import Case, campaign_cases, injection_times, run_cases

ROOT = Path(__file__).resolve().parents[2]
PAPER = str(ROOT / "examples" / "two_sites.gn")


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_run_json_shape(capsys):
    assert main(["run", PAPER, "--format", "json", "--seed", "1"]) == 0
    data = _json(capsys)
    assert data["outcome"] == "completed" and data["site"] == "p1" and data["reached"] == ["c1", "p1"]
    assert data["locations"] == ["GetToC1", "GetToP1"]
    assert data["corridor_ok"] is True and data["failed_goal"] is None and data["seed"] == 1
    assert {leg["leg"] for leg in data["legs"]} == {"start->c1", "c1->p1"}
    assert data["real_time_factor"] > 0 and data["t_end"] > 15
    kinds = {e["kind"] for e in data["events"]}
    assert {"elaborate", "start", "achieve", "success"} <= kinds
    assert all(set(e) == {"t", "kind", "message", "goal"} for e in data["events"])


def test_run_safed_is_exit_0_and_says_why(capsys):
    assert main(["run", PAPER, "--inject", "gps_fail@t=16"]) == 0
    out = capsys.readouterr().out
    assert "result: safed at t = " in out and "GetToP1 failed" in out
    assert "Safing: stop and hold" in out and "gps_health GOOD -> FAILED" in out


def test_run_text_reports_reelaboration(capsys):
    assert main(["run", PAPER, "--inject", "gps_degrade@t=5"]) == 0
    out = capsys.readouterr().out
    assert "GetToC2 re-elaborates" in out and "reached p2" in out
    assert "real-time factor" in out


def test_trace_files(tmp_path, capsys):
    path = tmp_path / "run.csv"
    assert main(["run", PAPER, "--inject", "gps_fail@t=16", "--trace", str(path), "--format", "json"]) == 0
    assert _json(capsys)["trace"] == str(path)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert {"t", "true_x", "est_x", "location", "level_system_health", "health_gps"} <= set(rows[0])
    assert rows[-1]["level_gps_health"] == "0"  # FAILED
    pq = tmp_path / "run.parquet"
    assert main(["run", PAPER, "--trace", str(pq), "--max-time", "2"]) == 3  # budget: inconclusive
    from pyarrow import parquet

    table = parquet.read_table(pq)
    assert "location" in table.column_names and table.num_rows >= 20


def test_plots_written(tmp_path, capsys):
    prefix = tmp_path / "fig" / "gps"
    assert main(["run", PAPER, "--inject", "gps_fail@t=5", "--plot", str(prefix)]) == 0
    for suffix in ("_position.png", "_health.png"):
        data = Path(f"{prefix}{suffix}").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


@pytest.mark.parametrize("inject, code, hint", [
    ("gsp_fail@t=3", "RT004", "did you mean 'gps'"),
    ("gps_fial@t=3", "RT002", "did you mean 'fail'"),
    ("gps_fail@3", "RT001", None),
])
def test_bad_inject_is_exit_2_with_a_diagnostic(capsys, inject, code, hint):
    assert main(["run", PAPER, "--inject", inject]) == 2
    err = capsys.readouterr().err
    assert f"error[{code}]" in err
    if hint:
        assert hint in err


@pytest.mark.parametrize("command", ["run", "campaign"])
@pytest.mark.parametrize("option", [("--seed", "-1"), ("--max-time", "-1"), ("--max-time", "0"),
                                    ("--max-time", "nan"), ("--max-time", "inf")])
def test_bad_seed_or_budget_is_rt020_not_an_internal_error(capsys, command, option):
    assert main([command, PAPER, *option]) == 2
    err = capsys.readouterr().err
    assert "error[RT020]" in err and option[0] in err
    assert "internal error" not in err


def test_campaign_json(capsys):
    assert main(["campaign", PAPER, "--times", "2", "--workers", "1", "--format", "json"]) == 0
    data = _json(capsys)
    rows = data["rows"]
    assert len(rows) == 1 + 3 * 2 * 2 and len(data["times"]) == 2
    nominal = rows[0]
    assert nominal["sensor"] is None and nominal["outcome"] == "completed" and nominal["site"] == "p1"
    early, _ = data["times"]
    for row in rows[1:]:
        assert row["corridor_ok"] is True
        if row["sensor"] != "gps":
            assert (row["outcome"], row["site"]) == ("completed", "p1"), row
        elif row["t"] == early:
            assert (row["outcome"], row["site"]) == ("completed", "p2"), row
        else:
            assert (row["outcome"], row["safed_by"]) == ("safed", "GetToP1"), row


def test_campaign_text_table(capsys):
    assert main(["campaign", PAPER, "--times", "1", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0].split()
    assert header[:4] == ["sensor", "mode", "t", "(s)"] and "corridor" in header
    assert "7 runs" in out


def test_process_pool_gives_the_same_rows():
    report = analyse_file(PAPER)
    cases = [Case(None, None, None), Case("gps", "fail", 16.0)]
    local = run_cases(report, cases, seed=2, workers=1)
    pooled = run_cases(report, cases, seed=2, workers=2)
    strip = [dataclasses.replace(r, wall_time=0.0) for r in local]
    assert [dataclasses.replace(r, wall_time=0.0) for r in pooled] == strip
    assert [r.outcome for r in local] == ["completed", "safed"]


def test_campaign_cases_and_times():
    assert injection_times(24.0, 5) == (4.0, 8.0, 12.0, 16.0, 20.0)
    cases = campaign_cases(["gps", "ladar"], (1.0, 2.0))
    assert len(cases) == 8 and cases[0] == Case("gps", "fail", 1.0) and cases[-1] == Case("ladar", "degrade", 2.0)
    with pytest.raises(ValueError):
        injection_times(0.0, 5)


def test_dask_option_without_dask_is_a_diagnostic(capsys):
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        assert main(["campaign", PAPER, "--dask", "tcp://127.0.0.1:8786"]) == 2
        assert "error[RT021]" in capsys.readouterr().err
    else:
        pytest.skip("dask.distributed is installed")
