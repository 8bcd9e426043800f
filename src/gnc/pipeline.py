"""The front end as one call: read, parse, resolve, run the static checks (Section IV).

Passes are named and ordered in :data:`PASSES`; each reads the previous result.  Errors of
a pass stop the pipeline with :class:`GncError` (all of that pass's errors at once);
warnings are kept on the report.
"""

from __future__ import annotations

from pathlib import Path

from gnc.diagnostics import GncError
from gnc.lowering.restrictions import StaticReport, check_static
from gnc.lowering.resolve import resolve
from gnc.parser.loader import LoadedProgram, load_file, load_text

PASSES = ("parse", "resolve", "schedule+restrictions")


def analyse(program: LoadedProgram) -> StaticReport:
    network = resolve(program)
    report = check_static(network)
    if not report.valid:
        raise GncError(report.diagnostics, program.sources)
    return report


def analyse_file(path: str | Path) -> StaticReport:
    return analyse(load_file(path))


def analyse_text(text: str, file: str = "<input>") -> StaticReport:
    return analyse(load_text(text, file))
