"""What a check imports: packages a command does not need stay out of its start-up.

``docs/performance.md`` (*Start-up*): a valid ``.hy`` model is read without lark, a valid mission
is analysed without networkx, pplpy is imported without ``importlib.metadata``; none of them
needs numpy, scipy or cvxpy.  Each case runs ``gnc check`` in a fresh interpreter.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NEVER = {"networkx", "importlib.metadata", "numpy", "scipy", "cvxpy", "difflib"}
CASES = {
    "examples/hytech/fig8.hy": NEVER | {"lark", "gnc.parser.goalnet", "gnc.ir.ast"},
    "examples/two_sites.gn": NEVER,
    # its clocks read leg times: the flight-envelope checks read the rover's figures (and may fly a
    # leg's nominal kinematics), still without numpy
    "examples/multi_fault.gn": NEVER,
    "examples/timed_survey.gn": NEVER,
}
CODE = """import io, sys
from gnc.cli import main
out, sys.stdout, sys.stderr = sys.stdout, io.StringIO(), io.StringIO()
status = main(['check', sys.argv[1]])
sys.stdout = out
print(status, sorted(set(sys.argv[2:]) & set(sys.modules)))
"""


@pytest.mark.parametrize("example", sorted(CASES))
def test_a_check_imports_only_what_it_needs(example):
    run = subprocess.run([sys.executable, "-c", CODE, str(ROOT / example), *sorted(CASES[example])],
                         capture_output=True, text=True, env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[0] == "0" and run.stdout.strip().endswith("[]"), run.stdout
