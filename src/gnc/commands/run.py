"""``gnc run``: fly the mission on the built-in rover (the goal executive is not built yet)."""

from __future__ import annotations

import sys

from gnc import exit_codes


def run(args) -> int:
    print("gnc: error: 'gnc run' is not implemented yet (the goal executive is planned work)", file=sys.stderr)
    return exit_codes.INVALID
