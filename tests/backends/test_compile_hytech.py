"""``gnc compile MODEL.hy``: a HyTech model through the automaton targets (canonical HyTech, PHAVer,
Graphviz).  The canonical rewrite is checked to mean the same (same verdict); the PHAVer text is a
golden file (``--update-golden``); the goal-network targets are refused with GN901 and no output."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
HY = ROOT / "examples" / "hytech"
MODELS = ["fig8", "fischer_safe", "railroad_param", "water_level", "gas_burner"]


def _verdict(capsys, path: Path, *extra: str) -> str:
    main(["check", str(path), "--format", "json", "--timeout", "60", *extra])
    return json.loads(capsys.readouterr().out)["verdict"]


@pytest.mark.parametrize("name", ["fig8", "fischer_safe", "water_level"])
def test_canonical_rewrite_has_the_same_verdict(name, tmp_path, capsys):
    out = tmp_path / f"{name}.hy"
    assert main(["compile", str(HY / f"{name}.hy"), "--target", "hytech", "-o", str(out)]) == 0
    assert out.read_text(encoding="utf-8").startswith(f"-- {HY / name}.hy: HyTech model in gnc's canonical layout")
    assert _verdict(capsys, out) == _verdict(capsys, HY / f"{name}.hy")


@pytest.mark.parametrize("name", MODELS)
def test_phaver_translation_golden(name, golden, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # paths in the output are relative to the project
    out = tmp_path / f"{name}.pha"
    assert main(["compile", f"examples/hytech/{name}.hy", "--target", "phaver", "-o", str(out)]) == 0
    golden(f"phaver/hytech_{name}.pha", out.read_text(encoding="utf-8"))


def test_dot_of_a_hytech_model_has_only_its_automata(capsys):
    assert main(["compile", str(HY / "fig8.hy"), "--target", "dot"]) == 0
    out = capsys.readouterr().out
    assert "cluster_network" not in out and 'label="automaton goals"' in out and "digraph" in out


@pytest.mark.parametrize("target", ["ir", "python", "tables"])
def test_goal_network_targets_refuse_a_hytech_model(target, tmp_path, capsys):
    out = tmp_path / "out.txt"
    assert main(["compile", str(HY / "fig8.hy"), "--target", target, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "error[GN901]" in err and "needs a goal network" in err
    assert not out.exists()


def test_a_hytech_model_on_stdin(monkeypatch, capsys):
    import io

    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO((HY / "fig8.hy").read_bytes()), encoding="utf-8"))
    assert main(["compile", "-", "--target", "phaver"]) == 0
    assert "automaton goals" in capsys.readouterr().out


def test_an_invalid_hytech_model_is_a_diagnostic(tmp_path, capsys):
    bad = tmp_path / "bad.hy"
    bad.write_text("var x: clock;\nautomaton a\nsynclabs: ;\ninitially l & x = 0;\nloc l: while x <= 1 wait {}\n")
    out = tmp_path / "bad.pha"
    assert main(["compile", str(bad), "--target", "phaver", "-o", str(out)]) == 2
    assert "error[HY" in capsys.readouterr().err and not out.exists()
