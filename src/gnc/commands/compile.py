"""``gnc compile FILE --target T``: lower a goal network to one target's text."""

from __future__ import annotations

import importlib
import os
import sys

from gnc import exit_codes
from gnc.backends import TARGETS
from gnc.diagnostics import Diagnostic, GncError, display_path, printable
from gnc.output import check_writable, emit
from gnc.pipeline import analyse_file


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def run(args) -> int:
    target = TARGETS[args.target]
    if target.module is None:
        print(f"gnc: error: target '{args.target}' is not implemented yet", file=sys.stderr)
        return exit_codes.INVALID
    out = args.output
    if out is not None and out != "-":
        check_writable(out)  # a directory or a missing folder: refused before any work
        if args.file != "-" and _same_file(out, args.file):
            raise GncError(Diagnostic("GN903", f"cannot write '{printable(display_path(out))}': it is the input file",
                                      help="choose another output file"))
    from gnc.commands.check import kind_of

    if kind_of(args.file) == "hytech":
        return _compile_hytech(args, target, out)
    report = analyse_file(args.file)
    if out is not None and out != "-":
        for module in report.network.modules:  # nor any module the program uses
            if _same_file(out, module):
                raise GncError(Diagnostic("GN903", f"cannot write '{printable(display_path(out))}': the program "
                                          f"reads it (module '{printable(module)}')"))
    backend = importlib.import_module(target.module)
    text = backend.convert(report)
    emit(text, out)  # only after the whole text exists: no partial output files
    return exit_codes.OK


def _compile_hytech(args, target, out) -> int:
    """A HyTech model: the automaton targets print it (``hytech`` canonical, ``phaver``, ``dot``)."""
    if not target.automata:
        automata = ", ".join(name for name, t in TARGETS.items() if t.automata)
        raise GncError(Diagnostic("GN901", f"target '{args.target}' needs a goal network (.gn); a HyTech model "
                                  f"compiles to {automata}", help="gnc check FILE.hy decides its reachability"))
    from gnc.parser.hytech import read_hytech_file

    system = read_hytech_file(args.file)
    backend = importlib.import_module(target.module)
    emit(backend.convert_system(system, args.file), out)
    return exit_codes.OK
