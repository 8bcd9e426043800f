"""Every `gnc check --format json` output follows docs/check-output.schema.json (schema version 1).

Valid and invalid inputs, goal networks and HyTech models, `--static` and the verification,
several files, usage errors: each through the CLI entry point, each validated.  (The verification
JSON of every shipped goal network is validated by tests/cli/test_install_contract.py, which
runs them anyway.)
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import pytest

from gnc.cli import main

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "docs" / "check-output.schema.json").read_text(encoding="utf-8"))
HY = sorted((ROOT / "examples" / "hytech").glob("*.hy"))
GN = sorted((ROOT / "examples").glob("*.gn"))
INVALID = sorted((ROOT / "examples" / "invalid").glob("*.gn"))


def validate(data) -> None:
    jsonschema.Draft202012Validator(SCHEMA).validate(data)


def run_json(capsys, *argv):
    code = main(["check", *map(str, argv), "--format", "json"])
    out = capsys.readouterr().out
    data = json.loads(out)
    validate(data)
    return code, data


def test_the_schema_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$defs"]["check"]["properties"]["schema_version"] == {"const": 1}


def _gnc_args(path: Path) -> list[str]:
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("-- GNC-ARGS:"):
            return shlex.split(line.split(":", 1)[1])
    return []


@pytest.mark.parametrize("path", HY, ids=lambda p: p.name)
def test_every_hytech_example(capsys, path):
    code, data = run_json(capsys, path, *_gnc_args(path))
    assert data["kind"] == "hytech" and data["mode"] == "verify" and data["valid"] is True
    assert {"safe": 0, "unsafe": 1, "inconclusive": 3}[data["verdict"]] == code


def test_static_of_every_example_at_once(capsys):
    code, data = run_json(capsys, *GN, *HY, "--static")
    assert code == 0 and len(data) == len(GN) + len(HY)
    assert all(d["mode"] == "static" and d["valid"] and d["verdict"] is None for d in data)


@pytest.mark.parametrize("path", [GN[0], HY[0]], ids=["gn", "hy"])
def test_static_of_one_file_is_one_object(capsys, path):
    code, data = run_json(capsys, path, "--static")
    assert code == 0 and isinstance(data, dict)


def test_every_invalid_example(capsys):
    code, data = run_json(capsys, *INVALID, "--static")
    assert code == 2 and all(d["valid"] is False for d in data)
    for path in INVALID[:3]:  # without --static too
        code, one = run_json(capsys, path)
        assert code == 2 and one["valid"] is False and one["mode"] == "verify"


def test_invalid_hytech_model(capsys, tmp_path):
    bad = tmp_path / "bad.hy"
    bad.write_text("var x: analog;\nautomaton A\nsynclabs: ;\ninitially L;\nloc L: while y <= 1 wait {}\nend\n")
    code, data = run_json(capsys, bad)
    assert code == 2 and data["kind"] == "hytech" and data["diagnostics"][0]["code"] == "HY101"


def test_usage_error_and_missing_file(capsys, tmp_path):
    code, data = run_json(capsys, HY[0], "--timeout", "nan")
    assert code == 2 and data["diagnostics"][0]["code"] == "GN901"
    code, data = run_json(capsys, tmp_path / "missing.gn")
    assert code == 2 and data["valid"] is False


def test_both_engines_and_a_timeout(capsys):
    code, data = run_json(capsys, ROOT / "examples" / "hytech" / "fig8_m2_relaxed_entry_guard.hy", "--engine", "both")
    assert code == 1 and data["agree"] is True and len(data["engines"]) == 2
    # the path engine cannot prove a cyclic model safe: the bound stops it
    code, data = run_json(capsys, ROOT / "examples" / "hytech" / "water_level_param.hy", "--engine", "paths",
                          "--timeout", "0.3")
    assert code in (1, 3) and (code == 1 or data["unsafe_parameters"] is None)
    code, data = run_json(capsys, ROOT / "examples" / "hytech" / "water_level.hy", "--engine", "paths",
                          "--timeout", "0.3")
    assert code == 3 and data["verdict"] == "inconclusive" and data["reason"]


def test_the_schema_rejects_a_contradiction():
    """The schema itself forbids what issue 7 calls contradictions."""
    unsafe_none = {"schema_version": 1, "file": "m.hy", "kind": "hytech", "mode": "verify", "valid": True,
                   "verdict": "unsafe", "diagnostics": [], "reason": None, "counterexample": None,
                   "unsafe_parameters": "none", "unsafe_parameters_complete": True, "warnings": [],
                   "stats": {"engine": "paths", "symbolic_states": 1, "locations_reached": 1,
                             "locations_total": 1, "iterations": 1, "seconds": 0.1},
                   "engines": None, "agree": None}
    with pytest.raises(jsonschema.ValidationError):
        validate(unsafe_none)
    inconclusive_region = dict(unsafe_none, verdict="inconclusive", unsafe_parameters=[["a > 1"]])
    with pytest.raises(jsonschema.ValidationError):
        validate(inconclusive_region)
    validate(dict(unsafe_none, unsafe_parameters=[["a > 1"]]))
