"""``gnc fmt FILE...``: print (or check, or rewrite) sources in canonical layout.

Canonical layout also means LF line endings and no byte-order mark: ``--check`` reports a file
with CRLF line endings or a BOM, and ``-i`` rewrites it without them.  ``-`` is standard input
(printed or checked, never rewritten).  Several files are handled one after the other; an invalid
file is reported and the others are still handled.
"""

from __future__ import annotations

import sys

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError, printable, render_all
from gnc.output import write_atomic
from gnc.parser.goalnet import parse_text
from gnc.parser.loader import is_stdin, normalise, read_raw, source_name
from gnc.parser.printer import format_module


def _why(raw: str, formatted: str) -> str:
    reasons = []
    if raw.startswith("\ufeff"):
        reasons.append("a byte-order mark")
    if "\r\n" in raw:
        reasons.append("CRLF line endings")
    if normalise(raw) != formatted:
        reasons.append("layout")
    return ", ".join(reasons)


def run(args) -> int:
    files = list(dict.fromkeys(args.file))  # each once, in the order given
    if args.in_place and any(is_stdin(f) for f in files):
        raise GncError(Diagnostic("GN901", "'fmt -i' cannot rewrite standard input ('-')",
                                  help="without -i, 'gnc fmt -' prints the formatted text"))
    status = exit_codes.OK
    for path in files:
        name = source_name(path)
        try:
            raw = read_raw(path)
            formatted = format_module(parse_text(normalise(raw), name))
        except GncError as exc:
            print(render_all(exc.diagnostics, exc.sources), file=sys.stderr)
            status = exit_codes.INVALID
            continue
        if args.check:
            if formatted != raw:
                shown = printable(name)
                hint = f" (run 'gnc fmt -i {shown}')" if not is_stdin(path) else ""
                print(f"{shown}: not in canonical layout: {_why(raw, formatted)}{hint}", file=sys.stderr)
                if status == exit_codes.OK:
                    status = 1
        elif args.in_place:
            if formatted != raw:
                try:
                    write_atomic(path, formatted, create_parents=False)
                except GncError as exc:
                    print(render_all(exc.diagnostics, exc.sources), file=sys.stderr)
                    status = exit_codes.INVALID
        else:
            sys.stdout.write(formatted)
    return status
