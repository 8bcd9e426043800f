"""Every example mission flown nominally (no injection): no health change, the documented outcome.

Regression (a nominal run voted a healthy LADAR POOR/FAILED on out-and-back
missions) and #15 (a mission without a drive leg crashed with exit 70).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from gnc.cli import main
from gnc.pipeline import analyse_file, analyse_text
from gnc.runtime.executive import COMPLETED, prepare

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.gn"))

# The outcome of a nominal run of each example; any example not listed must complete.
DOCUMENTED: dict[str, str] = {}


def _health_events(result):
    return [str(e) for e in result.events if e.kind == "health"]


def test_there_are_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_nominal_run_keeps_every_sensor_healthy(path, seed):
    mission = prepare(analyse_file(path))
    result = mission.fly(seed=seed)
    assert _health_events(result) == []
    assert all(level == "GOOD" for var, level in result.final_levels.items() if var in mission.usv_sensor)
    assert result.outcome == DOCUMENTED.get(path.stem, COMPLETED), result.reason
    assert result.corridor_ok


NO_DRIVE = """
use rover
state camera : controllable real rate in [-1, 1] initially 0
goal Pan : achieve camera at 1/2
"""

HOLD = """
use rover
goal Hold : maintain position where x >= -1 and x <= 1 and y >= -1 and y <= 1
    duration [8, 20]
    during ladar_health == GOOD
"""


@pytest.mark.parametrize("text", [NO_DRIVE, HOLD], ids=["pan-only", "hold-region"])
def test_a_mission_without_a_drive_leg_flies_in_a_room(text):
    mission = prepare(analyse_text(text, str(ROOT / "examples" / "nodrive.gn")))
    assert mission.world.legs == ()
    assert len(mission.world.segments) > 4  # walls and pillars: the LADAR has a map
    result = mission.fly(seed=1)
    assert result.outcome == COMPLETED, result.reason
    assert _health_events(result) == []


def test_gnc_run_without_a_drive_leg_exits_0(tmp_path, capsys):
    path = tmp_path / "pan.gn"
    path.write_text(NO_DRIVE)
    assert main(["run", str(path)]) == 0
    out = capsys.readouterr().out
    assert "result: completed" in out and "Traceback" not in out
