"""One registry of diagnostic codes (``gnc.codes``) and ``gnc explain CODE``.

The registry and the source name the same codes: a code emitted anywhere in ``src/gnc`` has an
entry, and an entry no code emits is stale.  Every code the docs cite is in the registry.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gnc.codes import CODES

ROOT = Path(__file__).resolve().parents[2]
CODE = re.compile(r"\b(?:GN|HY|RT)\d{3}\b")


def _source_codes() -> set[str]:
    used: set[str] = set()
    for path in (ROOT / "src" / "gnc").rglob("*"):
        if path.is_file() and path.suffix in (".py", ".j2", ".lark") and path.name != "codes.py":
            used |= set(CODE.findall(path.read_text(encoding="utf-8")))
    return used


def test_every_code_in_the_source_is_in_the_registry():
    assert sorted(_source_codes() - set(CODES)) == []


def test_every_code_in_the_registry_is_used_in_the_source():
    assert sorted(set(CODES) - _source_codes()) == []


def test_every_code_the_docs_cite_is_in_the_registry():
    cited = {c for path in (ROOT / "docs").glob("*.md") for c in CODE.findall(path.read_text(encoding="utf-8"))}
    assert sorted(cited - set(CODES)) == []


def test_entries_have_a_meaning_and_an_explanation():
    for code, entry in CODES.items():
        assert entry.code == code and CODE.fullmatch(code)
        assert entry.summary and "\n" not in entry.summary
        assert len(entry.explanation) > len(entry.summary) / 2, code


@pytest.mark.parametrize("code", ["GN210", "gn210", "HY202", "RT044"])
def test_explain_prints_the_entry(gnc, code):
    run = gnc("explain", code)
    assert run.status == 0 and run.err == ""
    entry = CODES[code.upper()]
    assert run.out.startswith(f"{entry.code}: {entry.summary}\n\n")
    assert " ".join(run.out.split("\n\n", 1)[1].split()) == " ".join(entry.explanation.split())


def test_an_unknown_code_is_a_diagnostic(gnc):
    run = gnc("explain", "GN211")
    assert run.status == 2 and run.out == ""
    assert "error[GN901]" in run.err and "unknown diagnostic code 'GN211'" in run.err and "GN221" in run.err
    assert "Traceback" not in run.err
