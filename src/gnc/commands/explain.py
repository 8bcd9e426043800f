"""``gnc explain CODE``: what a diagnostic code means and what to do about it (:mod:`gnc.codes`)."""

from __future__ import annotations

import textwrap

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError, did_you_mean, printable


def run(args) -> int:
    from gnc.codes import CODES, lookup

    entry = lookup(args.code)
    if entry is None:
        raise GncError(Diagnostic("GN901", f"unknown diagnostic code '{printable(args.code)}'",
                                  help=did_you_mean(args.code.strip().upper(), CODES)
                                  or "codes are GNxxx (goal networks), HYxxx (HyTech models), RTxxx (runtime)"))
    print(f"{entry.code}: {entry.summary}\n")
    print(textwrap.fill(entry.explanation, width=88))
    return exit_codes.OK
