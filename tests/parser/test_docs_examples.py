"""The ```gn blocks of docs/language.md are real: each parses, and fmt leaves its meaning alone."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gnc.parser.goalnet import parse_text
from gnc.parser.printer import format_module
from gnc.pipeline import analyse_text

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = re.findall(r"```gn\n(.*?)```", (ROOT / "docs" / "language.md").read_text(encoding="utf-8"), re.DOTALL)


def test_the_reference_has_examples():
    assert len(BLOCKS) >= 10


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_reference_example_parses_and_formats(index):
    module = parse_text(BLOCKS[index], f"language.md#{index}")
    assert parse_text(format_module(module), f"language.md#{index}") == module


def test_the_paper_mission_in_the_reference_is_the_shipped_one():
    shipped = (ROOT / "examples" / "two_sites.gn").read_text(encoding="utf-8")
    first = BLOCKS[0]
    assert parse_text(first, "a.gn") == parse_text(shipped, "a.gn")
    analyse_text(first, str(ROOT / "examples" / "doc.gn"))
