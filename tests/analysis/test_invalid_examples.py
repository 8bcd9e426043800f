"""Golden tests of the front end's output on every example.

* every ``examples/invalid/*.gn``: ``gnc check --static`` exits 2, the diagnostic codes are the
  ones its ``# expect:`` lines document (in order), and the rendered text is exactly the golden
  ``tests/golden/diagnostics/<name>.txt``;
* every valid ``examples/*.gn``: ``gnc compile --target ir`` and ``gnc check --static`` print
  exactly ``tests/golden/ir/<name>.txt`` and ``tests/golden/check/<name>.txt``.

``pytest tests/analysis --update-golden`` rewrites the golden files after an intended change.
"""

from __future__ import annotations

import re

import pytest

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# Files whose current diagnostics differ from the documented ones because of a known bug
# (each entry says which); strict, so the fix is noticed and the entry removed.
KNOWN_BUGS: dict[str, str] = {}

_CODE = re.compile(r"^\S.*?: error\[(GN\d{3})\]", re.MULTILINE)

_EXPECT = re.compile(r"^#\s*expect:\s*(GN\d{3})\s*$")

INVALID = sorted((ROOT / "examples" / "invalid").glob("*.gn"))
VALID = sorted((ROOT / "examples").glob("*.gn"))


def expected_codes(path: Path) -> list[str]:
    """The ``# expect: GNxxx`` lines of the leading comment of an invalid example, in order."""
    codes = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        m = _EXPECT.match(line)
        if m:
            codes.append(m.group(1))
    return codes


def _ids(paths):
    return [p.stem for p in paths]


def test_there_are_enough_examples():
    assert len(INVALID) >= 15
    assert len(VALID) >= 4
    for path in INVALID:
        assert expected_codes(path), f"{path.name} documents no '# expect: GNxxx' line"


@pytest.mark.parametrize("path", INVALID, ids=_ids(INVALID))
def test_invalid_example_is_rejected_with_its_golden_diagnostics(path, gnc, golden):
    run = gnc("check", f"examples/invalid/{path.name}", "--static")
    assert run.status == 2, run.err
    assert run.out == ""
    assert "Traceback" not in run.err and "internal error" not in run.err
    golden(f"diagnostics/{path.stem}.txt", run.err)


@pytest.mark.parametrize("path", INVALID, ids=_ids(INVALID))
def test_invalid_example_reports_the_documented_codes(path, gnc, request):
    if path.stem in KNOWN_BUGS:
        request.applymarker(pytest.mark.xfail(reason=KNOWN_BUGS[path.stem], strict=True))
    run = gnc("check", f"examples/invalid/{path.name}", "--static")
    assert _CODE.findall(run.err) == expected_codes(path)
    errors = len(expected_codes(path))
    assert run.err.rstrip().endswith(f"gnc: {errors} error{'s' if errors != 1 else ''} found")


@pytest.mark.parametrize("path", INVALID, ids=_ids(INVALID))
def test_invalid_example_json_diagnostics(path, gnc):
    import json

    run = gnc("check", f"examples/invalid/{path.name}", "--static", "--format", "json")
    assert run.status == 2
    data = json.loads(run.out)
    assert set(data) >= {"valid", "time_points", "groups", "state_variables", "diagnostics"}  # schema v1 adds keys
    assert data["valid"] is False
    codes = [d["code"] for d in data["diagnostics"]]
    text = gnc("check", f"examples/invalid/{path.name}", "--static")
    assert codes == _CODE.findall(text.err)
    for d in data["diagnostics"]:
        assert {"code", "severity", "message", "span", "label", "notes", "help"} <= set(d)
        assert d["span"] is None or d["span"]["file"].endswith(".gn")


@pytest.mark.parametrize("path", VALID, ids=_ids(VALID))
def test_ir_golden(path, gnc, golden):
    run = gnc("compile", f"examples/{path.name}", "--target", "ir")
    assert run.status == 0, run.err
    assert run.err == ""
    golden(f"ir/{path.stem}.txt", run.out)


@pytest.mark.parametrize("path", VALID, ids=_ids(VALID))
def test_check_static_golden(path, gnc, golden):
    run = gnc("check", f"examples/{path.name}", "--static")
    assert run.status == 0, run.err
    assert run.out.startswith(f"examples/{path.name}: valid goal network")
    golden(f"check/{path.stem}.txt", run.out)


TARGETS = ("hytech", "tables", "dot")


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("path", VALID, ids=_ids(VALID))
def test_every_implemented_target_accepts_every_valid_example(path, target, gnc):
    run = gnc("compile", f"examples/{path.name}", "--target", target)
    assert run.status == 0, run.err
    assert f"examples/{path.name}" in run.out  # generated text says where it came from


@pytest.mark.parametrize("path", INVALID[:5], ids=_ids(INVALID[:5]))
def test_targets_reject_invalid_examples(path, gnc):
    for target in TARGETS:
        run = gnc("compile", f"examples/invalid/{path.name}", "--target", target)
        assert run.status == 2 and run.out == "" and "error[GN" in run.err
