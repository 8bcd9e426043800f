"""What a flight of the goal executive produces: the event log, the configurations visited, the
corridor report per leg, and the :class:`RunResult` with its JSON summary and terminal text."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gnc.diagnostics import Diagnostic
from gnc.runtime.faults import Injection
from gnc.runtime.trace import Trace

__all__ = ["COMPLETED", "SAFED", "TIMEOUT", "Event", "LegReport", "RunResult", "Visit", "result_text",
           "visited_locations"]

COMPLETED, SAFED, TIMEOUT = "completed", "safed", "timeout"


@dataclass(frozen=True, slots=True)
class Event:
    """One line of the event log.

    Attributes
    ----------
    t : float
        Simulated time (s).
    kind : str
        ``elaborate``, ``tactic``, ``start``, ``achieve``, ``fail``, ``health``, ``reelaborate``,
        ``safing``, ``success``, ``timeout``, ``inject`` (a fault takes effect), ``warning`` or ``note``.
    message : str
        Readable text.
    goal : str or None
        The goal concerned.
    """

    t: float
    kind: str
    message: str
    goal: str | None = None

    def __str__(self) -> str:
        return f"[{self.t:8.2f} s] {self.kind:<11} {self.message}"

    def to_json(self) -> dict:
        return {"t": round(self.t, 6), "kind": self.kind, "message": self.message, "goal": self.goal}


def configuration_key(group: int, running, position, decided) -> tuple:
    """A configuration's identity, as the lowering's ``Config`` and the flight both know it: the
    group, the running goals, the controllable variables' planned values at its start and the
    tactic choices made."""
    return group, frozenset(running), tuple(sorted(position)), frozenset(decided)


@dataclass(frozen=True, slots=True)
class Visit:
    """A configuration the executive entered: group ``group`` (0-based) with its running goals."""

    t: float
    group: int
    running: frozenset[str]
    branches: tuple[str, ...]
    location: str = ""  # the lowered model's name of this configuration ("": none was lowered)

    @property
    def name(self) -> str:
        """The location's name in the lowered model (``ToB2_2``: the second configuration whose branch
        goal is ``ToB2``); without a model, the branch goals joined by ``_``."""
        return self.location or "_".join(self.branches) or f"Group{self.group + 1}"


@dataclass(frozen=True, slots=True)
class LegReport:
    """How the true rover kept to one leg's corridor while a goal drove it.

    Attributes
    ----------
    goal, leg : str
        The achieve goal and the leg (``"c1->p1"``).
    half_width : float or None
        The corridor (m); ``None``: the goal gave none (not checked).
    t_start, t_end : float
        When the goal drove the leg (s).
    arrived : bool
        The goal completed.
    max_deviation : float
        Largest true deviation from the leg (m).
    final_error : float
        True distance from the leg's end when the goal stopped driving (m).
    t_arrived : float or None
        When the rover arrived (the controller stopped within the tolerance and the rover came to
        rest; s), before any hold; ``None``: it did not arrive.
    """

    goal: str
    leg: str
    half_width: float | None
    t_start: float
    t_end: float
    arrived: bool
    max_deviation: float
    final_error: float
    t_arrived: float | None = None

    @property
    def left_corridor(self) -> bool:
        return self.half_width is not None and self.max_deviation > self.half_width

    def to_json(self) -> dict:
        return {"goal": self.goal, "leg": self.leg, "half_width": self.half_width,
                "t_start": round(self.t_start, 6), "t_end": round(self.t_end, 6), "arrived": self.arrived,
                "max_deviation": round(self.max_deviation, 6), "final_error": round(self.final_error, 6),
                "left_corridor": self.left_corridor,
                "t_arrived": None if self.t_arrived is None else round(self.t_arrived, 6)}


@dataclass(frozen=True, slots=True, eq=False)
class RunResult:
    """A finished run.

    Attributes
    ----------
    outcome : {"completed", "safed", "timeout"}
        ``completed``: Success after the last group; ``safed``: a fault response stopped the rover;
        ``timeout``: the simulation budget ran out first (neither; a mission that cannot finish).
    t_end : float
        Simulated time at the end (s).
    achieved : tuple of str
        Achieve goals completed, in order.
    reached : tuple of str
        Sites reached by achieve-at goals, in order.
    failed_goal, safed_by, reason : str or None
        The violated goal (possibly implicit, ``GetToP1.during``), the declared goal it belongs
        to (``GetToP1``) and why.
    t_fail : float or None
        When the fault response started (s).
    events, visits, legs
        The event log, the configurations entered and the corridor report per driven leg.
    final_levels : dict of str to str
        Level of every discrete state variable at the end.
    trace : Trace
        The trace (:class:`gnc.runtime.trace.Trace` with extra columns ``location`` — index into
        ``visits`` —, ``level_<var>``, the rank of each discrete variable's level, and ``csv_<var>``
        for each scalar actuator).
    wall_time : float
        Wall-clock time of the flight loop (s).
    """

    outcome: str
    t_end: float
    achieved: tuple[str, ...]
    reached: tuple[str, ...]
    failed_goal: str | None
    safed_by: str | None
    reason: str | None
    t_fail: float | None
    events: tuple[Event, ...]
    visits: tuple[Visit, ...]
    legs: tuple[LegReport, ...]
    injections: tuple[Injection, ...]
    seed: int
    final_levels: dict[str, str]
    trace: Trace
    wall_time: float
    faults: tuple[dict, ...] = ()
    wrong_blame: tuple[str, ...] = ()
    warnings: tuple[Diagnostic, ...] = ()
    consistency: dict | None = None

    @property
    def corridor_ok(self) -> bool:
        """The true rover never left the corridor of a leg it drove."""
        return not any(leg.left_corridor for leg in self.legs)

    @property
    def site(self) -> str | None:
        """The last site reached."""
        return self.reached[-1] if self.reached else None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second of the flight loop."""
        return self.t_end / self.wall_time if self.wall_time > 0 else math.inf

    def summary(self) -> dict:
        """Everything but the trace, as JSON-ready data."""
        return {
            "outcome": self.outcome,
            "t_end": round(self.t_end, 6),
            "achieved": list(self.achieved),
            "reached": list(self.reached),
            "site": self.site,
            "failed_goal": self.failed_goal,
            "safed_by": self.safed_by,
            "reason": self.reason,
            "t_fail": None if self.t_fail is None else round(self.t_fail, 6),
            "corridor_ok": self.corridor_ok,
            "legs": [leg.to_json() for leg in self.legs],
            "locations": [v.name for v in self.visits],
            "injections": [str(i) for i in self.injections],
            "seed": self.seed,
            "final_levels": dict(self.final_levels),
            "events": [e.to_json() for e in self.events],
            "wall_time": round(self.wall_time, 6),
            "real_time_factor": round(self.real_time_factor, 3),
            "faults": [dict(f) for f in self.faults],
            "wrong_blame": list(self.wrong_blame),
            "consistency": self.consistency,
            "warnings": [d.to_json() for d in self.warnings],
        }


