"""``backends/reach/ppl_import.py``: pplpy imported without ``importlib.metadata``, same versions."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest

from gnc.backends.reach.ppl_import import _StandIn, gmpy2_version

ROOT = Path(__file__).resolve().parents[2]


def test_gmpy2_version_is_importlib_metadata_s():
    pytest.importorskip("gmpy2")
    assert gmpy2_version() == importlib.metadata.version("gmpy2")


def test_the_stand_in_answers_its_own_version_and_delegates_the_rest():
    stand_in = _StandIn({"gmpy2": "0.0-test"})
    assert stand_in.version("gmpy2") == "0.0-test"
    assert stand_in.version("lark") == importlib.metadata.version("lark")
    assert stand_in.packages_distributions is importlib.metadata.packages_distributions


def test_load_ppl_leaves_no_stand_in_and_the_real_version():
    pytest.importorskip("ppl")
    code = ("import sys\nfrom gnc.backends.reach.polyhedra import load_ppl\nassert load_ppl()\n"
            "assert 'ppl' in sys.modules and 'importlib.metadata' not in sys.modules, sorted(sys.modules)\n"
            "import gmpy2, importlib.metadata\n"
            "assert gmpy2.__version__ == importlib.metadata.version('gmpy2'), gmpy2.__version__\n"
            "assert not isinstance(sys.modules['importlib.metadata'], type(sys))"
            " or sys.modules['importlib.metadata'].__file__\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr
