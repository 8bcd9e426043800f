"""``--target hytech``: the goal network's linear hybrid automata as HyTech text.

The lowering (:mod:`gnc.lowering.automata`) builds the automata; the writer
(:mod:`gnc.backends.hytech_writer`) prints them with ``-- file:line`` comments back to the
goals they came from and an analysis section that asks HyTech the paper's question.
"""

from __future__ import annotations

from gnc.backends.hytech_writer import write_hytech
from gnc.diagnostics import printable
from gnc.lowering.automata import lower
from gnc.analysis.report import StaticReport


def convert(report: StaticReport) -> str:
    lowered = lower(report)
    header = [f"-- {printable(report.network.file)}: goal network lowered to linear hybrid automata by gnc"]
    header += [f"-- note: {printable(n)}" for n in lowered.notes]
    return "\n".join(header) + "\n" + write_hytech(lowered.system)


def convert_system(system, file: str) -> str:
    """A HyTech model read back and written in gnc's canonical layout (``gnc compile model.hy``)."""
    return f"-- {printable(file)}: HyTech model in gnc's canonical layout\n" + write_hytech(system)
