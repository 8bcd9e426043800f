"""docs/architecture.md names every module of ``src/gnc`` (a package by its folder, ``analysis/``)
and no module that does not exist, so the description cannot silently drift from the layout."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "gnc"
DOC = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
SUFFIXES = (".py", ".lark", ".j2", ".gn")


def _modules() -> list[str]:
    return sorted(p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*")
                  if p.is_file() and p.suffix in SUFFIXES and "__pycache__" not in p.parts)


def _named(module: str) -> bool:
    if f"`{module}`" in DOC:
        return True
    folder, _, name = module.rpartition("/")
    return name == "__init__.py" and f"`{folder}/`" in DOC  # a package by its folder


def test_every_module_is_in_the_architecture():
    assert [m for m in _modules() if not _named(m)] == []


def test_the_architecture_names_no_module_that_does_not_exist():
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"}
    named = re.findall(r"`([a-z0-9_./]+(?:" + "|".join(re.escape(s) for s in SUFFIXES) + r"))`", DOC)
    ours = [m for m in named if "/" not in m or m.split("/")[0] in packages]
    assert sorted(set(ours) - set(_modules())) == []
