"""What the front end hands to every later stage: the program, its goal network, its schedule.

A :class:`StaticReport` is built by :func:`gnc.pipeline.analyse`.  It carries the loaded program
(every module parsed, the main one last, and each source's text under its displayed path), so no
later stage -- a backend embedding the sources, a diagnostic quoting them -- reads a file again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from gnc.analysis.schedule import Schedule
from gnc.diagnostics import Diagnostic
from gnc.ir import goalnet as ir
from gnc.parser.loader import LoadedProgram


@dataclass
class StaticReport:
    program: LoadedProgram  #: the modules as read and parsed (dependencies first, the main one last)
    network: ir.GoalNetwork
    schedule: Schedule
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return not any(d.severity == "error" for d in self.diagnostics)
