"""Golden files per backend (``tests/golden/<target>/``): every valid example through hytech, phaver,
tables, dot and python.

``pytest --update-golden`` rewrites them; review the diff like code.
"""

from pathlib import Path

import pytest

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.gn"))
TARGETS = {"hytech": "hy", "phaver": "pha", "tables": "md", "dot": "dot", "python": "py"}


@pytest.mark.parametrize("target", sorted(TARGETS))
@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_backend_golden(example, target, golden, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # paths in the output are relative to the project
    out = tmp_path / f"out.{TARGETS[target]}"
    assert main(["compile", str(example.relative_to(ROOT)), "--target", target, "-o", str(out)]) == 0
    golden(f"{target}/{example.stem}.{TARGETS[target]}", out.read_text(encoding="utf-8"))


def test_hytech_output_is_checked_by_the_reader(tmp_path, monkeypatch):
    """What gnc emits is itself valid input: read back, with no diagnostics."""
    from gnc.parser.hytech import read_hytech

    monkeypatch.chdir(ROOT)
    for example in EXAMPLES:
        out = tmp_path / f"{example.stem}.hy"
        assert main(["compile", str(example.relative_to(ROOT)), "--target", "hytech", "-o", str(out)]) == 0
        system = read_hytech(out.read_text(), str(out))
        assert system.automaton("goals").locations


def test_generated_python_module_flies_the_mission(tmp_path, monkeypatch):
    import runpy

    monkeypatch.chdir(ROOT)
    module = tmp_path / "two_sites.py"
    assert main(["compile", "examples/two_sites.gn", "--target", "python", "-o", str(module)]) == 0
    namespace = runpy.run_path(str(module))
    assert namespace["main"](["--format", "json", "--inject", "gps_fail@t=3"]) == 0
