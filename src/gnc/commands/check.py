"""``gnc check``: static checks of a goal network, and reachability of its automata or of a HyTech model."""

from __future__ import annotations

from pathlib import Path

HYTECH_SUFFIXES = {".hy", ".hytech"}


def _hytech_on_stdin(file: str) -> bool:
    from gnc.parser.loader import is_stdin, looks_like_hytech

    return is_stdin(file) and looks_like_hytech(file)


def run(args) -> int:
    if Path(args.file).suffix.lower() in HYTECH_SUFFIXES or _hytech_on_stdin(args.file):
        from gnc.backends.reach.command import check_hytech

        return check_hytech(args)
    from gnc.commands.check_gn import check_goalnet

    return check_goalnet(args)
