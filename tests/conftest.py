"""Shared fixtures of the whole suite.

* ``--update-golden`` rewrites golden files instead of comparing; every golden file lives under
  ``tests/golden/<kind>/`` and every golden test compares through the ``golden`` fixture;
* ``gnc(*argv)`` runs the CLI in-process from the repository root.

(With ``--import-mode=importlib`` test modules cannot import a helper module, so the helpers are
fixtures.)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden files of golden tests with the current output")


@dataclass(frozen=True)
class Run:
    status: int
    out: str
    err: str


@pytest.fixture
def gnc(capsys, monkeypatch) -> Callable[..., Run]:
    """``gnc(*argv)`` runs the CLI in-process from the repository root (displayed paths are relative)."""
    from gnc.cli import main

    monkeypatch.chdir(ROOT)

    def run(*argv: str) -> Run:
        capsys.readouterr()
        status = main(list(argv))
        captured = capsys.readouterr()
        return Run(status, captured.out, captured.err)

    return run


@pytest.fixture
def golden(request) -> Callable[[str, str], None]:
    """``golden(relative_path, actual)``: compare with ``tests/golden/<relative_path>``, or rewrite it
    under ``--update-golden``."""
    update = request.config.getoption("--update-golden")

    def check(relative: str, actual: str) -> None:
        path = GOLDEN / relative
        if update:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(actual, encoding="utf-8")
            return
        assert path.exists(), f"no golden file {path.relative_to(ROOT)}: run pytest with --update-golden"
        expected = path.read_text(encoding="utf-8")
        assert actual == expected, f"output differs from {path.relative_to(ROOT)} (--update-golden rewrites it)"

    return check
