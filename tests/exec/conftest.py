"""Shared missions of the executive tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from gnc.pipeline import analyse_text

ROOT = Path(__file__).resolve().parents[2]

# Two legs, the first timed (duration [lb, ub]), the second guarded by a sensor's own health.
TIMED = """
use rover
site c1 = (3, 0)
site c2 = (3, 2)
goal Tour : maintain position on route
    elaborates A then B
goal A : achieve position at c1 within 0.5
    duration [{lb}, {ub}]
goal B : achieve position at c2 within 0.5
    during gps_health >= FAIR
"""


@pytest.fixture()
def timed_report():
    """``timed_report(lb, ub)``: the analysed TIMED mission."""
    return lambda lb, ub: analyse_text(TIMED.format(lb=lb, ub=ub), str(ROOT / "examples" / "timed.gn"))
