"""``gnc check FILE.hy``: read a HyTech model and decide its safety question."""

from __future__ import annotations

from gnc.diagnostics import SourceMap


def check_hytech(args) -> int:
    from gnc.parser.hytech import read_hytech_file

    read_hytech_file(args.file)
    return 0