def result_text(result: RunResult) -> str:
    """The event log and the result, for a terminal."""
    lines = [str(e) for e in result.events]
    lines.append("")
    if result.outcome == COMPLETED:
        lines.append(f"result: completed at t = {result.t_end:.2f} s; achieved {', '.join(result.achieved)}"
                     + (f"; reached {result.site}" if result.site else ""))
    elif result.outcome == SAFED:
        lines.append(f"result: safed at t = {result.t_fail:.2f} s: {result.safed_by} failed ({result.reason})")
    else:
        lines.append(f"result: timeout at t = {result.t_end:.2f} s (the mission did not finish)")
    for leg in result.legs:
        bound = f"corridor {leg.half_width:g} m" if leg.half_width is not None else "no corridor"
        lines.append(f"  leg {leg.leg:<10} {leg.goal:<10} max deviation {leg.max_deviation:.3f} m ({bound})"
                     + ("  LEFT THE CORRIDOR" if leg.left_corridor else ""))
    lines.append(f"corridor: {'ok' if result.corridor_ok else 'LEFT'}; simulated {result.t_end:.1f} s in "
                 f"{result.wall_time:.2f} s wall (real-time factor {result.real_time_factor:.0f}x)")
    return "\n".join(lines)


def visited_locations(result: RunResult) -> list[str]:
    """Location names of the configurations visited, ending with ``Success`` or ``Safing``."""
    names = [v.name for v in result.visits]
    if result.outcome == COMPLETED:
        names.append("Success")
    return names
