"""`gnc check FILE.hy` end to end: exit codes, text and JSON answers, diagnostics."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from gnc.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
SRC = Path(__file__).resolve().parents[2] / "src"


def run(capsys, *argv):
    code = main(["check", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_fig8_safe_text(capsys):
    code, out, err = run(capsys, DATA / "fig8.hy")
    assert code == 0
    assert "safe: no unsafe state is reachable for any parameter values" in out
    assert "unsafe parameters: none" in out
    assert "warning[HY201]: health cannot take 'Fair' from GOOD to FAIR while goals is in GetToC1, GetToP2" in err


def test_unsafe_json_contract(capsys):
    code, out, _err = run(capsys, DATA / "param_window.hy", "--format", "json", "--engine", "paths")
    assert code == 1
    data = json.loads(out)
    assert set(data) >= {"verdict", "counterexample", "unsafe_parameters", "warnings", "stats"}
    assert data["verdict"] == "unsafe"
    cex = data["counterexample"]
    assert set(cex) == {"parameters", "steps"} and set(cex["parameters"]) == {"a", "b"}
    for k, step in enumerate(cex["steps"]):
        assert set(step) == {"locations", "entry", "dwell", "exit", "jump"}
        assert set(step["entry"]) == set(step["exit"]) == {"x", "a", "b"}
        assert all(isinstance(v, str) for v in step["entry"].values())
        last = k == len(cex["steps"]) - 1
        assert (step["jump"] is None) == last
        if not last:
            assert step["jump"] == {"label": None, "automata": ["A"]}
    assert data["unsafe_parameters"] == [["a >= 2", "b >= 2"]]
    assert data["stats"]["engine"] == "paths"


def test_inconclusive_exit_3(capsys):
    code, out, _ = run(capsys, DATA / "cyclic.hy", "--engine", "paths", "--max-states", "10")
    assert code == 3 and "inconclusive: more than 10 symbolic states" in out


def test_invalid_input_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.hy"
    bad.write_text("var x: analog;\nautomaton A\nsynclabs: ;\ninitially L;\nloc L: while y <= 1 wait {}\nend\n")
    code, _out, err = run(capsys, bad)
    assert code == 2
    assert "bad.hy:5:14: error[HY101]: undeclared variable 'y'" in err
    assert "^" in err


def test_missing_file_exit_2(capsys, tmp_path):
    code, _out, err = run(capsys, tmp_path / "none.hy")
    assert code == 2 and "cannot read" in err


def test_bad_bounds_are_usage_errors(capsys):
    assert run(capsys, DATA / "fig8.hy", "--max-states", "0")[0] == 2
    assert run(capsys, DATA / "fig8.hy", "--timeout", "-1")[0] == 2


def test_fixpoint_engine_missing_is_a_usage_error(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ppl", None)  # pplpy missing: import fails
    code, _out, err = run(capsys, DATA / "fig8.hy", "--engine", "fixpoint")
    assert code == 2 and "error[GN910]: the fixpoint engine needs the package 'pplpy'" in err


@pytest.mark.skipif(importlib.util.find_spec("gnc.backends.reach.fixpoint") is None, reason="no fixpoint engine")
def test_auto_hands_cycles_to_the_fixpoint_engine(capsys):
    code, out, _ = run(capsys, DATA / "cyclic_clock.hy")
    assert code == 0 and "(fixpoint engine)" in out


def test_both_engines_agree_on_fig8(capsys):
    pytest.importorskip("ppl")
    code, out, _ = run(capsys, DATA / "fig8.hy", "--engine", "both")
    assert code == 0 and "safe" in out


def test_whole_command_in_a_fresh_process():
    # the real thing, as a user runs it (the speed figure itself is measured in bench/)
    proc = subprocess.run([sys.executable, "-m", "gnc", "check", str(DATA / "fig8.hy"), "--format", "json"],
                          capture_output=True, text=True, env={"PYTHONPATH": str(SRC)}, timeout=60)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["verdict"] == "safe" and data["unsafe_parameters"] == "none"
    assert any(w["code"] == "HY201" for w in data["warnings"])
