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

# A tactic guarded by a sensor's health: Up while the LADAR is GOOD, else Down.
GUARDED = """
use rover
site c1 = (3, 0)
site up = (3, 2)
site down = (3, -2)
goal Tour : maintain position on route
    elaborates A then Choose
goal A : achieve position at c1 within 0.5
goal Choose : achieve position
    tactic Up when ladar_health == GOOD
    tactic Down
goal Up : achieve position at up within 0.5
goal Down : achieve position at down within 0.5
verify
    ladar_health degrades anytime
"""

# A second controllable variable: a camera panned while the rover drives (A with Pan).
CAMERA = """
use rover
site c1 = (3, 0)
site c2 = (3, 2)
state camera : controllable real rate in [0, 1/4] initially 0
goal Survey : maintain position on route
    elaborates (A with Pan) then B
goal A : achieve position at c1 within 0.5
goal Pan : achieve camera at {target} tolerance 1/20
goal B : achieve position at c2 within 0.5
"""


@pytest.fixture()
def guarded_report():
    return analyse_text(GUARDED, str(ROOT / "examples" / "guarded.gn"))


@pytest.fixture()
def camera_report():
    """``camera_report(target)``: the CAMERA mission panning to ``target`` (rad)."""
    return lambda target: analyse_text(CAMERA.format(target=target), str(ROOT / "examples" / "camera.gn"))
