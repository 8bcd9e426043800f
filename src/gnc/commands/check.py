"""``gnc check``: static checks of a goal network, and reachability of its automata or of a HyTech model."""

from __future__ import annotations

from pathlib import Path

HYTECH_SUFFIXES = {".hy", ".hytech"}


def run(args) -> int:
    if Path(args.file).suffix.lower() in HYTECH_SUFFIXES:
        from gnc.backends.reach.command import check_hytech

        return check_hytech(args)
    from gnc.commands.check_gn import check_goalnet

    return check_goalnet(args)
