"""A time limit's alarm that arrives during a PPL operation is gnc's own, not an interrupt.

Importing pplpy installs cysignals' C-level SIGALRM handler, which turns an alarm inside a
polyhedral operation into ``cysignals.AlarmInterrupt`` (a ``KeyboardInterrupt``: ``gnc check
--timeout`` then ended with status 130, *interrupted*).  ``fixpoint.available()`` imports pplpy
and puts the Python handler back.  Run in a fresh interpreter: the first import is the point.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ppl")

SRC = Path(__file__).resolve().parents[2] / "src"

SCRIPT = r"""
import signal, sys, time
sys.path.insert(0, {src!r})

class Ours(BaseException):
    pass

def ring(signum, frame):
    raise Ours()

signal.signal(signal.SIGALRM, ring)
from gnc.backends.reach import fixpoint
assert fixpoint.available()
from ppl import NNC_Polyhedron, Variable
signal.setitimer(signal.ITIMER_REAL, 0.05)
try:
    for _ in range(100000):  # PPL work until the alarm (a few seconds at most)
        P = NNC_Polyhedron(10, "universe")
        for i in range(10):
            P.add_constraint(Variable(i) >= 0)
            P.add_constraint(Variable(i) + Variable((i + 1) % 10) <= 3)
        P.minimized_generators()
    print("no alarm")
except Ours:
    print("ours")
except KeyboardInterrupt as exc:
    print("interrupt", type(exc).__name__)
"""


@pytest.mark.skipif(not hasattr(__import__("signal"), "setitimer"), reason="needs setitimer (Unix)")
def test_the_deadline_alarm_survives_the_import_of_pplpy():
    out = subprocess.run([sys.executable, "-c", SCRIPT.format(src=str(SRC))], capture_output=True, text=True,
                         timeout=120)
    assert out.stdout.strip() == "ours", (out.stdout, out.stderr)
