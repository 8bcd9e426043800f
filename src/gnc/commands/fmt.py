"""``gnc fmt FILE``: print (or rewrite) the source in canonical layout."""

from __future__ import annotations

import sys

from gnc import exit_codes
from gnc.diagnostics import display_path
from gnc.output import write_atomic
from gnc.parser.goalnet import parse_text
from gnc.parser.loader import read_source
from gnc.parser.printer import format_module


def run(args) -> int:
    file = display_path(args.file)
    text = read_source(args.file)
    formatted = format_module(parse_text(text, file))
    if args.check:
        if formatted != text:
            print(f"{file}: not in canonical layout (run 'gnc fmt -i {file}')", file=sys.stderr)
            return 1
        return exit_codes.OK
    if args.in_place:
        if formatted != text:
            write_atomic(args.file, formatted)
        return exit_codes.OK
    sys.stdout.write(formatted)
    return exit_codes.OK
