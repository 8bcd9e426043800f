"""What the simulator cannot fly is refused before the flight (RT011), never an internal error."""

from __future__ import annotations

import pytest

from gnc.cli import main

ROVER = "use rover\n"


@pytest.mark.parametrize("body, needle", [
    ("site far = (1e30, 0)\ngoal A : achieve position at far within 0.5\n", "site 'far' is 1e+30"),
    ("goal A : achieve position at (0, -2001) within 0.5\n", "its target is 2001"),
    ("site far = (1e309, 0)\ngoal A : achieve position at far within 0.5\n", "about 1e309"),
    ("state cam : controllable real\n    rate in [1/4, 1/2]\n    initially 1e309\n"
     "goal A : achieve position at (3, 0) within 0.5\n", "'cam' from its initial value"),
    ("state cam : controllable real\n    rate in [1/4, 1/2]\n    initially 0\n"
     "goal W : maintain position on route\n    elaborates A with C\n"
     "goal A : achieve position at (3, 0) within 0.5\ngoal C : achieve cam at 1e309 tolerance 0.1\n",
     "cannot fly C"),
])
def test_targets_beyond_the_world_are_rt011(tmp_path, capsys, body, needle):
    path = tmp_path / "far.gn"
    path.write_text(ROVER + body)
    assert main(["run", str(path), "--max-time", "5"]) == 2
    err = capsys.readouterr().err
    assert "error[RT011]" in err and needle in err and "internal error" not in err
    assert main(["check", str(path)]) == 0  # the checker's arithmetic is exact: no limit there
    capsys.readouterr()


def test_a_target_just_inside_the_reach_is_flown(tmp_path, capsys):
    path = tmp_path / "near.gn"
    path.write_text(ROVER + "goal A : achieve position at (0, -1999) within 0.5\n")
    from gnc.pipeline import analyse_file
    from gnc.runtime.executive import prepare

    assert prepare(analyse_file(str(path))).legs  # prepared (not flown: 2 km takes a while)
