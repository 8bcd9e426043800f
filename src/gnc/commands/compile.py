"""``gnc compile FILE --target T``: lower a goal network to one target's text."""

from __future__ import annotations

import importlib
import sys

from gnc import exit_codes
from gnc.backends import TARGETS
from gnc.output import emit
from gnc.pipeline import analyse_file


def run(args) -> int:
    target = TARGETS[args.target]
    if target.module is None:
        print(f"gnc: error: target '{args.target}' is not implemented yet", file=sys.stderr)
        return exit_codes.INVALID
    report = analyse_file(args.file)
    backend = importlib.import_module(target.module)
    text = backend.convert(report)
    emit(text, args.output)  # only after the whole text exists: no partial output files
    return exit_codes.OK
