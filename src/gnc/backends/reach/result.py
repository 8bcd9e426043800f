"""What a reachability engine answers: verdict, counterexample, unsafe parameter region, statistics.

Both engines (:mod:`.paths` and ``fixpoint``) return a :class:`CheckResult`; ``to_json`` gives the
contract of ``gnc check --format json``::

    {"verdict": "safe"|"unsafe"|"inconclusive"|"engines-disagree",
     "reason": null | why inconclusive,
     "counterexample": null | {"parameters": {name: "p/q"},
                               "steps": [{"locations": {automaton: location}, "entry": {var: "p/q"},
                                          "dwell": "p/q", "exit": {var: "p/q"},
                                          "jump": {"label": name|null, "automata": [names]} | null}]},
     "unsafe_parameters": null | "none" | [[constraint text, ...], ...],
     "unsafe_parameters_complete": null | bool,
     "warnings": [diagnostic json, ...],
     "stats": {...},
     "engines": null | [{"engine", "verdict", "reason", "stats"}, ...],   (--engine both)
     "agree": null | bool}

Numbers are exact rationals printed as strings (``"61/10"``).  ``unsafe_parameters`` is ``null``
for models without parameters and for an inconclusive answer, ``"none"`` when no parameter
valuation is unsafe (only with *safe*), else a union of conjunctions (each a list of constraints
over the parameters, HyTech spelling), ``unsafe_parameters_complete`` false when a bound cut the
region short.  The whole ``gnc check`` output is specified by ``docs/check-output.schema.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from gnc.diagnostics import Diagnostic
from gnc.ir.automaton import Constraint, format_constraint, format_number

Verdict = Literal["safe", "unsafe", "inconclusive", "engines-disagree"]


def q(value: Fraction) -> str:
    """An exact rational as JSON text: ``"3"``, ``"-61/10"``."""
    return format_number(value)


@dataclass(frozen=True, slots=True)
class Jump:
    """The discrete step that ends a counterexample step."""

    label: str | None
    automata: tuple[str, ...]  #: the automata that move, in system order


@dataclass(frozen=True, slots=True)
class Step:
    """One location tuple of a run: entered at ``entry``, left (or unsafe) at ``exit`` after ``dwell``."""

    locations: tuple[tuple[str, str], ...]  #: (automaton, location) in system order
    entry: tuple[tuple[str, Fraction], ...]  #: every variable (parameters too), system order
    dwell: Fraction
    exit: tuple[tuple[str, Fraction], ...]
    jump: Jump | None  #: ``None`` on the last step

    def to_json(self) -> dict:
        return {
            "locations": dict(self.locations),
            "entry": {n: q(v) for n, v in self.entry},
            "dwell": q(self.dwell),
            "exit": {n: q(v) for n, v in self.exit},
            "jump": None if self.jump is None else {"label": self.jump.label, "automata": list(self.jump.automata)},
        }


@dataclass(frozen=True, slots=True)
class Counterexample:
    """A run from the initial region into the unsafe region, with exact numbers."""

    parameters: tuple[tuple[str, Fraction], ...]
    steps: tuple[Step, ...]
    unsafe_disjunct: int  #: index of the unsafe disjunct reached

    def to_json(self) -> dict:
        return {"parameters": {n: q(v) for n, v in self.parameters}, "steps": [s.to_json() for s in self.steps]}


@dataclass(frozen=True, slots=True)
class Stats:
    symbolic_states: int = 0  #: path prefixes (paths engine) or polyhedra (fixpoint engine) explored
    locations_reached: int = 0  #: distinct location tuples reached
    locations_total: int = 0  #: size of the full product
    iterations: int = 0  #: LPs solved (paths) or fixpoint rounds (fixpoint)
    seconds: float = 0.0  #: analysis time, wall clock
    engine: str = "paths"
    extra: tuple[tuple[str, object], ...] = ()

    def to_json(self) -> dict:
        out = {
            "engine": self.engine,
            "symbolic_states": self.symbolic_states,
            "locations_reached": self.locations_reached,
            "locations_total": self.locations_total,
            "iterations": self.iterations,
            "seconds": round(self.seconds, 6),
        }
        out.update(dict(self.extra))
        return out


ParameterRegion = tuple[tuple[Constraint, ...], ...]


@dataclass(frozen=True, slots=True)
class EngineRun:
    """One engine's answer, kept when ``--engine both`` compares the two."""

    engine: str
    verdict: str
    reason: str
    stats: "Stats"

    @staticmethod
    def of(result: "CheckResult") -> "EngineRun":
        return EngineRun(result.stats.engine, result.verdict, result.reason, result.stats)

    def to_json(self) -> dict:
        return {"engine": self.engine, "verdict": self.verdict, "reason": self.reason or None,
                "stats": self.stats.to_json()}


@dataclass(frozen=True, slots=True)
class CheckResult:
    verdict: Verdict
    counterexample: Counterexample | None = None
    #: ``None``: no parameters; ``()``: no unsafe valuation ("none"); else a union of conjunctions
    unsafe_parameters: ParameterRegion | None = None
    #: the parameter region is complete (False when a bound stopped the search after a first hit)
    unsafe_parameters_complete: bool = True
    warnings: tuple[Diagnostic, ...] = ()
    stats: Stats = field(default_factory=Stats)
    reason: str = ""  #: why inconclusive (the bound that stopped the search), or a remark
    #: unsafe disjuncts reached (indices into ``System.unsafe.disjuncts``)
    reached_unsafe: frozenset[int] = frozenset()
    #: location tuples reached, each a tuple of location names in system order
    reached_locations: frozenset[tuple[str, ...]] = frozenset()
    #: ``--engine both``: each engine's answer, and whether their verdicts are the same
    engines: tuple[EngineRun, ...] = ()
    agree: bool | None = None

    def to_json(self) -> dict:
        if self.unsafe_parameters is None or self.verdict in ("inconclusive", "engines-disagree"):
            params: object = None
        elif not self.unsafe_parameters:
            # "none" only beside *safe*: an unsafe answer's empty region is one not determined
            params = "none" if self.verdict == "safe" else None
        else:
            params = [[format_constraint(c) for c in conj] for conj in self.unsafe_parameters]
        return {
            "verdict": self.verdict,
            "reason": self.reason or None,
            "counterexample": None if self.counterexample is None else self.counterexample.to_json(),
            "unsafe_parameters": params,
            "unsafe_parameters_complete": None if self.unsafe_parameters is None else self.unsafe_parameters_complete,
            "warnings": [w.to_json() for w in self.warnings],
            "stats": self.stats.to_json(),
            "engines": [e.to_json() for e in self.engines] or None,
            "agree": self.agree,
        }
