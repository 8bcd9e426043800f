"""The campaign results store: atomic per-case files, resume, the lock, signals, no orphan workers."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gnc.cli import main
from gnc.runtime.campaign import Case, Progress, Row, case_key
from gnc.runtime.faults import Injection
from gnc.runtime.store import Store, read_table

HERE = Path(__file__).parent
SHORT = str(HERE / "short.gn")
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def _strip(rows):
    return sorted((tuple(r["injections"]), r["seed"], r["outcome"], r["site"], r["safed_by"], r["t_fail"],
                   r["t_end"], r["latency"], r["false_alarms"]) for r in rows)


def test_out_writes_a_manifest_case_files_and_a_table(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["campaign", SHORT, "--times", "1", "--workers", "2", "--out", str(out), "--format", "json"]) == 0
    data = _json(capsys)
    assert data["runs"] == 7 and data["flown"] == 7
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["format"] == "gnc-campaign/1" and manifest["mission"]["file"] == "short.gn"
    assert len(manifest["mission"]["sha256"]) == 64 and manifest["seeds"] == [0]
    assert manifest["options"]["times"] == 1 and manifest["gnc_version"]
    assert len(list((out / "cases").glob("*.json"))) == 7
    assert not list((out / "cases").glob(".*"))  # no temporary file left
    table = read_table(out)
    assert len(table) == 7 and {r["label"] for r in table} >= {"completed at p1"}
    assert _strip([r | {"injections": r["injections"].split(";") if r["injections"] else []} for r in table]) \
        == _strip(data["rows"])


def test_resume_runs_only_what_is_missing_and_refuses_another_campaign(tmp_path, capsys):
    out = tmp_path / "c"
    args = ["campaign", SHORT, "--times", "1", "--workers", "1", "--out", str(out), "--format", "json"]
    assert main(args) == 0
    first = _json(capsys)
    victims = sorted((out / "cases").glob("*.json"))[:2]
    for v in victims:
        v.unlink()
    assert main(args) == 2  # results there, no --resume
    assert '"RT032"' in capsys.readouterr().out
    assert main(args + ["--resume"]) == 0
    again = _json(capsys)
    assert again["flown"] == 2 and _strip(again["rows"]) == _strip(first["rows"])
    assert main(args[:3] + ["2"] + args[4:-2] + ["--resume"]) == 2  # --times 2: another campaign
    err = capsys.readouterr().err
    assert "error[RT033]" in err and "options.times: 1 there, 2 here" in err
    other = tmp_path / "other.gn"
    other.write_text(Path(SHORT).read_text().replace("(2, 1.5)", "(2, 1.6)"))
    assert main(["campaign", str(other), "--times", "1", "--out", str(out), "--resume"]) == 2
    assert "mission" in capsys.readouterr().err


def test_a_locked_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "c"
    with Store(out, {"mission": {}, "options": {}}):
        assert main(["campaign", SHORT, "--times", "1", "--workers", "1", "--out", str(out)]) == 2
        assert "error[RT031]" in capsys.readouterr().err
    assert not (out / "rows.parquet").exists()


def test_out_that_is_a_file_is_a_diagnostic(tmp_path, capsys):
    f = tmp_path / "f"
    f.write_text("x")
    assert main(["campaign", SHORT, "--times", "1", "--out", str(f)]) == 2
    assert "error[RT030]" in capsys.readouterr().err


def test_without_pyarrow_the_table_is_csv_with_a_note(tmp_path, monkeypatch, capsys):
    import gnc.runtime.store as store

    monkeypatch.setattr(store, "have_pyarrow", lambda: False)
    out = tmp_path / "c"
    assert main(["campaign", SHORT, "--times", "1", "--workers", "1", "--out", str(out)]) == 0
    assert "pip install 'gnc[parquet]'" in capsys.readouterr().err
    assert (out / "rows.csv").exists() and not (out / "rows.parquet").exists()
    assert len(read_table(out / "rows.csv")) == 7


def test_case_keys_depend_on_every_injection_and_the_seed():
    a = Case("gps", "fail", 1.0)
    assert case_key(a, 0) == case_key(Case.of([Injection("gps", "fail", 1.0)]), 0)
    assert case_key(a, 0) != case_key(a, 1) != case_key(Case("gps", "fail", 1.0, (), 2), 1)
    assert case_key(a, 0) != case_key(Case("gps", "fail", 1.0, (Injection("ladar", "fail", 2.0),)), 0)
    assert case_key(Case(None, None, None), 0) != case_key(a, 0)


def test_row_json_round_trip():
    row = Row("gps", "fail", 1.0, "safed", None, "GetToP1", 2.0, True, ("a", "b"), 3.0, 0.1, 4,
              ("gps_fail@t=1",), 1.5, 0.5, 1)
    assert Row.from_json(json.loads(json.dumps(row.to_json()))) == row
    assert row.label == "safed by GetToP1"


def test_progress_line_and_quiet_when_not_a_tty(capsys):
    import io

    buf = io.StringIO()
    p = Progress(buf)
    p.add(10)
    p.step()
    p.close()
    assert buf.getvalue() == ""  # not a TTY
    p = Progress(buf, enabled=True)
    p.add(10, cached=4)
    p.step(2)
    line = p.line()
    assert "6/10 cases" in line and "4 resumed" in line and "/s" in line and "ETA" in line
    p.close()
    assert buf.getvalue().endswith("\n") and "\r" in buf.getvalue()


# ---------------------------------------------------------------------------- signals


def _children(pid: int) -> list[int]:
    try:
        return [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start(out: Path, times: int, extra=()) -> subprocess.Popen:
    # 1 + 6 times runs; --max-time 3 keeps them short (each ends "timeout": a complete campaign exits 3)
    env = dict(os.environ, PYTHONPATH=SRC)
    cmd = [sys.executable, "-m", "gnc", "campaign", SHORT, "--times", str(times), "--workers", "2", "--out", str(out),
           "--max-time", "3", "--format", "json", *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_cases(p: subprocess.Popen, out: Path, n: int) -> list[int]:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "cases").is_dir() and len(list((out / "cases").glob("*.json"))) >= n:
            return _children(p.pid)
        if p.poll() is not None:
            pytest.fail(f"the campaign ended early: {p.returncode} {p.stderr.read()}")
        time.sleep(0.02)
    pytest.fail("the campaign made no progress")


def _gone(pids, timeout=10.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        left = [k for k in pids if _alive(k)]
        if not left:
            return []
        time.sleep(0.05)
    return left


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig, code, times", [(signal.SIGINT, 130, 20), (signal.SIGTERM, 143, 3),
                                              (signal.SIGKILL, -9, 3)])
def test_killed_midway_then_resumed_loses_nothing_and_leaves_no_process(tmp_path, sig, code, times):
    """A campaign (121 runs for SIGINT) killed midway: finished cases kept, workers gone, --resume completes it."""
    out = tmp_path / "c"
    total = 1 + 6 * times
    first = 10 if times > 5 else 3
    p = _start(out, times)
    kids = _wait_for_cases(p, out, first)
    assert kids, "no worker processes"
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert _gone(kids) == [], "worker processes outlived the campaign"
    kept = {f.name: f.read_text() for f in (out / "cases").glob("*.json")}
    assert first <= len(kept) < total
    if sig != signal.SIGKILL:
        assert f"{len(kept)} finished cases kept" in err
        assert len(read_table(out)) == len(kept)
    p = _start(out, times, ["--resume"])
    stdout, err = p.communicate(timeout=120)
    assert p.returncode == 3, err
    data = json.loads(stdout)
    assert data["runs"] == total and data["flown"] == total - len(kept)
    for name, text in kept.items():  # no finished case lost or rewritten
        assert (out / "cases" / name).read_text() == text
    assert len(list((out / "cases").glob("*.json"))) == total and len(read_table(out)) == total


# ---------------------------------------------------------------------------- dask


def test_dask_local_cluster_gives_the_same_table_as_a_local_pool(tmp_path, capsys):
    distributed = pytest.importorskip("dask.distributed")
    args = ["campaign", SHORT, "--times", "2", "--format", "json"]
    assert main(args + ["--workers", "2"]) == 0
    local = _json(capsys)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "c"
        assert main(args + ["--dask", cluster.scheduler_address, "--out", str(out)]) == 0
        remote = _json(capsys)
        # the same store semantics: a resumed Dask campaign flies nothing again
        assert main(args + ["--dask", cluster.scheduler_address, "--out", str(out), "--resume"]) == 0
        assert _json(capsys)["flown"] == 0
    assert [r["outcome"] for r in remote["rows"]] == [r["outcome"] for r in local["rows"]]
    assert _strip(remote["rows"]) == _strip(local["rows"])
    assert remote["times"] == local["times"]
