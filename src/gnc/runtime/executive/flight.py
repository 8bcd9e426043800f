"""The flight: the goal executive's state and its steps, on the rover loop (:mod:`gnc.runtime.loop`).

:func:`fly` builds the :class:`~gnc.runtime.loop.RoverLoop` of a :class:`Mission` and flies it
with :class:`_Flight`, the loop's hooks: goal monitoring, completion, boundaries (elaboration,
re-elaboration, safing) and the waypoint controller at each control step; the event log, the
corridor report and the executive's trace columns. The semantics is
:mod:`gnc.runtime.executive`'s (the package docstring).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from gnc.ir import goalnet as ir
from gnc.lowering.elaboration import SUCCESS, Env, Semantics, elaboration_text
from gnc.analysis.schedule import Choice
from gnc.runtime.bindings import process_noise, rover_limits, rover_truth
from gnc.runtime.consistency import Consistency
from gnc.runtime.driver import DriverConfig
from gnc.runtime.executive.results import (COMPLETED, SAFED, TIMEOUT, Event, LegReport, RunResult, Visit,
                                          configuration_key)
from gnc.runtime.envelope import (CRUISE, envelope_warnings, flight_limits, initial_heading,
                                  leg_envelope_warnings, speed_envelope_warnings)
from gnc.runtime.faults import Injection, detection_report, late_injection_warnings
from gnc.runtime.health import Health
from gnc.runtime.loop import RoverLoop, deviation
from gnc.runtime.rover import STOP, Command, WaypointController
from gnc.runtime.trace import Recorder, Trace
from gnc.runtime.types import RoverState

if TYPE_CHECKING:
    from gnc.runtime.executive.mission import LegSpec, Mission

__all__ = ["ExecutiveConfig", "fly"]

_EPS = 1e-9
_elab_text = elaboration_text
#: ``level -> level.name`` (the enum's ``name`` is a property, read at every vote)
_HEALTH_NAMES = {h: h.name for h in Health}


@dataclass(frozen=True, slots=True)
class ExecutiveConfig:
    """Settings of a flight.

    Attributes
    ----------
    driver : DriverConfig
        Periods, estimator and health settings (its ``tolerance``, ``leg_timeout`` and ``rule``
        are not used: goals give tolerances, timed goals give timeouts, the mission gives rules).
    max_time : float
        Simulation budget (s); a run still going then ends with outcome ``timeout``.
    """

    driver: DriverConfig = field(default_factory=DriverConfig)
    max_time: float = 600.0

    def __post_init__(self) -> None:
        if not self.max_time > 0.0:
            raise ValueError(f"ExecutiveConfig.max_time must be > 0 s, got {self.max_time!r}")



class _Safe(Exception):
    """Raised inside the flight to start the fault response (caught in the loop, never escapes)."""

    def __init__(self, goal: str | None, reason: str) -> None:
        super().__init__(reason)
        self.goal = goal
        self.reason = reason


class _Flight:
    """One run: the state of the executive, the rover, the estimators and the log."""

    def __init__(self, mission: Mission, injections: tuple[Injection, ...], seed: int, config: ExecutiveConfig):
        self.m = mission
        self.net = mission.network
        self.logic = Semantics(mission.report)
        self.sched = self.logic.sched
        self.injections = injections
        self.seed = int(seed)
        self.config = config
        self.events: list[Event] = []
        self.visits: list[Visit] = []
        self.legs: list[LegReport] = []
        self.achieved: list[str] = []
        self.reached: list[str] = []
        # executive state
        self.group = -1
        self.running: frozenset[str] = frozenset()
        self.decided: frozenset[Choice] = frozenset()
        self.started_at: dict[str, float] = {}
        self.arrived: set[str] = set()
        self.arrived_at: dict[str, float] = {}  # drive goal -> when the rover came to rest at its target
        self.ignored: set[str] = set()
        self.unmodelled: set[str] = set()
        self.before_failed: set[str] = set()
        self.timer_t0: dict[str, float] = {}  # timing constraints started (source time point crossed) -> when
        self.where = mission.start  # the pose's planned point at the current group's start
        # every controllable variable's planned value at the current group's start, as the
        # lowering's configurations hold it (to name the visits as the model does)
        self.planned = {v.name: tuple(v.initial) for v in self.net.states.values()
                        if v.category == "controllable" and v.initial is not None and not isinstance(v.initial, str)}
        self.drive: tuple[str, WaypointController, LegSpec] | None = None
        self.axis = {name: value for name, (value, _) in mission.axes.items()}
        self.axis_goal: dict[str, tuple[str, float, float]] = {}  # var -> (goal, target, tolerance)
        self.leg_dev = 0.0
        self.leg_t0 = 0.0
        self.levels: dict[str, str] = {}
        self.estimate = np.zeros(3)
        self.failure: _Safe | None = None
        self.t_fail: float | None = None
        self._components = self.net.states[mission.pose].components
        # _current()'s Env, rebuilt when what it reads changes: the levels or the estimate (the
        # version, bumped at every vote and control step), the running goals, safing
        self._version = 0
        self._env_key: tuple | None = None
        self._env_now: Env | None = None
        self._pending_key: tuple | None = None
        self._pending: list[str] = []
        self._base_now: dict[str, str] = {}
        # the discrete levels are a function of the base levels, the running goals and safing
        # unless a rule reads a continuous value (then also of the estimate): memoised then
        self._levels_memo: dict[tuple, dict[str, str]] | None = None if _rules_read_values(self.net) else {}
        self._end_rank = {name: self.sched.end(name) for name in self.net.goals}
        self._timers = self.logic.timers()  # the network's timing constraints (fixed), asked every control step
        self._by_order: tuple[frozenset[str], list[str]] = (frozenset(), [])
        # _ok()'s answers for the goals that read no estimate, under the levels they were computed for
        self._ok_levels: dict[str, str] | None = None
        self._ok_memo: dict[str, bool] = {}
        # each goal's own duration bounds as floats (lower, upper or None), for the hot checks
        self._bounds: dict[str, tuple[float, float | None] | None] = {
            name: None if (b := self.logic.timed(g)) is None else (float(b[0]), None if b[1] is None else float(b[1]))
            for name, g in self.net.goals.items()}

    # ------------------------------------------------------------------ levels
    def _base(self, sensor_levels: Mapping[str, Health]) -> dict[str, str]:
        """The levels of the variables the health votes estimate."""
        names = _HEALTH_NAMES
        return {v: names[sensor_levels[s]] for v, s in self.m.usv_sensor.items()}

    def _env(self, sensor_levels: Mapping[str, Health], memo: dict[str, str] | None = None,
             base: dict[str, str] | None = None) -> Env:
        """What a condition is evaluated on: the voted levels, the estimate, the running goals, safing."""
        base = self._base(sensor_levels) if base is None else base
        return Env(base, self._continuous(), self.running, self.failure is not None, {} if memo is None else memo)

    def _continuous(self) -> dict[str, float]:
        cx, cy = self._components
        return {cx: float(self.estimate[0]), cy: float(self.estimate[1]), **self.axis}

    def _compute_levels(self, sensor_levels: Mapping[str, Health]) -> dict[str, str]:
        """Every discrete level under ``sensor_levels`` (whose base levels become the current ones)."""
        self._base_now = base = self._base(sensor_levels)
        memo = self._levels_memo
        if memo is None:
            return self.logic.levels(self._env(sensor_levels, base=base))
        key = (tuple(base.values()), self.running, self.failure is not None)
        levels = memo.get(key)
        if levels is None:
            levels = memo[key] = self.logic.levels(self._env(sensor_levels, base=base))
        return dict(levels)

    def _ordered_running(self) -> list[str]:
        """The running goals in the network's order (computed once per set of running goals)."""
        running, ordered = self._by_order
        if running is not self.running:
            ordered = sorted(self.running, key=self.logic.order.__getitem__)
            self._by_order = (self.running, ordered)
        return ordered

    def _current(self) -> Env:
        """The current levels (as last computed) with the estimate, the running goals and safing.

        Its memo holds every discrete level, so evaluating conditions never writes to it: one Env
        serves every evaluation until the levels, the estimate, the running goals or safing change.
        """
        key = (self._version, self.running, self.failure is not None)
        if key != self._env_key:
            self._env_now = self._env(self.sensor_levels, dict(self.levels), base=self._base_now)
            self._env_key = key
        return self._env_now

    def _ok(self, name: str) -> bool:
        """Does goal ``name``'s constraint hold, as the model judges it (levels only)?

        Only a region reads the estimate (asked every time); any other answer reads at most the
        discrete levels (the Env's memo holds every one), so it is kept until the levels change.
        """
        goal = self.net.goals[name]
        if isinstance(goal.constraint, ir.Region):
            return self.logic.goal_holds(goal, self._current())
        if self._ok_levels is not self.levels:
            if self._ok_levels != self.levels:
                self._ok_memo = {}
            self._ok_levels = self.levels
        ok = self._ok_memo.get(name)
        if ok is None:
            ok = self._ok_memo[name] = self.logic.goal_holds(goal, self._current())
        return ok

    def _why(self, name: str) -> str:
        return self.logic.why(self.net.goals[name], self._current())

    # ------------------------------------------------------------------ log
    def log(self, t: float, kind: str, message: str, goal: str | None = None) -> None:
        self.events.append(Event(t, kind, message, goal))

    # ------------------------------------------------------------------ boundaries
    def _boundary(self, t: float) -> bool:
        """Cross the current group's end; ``True`` at Success.  Raises :class:`_Safe`."""
        c = self.logic.cross(self.group, self.running, self.decided, self._current(), self.before_failed)
        ending = c.ending
        if c.stage == "end":
            raise _Safe(c.goal, f"{c.goal} does not hold at its end: {self._why(c.goal)}")
        if self.drive is not None and self.drive[0] in ending:
            self._stop_driving(t, arrived=True)
        for var, (goal_name, _, _) in list(self.axis_goal.items()):
            if goal_name in ending:
                del self.axis_goal[var]
        for g in ending:
            goal = self.net.goals[g]
            if goal.kind == "achieve" and not goal.is_implicit:
                self.achieved.append(g)
                where = ""
                if isinstance(goal.constraint, ir.AtPoint) and goal.var == self.m.pose:
                    site = goal.constraint.site or g
                    self.reached.append(site)
                    where = f" at {site}"
                    self.where = (float(goal.constraint.point[0]), float(goal.constraint.point[1]))
                elif isinstance(goal.constraint, ir.AtPoint):
                    where = f" ({goal.var} = {self.axis.get(goal.var, float('nan')):.3f})"
                self.log(t, "achieve", f"{g} achieved{where}", g)
        if c.outcome == SUCCESS:
            self.running = frozenset()
            return True
        for d in c.decisions:
            goal = self.net.goals[d.goal]
            tactics = {tc.index: tc for tc in goal.tactics}
            for index, why in d.rejected:
                self.log(t, "tactic", f"{goal.name}: tactic {index} ({_elab_text(tactics[index].body)}) "
                         f"is not viable: {why}", goal.name)
            if d.picked is None:
                raise _Safe(goal.name, f"no viable tactic of {goal.name}")
            self.log(t, "elaborate", f"{goal.name} elaborated with tactic {d.picked} "
                     f"({_elab_text(tactics[d.picked].body)})", goal.name)
        if c.stage == "start":
            raise _Safe(c.goal, f"{c.goal} does not hold at its start: {self._why(c.goal)}")
        group, running, starting = c.group, c.running, c.starting
        self.group, self.running, self.decided = group, running, c.decided
        self.planned = self.logic.position_after(self.planned, ending)
        for timer in self.logic.timers():
            if timer.target == c.rank:
                self.timer_t0.pop(timer.name, None)
            if timer.source == c.rank:
                self.timer_t0[timer.name] = t
        for g in starting:
            self.started_at[g] = t
            goal = self.net.goals[g]
            if goal.tactics and len(goal.tactics) == 1:
                self.log(t, "elaborate", f"{g} elaborated ({_elab_text(goal.tactics[0].body)})", g)
            self.log(t, "start", f"{g} started" + (f" ({goal.owner} {goal.origin})" if goal.is_implicit else ""), g)
        key = configuration_key(group, running, self.planned.items(), c.decided)
        visit = Visit(t, group, running, self.logic.branches(running), self.m.locations.get(key, ""))
        self.visits.append(visit)
        self.log(t, "note", f"location {visit.name} (group {group + 1})")
        for name in visit.branches:
            goal = self.net.goals[name]
            if goal.var in self.axis and isinstance(goal.constraint, ir.AtPoint):
                self.axis_goal[goal.var] = (name, float(goal.constraint.point[0]), float(goal.constraint.tolerance))
            elif goal.var == self.m.pose and isinstance(goal.constraint, ir.AtPoint) \
                    and (self.drive is None or self.drive[0] != name):
                spec = self.m.legs[(name, self.where)]
                lo, hi = self.m.speed
                ctrl = WaypointController(spec.start, spec.end, float(goal.constraint.tolerance),
                                          v_cruise=min(CRUISE, hi), v_min=min(max(lo, 0.05), min(CRUISE, hi)))
                self.drive = (name, ctrl, spec)
                self.leg_dev, self.leg_t0 = 0.0, t
        self._announce_pending(t)
        return False

    def _pending_before(self) -> list[str]:
        """Preceding goals of tactics not yet chosen, whose interval covers the current group.

        A function of the group, the running goals, the choices made and the failed preceding
        goals (a set that only grows), so it is computed once for each of their values.
        """
        key = (self.group, self.running, self.decided, len(self.before_failed))
        if key != self._pending_key:
            self._pending_key, self._pending = key, self._compute_pending_before()
        return self._pending

    def _compute_pending_before(self) -> list[str]:
        if self.group < 0:
            return []
        start = self.sched.groups[self.group].start
        end = self.logic.end_of(self.group, self.running, self.decided)
        out = []
        for g in self.net.goals.values():
            if g.origin != "before" or g.name in self.running or g.name in self.before_failed:
                continue
            if self.sched.start(g.name) <= start and self.sched.end(g.name) >= end \
                    and self.logic.compatible(g.name, self.decided):
                out.append(g.name)
        return out

    def _announce_pending(self, t: float) -> None:
        for name in self._pending_before():
            if name not in self.started_at:
                self.started_at[name] = t
                ctx = [c for c in self.sched.contexts[name] if c not in self.decided]
                which = ", ".join(f"tactic {c.tactic} of {c.goal}" for c in ctx)
                self.log(t, "start", f"{name} watched (preceding goal of {which})", name)

    def _watch_before(self, t: float) -> None:
        for name in self._pending_before():
            if self._ok(name):
                continue
            self.before_failed.add(name)
            self.log(t, "fail", f"{name} failed: {self._why(name)}", name)
            for c in self.sched.contexts[name]:
                if c in self.decided:
                    continue
                goal = self.net.goals[c.goal]
                left = [tc for tc in goal.tactics if tc.index > c.tactic]
                nxt = next((tc for tc in left if self._tentative_ok(goal, tc)), None)
                if nxt is None:
                    self.log(t, "reelaborate", f"{c.goal}: tactic {c.tactic} is not viable and no tactic is left; "
                             f"{c.goal} will safe when it starts", c.goal)
                else:
                    self.log(t, "reelaborate", f"{c.goal} re-elaborates: tactic {c.tactic} is not viable; "
                             f"next is tactic {nxt.index} ({_elab_text(nxt.body)})", c.goal)
                break

    def _tentative_ok(self, goal: ir.Goal, tactic: ir.Tactic) -> bool:
        trial = self.decided | {Choice(goal.name, tactic.index)}
        return not any(n in self.before_failed for n in self.net.subtree(ir.elaboration_goals(tactic.body))
                       if self.logic.compatible(n, trial))

    # ------------------------------------------------------------------ monitoring
    def _monitor(self, t: float) -> None:
        for name in self._ordered_running():
            g = self.net.goals[name]
            if not self._ok(name):
                if self.logic.response(g) == "safe":
                    raise _Safe(name, f"{name} violated: {self._why(name)}")
                if name not in self.ignored:
                    self.ignored.add(name)
                    self.log(t, "fail", f"{name} violated ({self._why(name)}); on fail ignore", name)
        self._watch_before(t)

    def _timeouts(self, t: float) -> None:
        """Upper bounds of durations and timing constraints, checked while the group cannot end (inclusive)."""
        bounds = self._bounds
        for name in self._ordered_running():
            b = bounds[name]
            if b is None or b[1] is None:
                continue
            ub = b[1]
            if t - self.started_at[name] >= ub - _EPS:
                self.log(t, "timeout", f"{name} timed out after {ub:g} s", name)
                raise _Safe(name, f"{name} timed out (duration ub {ub:g} s)")
        for timer in self._timers:
            if timer.name in self.timer_t0 and timer.hi is not None \
                    and t - self.timer_t0[timer.name] >= float(timer.hi) - _EPS:
                what = f"timing {timer.timing.source} -> {timer.timing.target} in [{timer.lo}, {timer.hi}]"
                self.log(t, "timeout", f"{what} missed", timer.timing.target.goal)
                raise _Safe(timer.timing.target.goal, f"{what} missed after {float(timer.hi):g} s")

    def _complete(self, name: str, t: float) -> bool:
        g = self.net.goals[name]
        b = self._bounds[name]
        if b is not None and b[0] and t - self.started_at[name] < b[0] - _EPS:
            return False
        if self.drive is not None and self.drive[0] == name:
            return name in self.arrived
        if any(goal == name for goal, _, _ in self.axis_goal.values()):
            return name in self.arrived
        if g.kind == "achieve" and isinstance(g.constraint, ir.LevelSet):
            return self._ok(name)
        return True

    def _group_complete(self, t: float) -> bool:
        rank = self.logic.end_of(self.group, self.running, self.decided)
        for timer in self._timers:  # a timing constraint's lower bound holds the group
            if timer.target == rank and timer.name in self.timer_t0 and timer.lo \
                    and t - self.timer_t0[timer.name] < float(timer.lo) - _EPS:
                return False
        end = self._end_rank
        return all(self._complete(g, t) for g in self.running if end[g] == rank)

    def _stop_driving(self, t: float, arrived: bool) -> None:
        if self.drive is None:
            return
        name, _, spec = self.drive
        state = self.rover.state
        if spec.leg is not None:
            self.legs.append(LegReport(name, spec.leg.name, spec.leg.half_width if spec.checked else None,
                                       self.leg_t0, t, arrived, self.leg_dev,
                                       math.hypot(state.x - spec.end[0], state.y - spec.end[1]),
                                       self.arrived_at.get(name) if arrived else None))
        self.drive = None

    # ------------------------------------------------------------------ the flight
    def run(self) -> RunResult:
        m, cfg = self.m, self.config.driver
        heading = self._initial_heading()
        state0 = RoverState(0.0, m.start[0], m.start[1], heading, 0.0, 0.0)
        limits = flight_limits(cfg.limits, m.speed[1])  # the filters' actuator model
        true_limits = flight_limits(rover_limits(self.net, cfg.limits), m.speed[1])  # the true rover's
        truth = rover_truth(self.net, cfg.truth)
        # the loop's constructor loads the one-time kernels: not flight time (the real-time factor below)
        self.loop = loop = RoverLoop(
            m.world, m.sensors(), self.injections, self.seed, state0=state0, rover_limits=true_limits,
            model_limits=limits, truth=truth, noise=process_noise(self.net, cfg.noise),
            initial_sigma=cfg.initial_sigma, health=cfg.health, control_period=cfg.control_period,
            health_period=cfg.health_period, record_period=cfg.record_period, backend=cfg.backend,
        )
        self.rover, self.bank, names = loop.rover, loop.bank, loop.names
        self.sensor_levels = loop.levels
        self.levels = self._compute_levels(self.sensor_levels)
        self.estimate = self.bank.x[loop.selected, :3].copy()
        self._version += 1
        self.recorder = Recorder(self.bank, names, len(m.world.legs))
        self.discrete = [n for n, v in self.net.states.items() if v.is_discrete]
        extra: dict[str, list] = {"location": []} | {f"level_{n}": [] for n in self.discrete}
        self.stats = Consistency(names, self.bank.dims)
        extra |= {"nees": []} | {f"nis_{n}": [] for n in names}
        extra |= {f"csv_{n}": [] for n in self.axis}
        self.extra = extra
        self._member = self.bank.member.tolist()
        self._nis_columns = [extra[f"nis_{n}"] for n in names]
        self._level_columns = [(n, extra[f"level_{n}"], _ranks(self.net.states[n].domain)) for n in self.discrete]
        self.axis_t = 0.0
        self.system_var = next((n for n, v in self.net.states.items() if v.is_discrete and v.category == "dependent"
                                and set(v.domain.levels) <= {h.name for h in Health}), None)
        self.leg_index = {leg.name: i for i, leg in enumerate(m.world.legs)}
        self.n_changes = 0
        self.outcome: str | None = None
        self.command: Command = STOP
        self.dev = 0.0
        self.spec: LegSpec | None = None
        wall0 = time.perf_counter()
        self.pending = sorted(self.injections, key=lambda i: i.t)
        self.log(0.0, "note", f"mission {self.net.file}: sensors {', '.join(names)}; "
                 + (f"injections {', '.join(map(str, self.injections))}" if self.injections else "no injection")
                 + f"; seed {self.seed}")
        for root in self.net.roots:
            self.log(0.0, "elaborate", f"root {root} elaborated at t0", root)
        try:
            if self._boundary(0.0):
                self.outcome = COMPLETED
        except _Safe as safe:
            self._start_safing(0.0, safe)
        loop.run(self)
        wall = time.perf_counter() - wall0
        rover, monitor = self.rover, loop.monitor
        self._stop_driving(rover.state.t, arrived=False)
        trace = self.recorder.finish(tuple(leg.name for leg in m.world.legs))
        columns = dict(trace.columns)
        for key, values in extra.items():
            columns[key] = np.asarray(values, dtype=float if key.startswith(("csv_", "nees", "nis_")) else np.int64)
        trace = Trace(columns=columns, filters=trace.filters, sensors=trace.sensors, legs=trace.legs)
        t_end = rover.state.t
        faults, wrong = detection_report(self.injections, monitor.changes, t_end)
        warnings = (speed_envelope_warnings(self.net, truth)
                    + leg_envelope_warnings(self.net, self._leg_triples(), m.start, heading, truth, true_limits,
                                            cfg.control_period)
                    + envelope_warnings(m, self.legs)
                    + late_injection_warnings(self.injections, t_end))
        for w in warnings:
            self.log(t_end, "warning", w.message)
        f = self.failure
        return RunResult(
            outcome=self.outcome, t_end=rover.state.t, achieved=tuple(self.achieved), reached=tuple(self.reached),
            failed_goal=f.goal if f else None,
            safed_by=(self.net.goals[f.goal].owner or f.goal) if f and f.goal in self.net.goals else None,
            reason=f.reason if f else None, t_fail=self.t_fail, events=tuple(self.events),
            visits=tuple(self.visits), legs=tuple(self.legs), injections=self.injections, seed=self.seed,
            final_levels=dict(self.levels), trace=trace, wall_time=wall,
            faults=tuple(faults), wrong_blame=tuple(wrong), warnings=tuple(warnings),
            consistency=self.stats.summary(),
        )

    # the rover loop's hooks (gnc.runtime.loop.Flight)
    def instant(self, t: float) -> None:
        pending, due = self.pending, t + _EPS
        while pending and pending[0].t <= due:
            inj = pending.pop(0)
            self.log(inj.t, "inject", f"fault {inj.label} injected into {inj.sensor}")

    def measured(self, sensor: int, result) -> None:
        selected = self.loop.selected
        if result is not None and self._member[selected][sensor]:
            self.stats.add_nis(sensor, float(result.nis[selected]))

    def voted(self, t: float, levels) -> None:
        m, monitor = self.m, self.loop.monitor
        self.sensor_levels = levels
        for change in monitor.changes[self.n_changes:]:
            var = next((v for v, s in m.usv_sensor.items() if s == change.sensor), change.sensor)
            self.log(change.t, "health", f"{var} {change.old.name} -> {change.new.name} ({change.reason})", None)
        self.n_changes = len(monitor.changes)
        new_levels = self._compute_levels(self.sensor_levels)
        for name, level in new_levels.items():
            if level == self.levels.get(name):
                continue
            if name not in m.usv_sensor:
                self.log(t, "health", f"{name} {self.levels.get(name)} -> {level} (derived)", None)
            if name not in m.modelled and name not in self.unmodelled \
                    and m.network.states[name].category != "dependent":
                self.unmodelled.add(name)
                self.log(t, "note", f"{name} changed, but the verified model keeps it at its initial "
                         "level wherever a condition reads it (it has no 'degrades' of its own in 'verify')")
        self.levels = new_levels
        self._version += 1

    def control(self, t: float) -> Command:
        if self.failure is None:  # safing holds the actuators where they are
            self._move_axes(t - self.axis_t)
        self.axis_t = t
        self.estimate = self.bank.x[self.loop.selected, :3].copy()
        self._version += 1
        if self.outcome is None and self.failure is None:
            try:
                command, done = self._control(t)
                self.command = command
                if done:
                    self.outcome = COMPLETED
                    self.log(t, "success", "Success: " + (f"reached {', '.join(self.reached)}"
                                                          if self.reached else "every goal achieved"))
            except _Safe as safe:
                self._start_safing(t, safe)
        if self.failure is not None:
            self.command = STOP
            if self.rover.at_rest:
                self.outcome = SAFED
                self.log(t, "safing", "rover at rest; holding")
        return self.command

    def track(self, state: RoverState) -> None:
        spec = self.spec = self.drive[2] if self.drive is not None else None
        self.dev = dev = deviation(spec.geometry, state.x, state.y) if spec is not None and spec.leg is not None \
            else 0.0
        self.leg_dev = max(self.leg_dev, dev)

    def record(self, t: float, state: RoverState) -> None:
        spec, extra, stats, bank, selected = self.spec, self.extra, self.stats, self.bank, self.loop.selected
        li = self.leg_index.get(spec.leg.name, -1) if spec is not None and spec.leg is not None else -1
        system = Health[self.levels[self.system_var]] if self.system_var else min(self.sensor_levels.values())
        self.recorder.add(state, selected, self.sensor_levels, system, li, self.dev)
        extra["location"].append(len(self.visits) - 1)
        extra["nees"].append(stats.add_nees((state.x, state.y, state.theta), bank.x[selected, :3].tolist(),
                                            bank.P[selected, :3, :3].tolist()))
        last_nis = stats.last_nis
        for j, column in enumerate(self._nis_columns):
            column.append(last_nis[j])
            last_nis[j] = math.nan
        levels = self.levels
        for n, column, rank in self._level_columns:
            column.append(rank[levels[n]])
        for n, value in self.axis.items():
            extra[f"csv_{n}"].append(value)

    def done(self, t: float) -> bool:
        if self.outcome is not None:
            return True
        if t >= self.config.max_time:
            self.outcome = TIMEOUT
            self.log(t, "timeout", f"simulation budget of {self.config.max_time:g} s exhausted")
            self._stop_driving(t, arrived=False)
            return True
        return False

    def _initial_heading(self) -> float:
        """Along the first leg the initial elaboration drives (the rover starts lined up, as in drive())."""
        return initial_heading(self._leg_triples(), self.m.start, lambda g: self.sched.start(g) == 0)

    def _leg_triples(self) -> list[tuple[str, tuple[float, float], tuple[float, float]]]:
        return [(goal, spec.start, spec.end) for (goal, _a), spec in self.m.legs.items()]

    def _control(self, t: float) -> tuple[Command, bool]:
        """Monitor, complete, cross boundaries and command; ``(command, success)``."""
        self._monitor(t)
        for _ in range(len(self.sched.groups) + 2):  # boundaries may cascade (goals already achieved)
            command = STOP
            if self.drive is not None:
                name, ctrl, _ = self.drive
                command = ctrl.command(self.estimate)
                if command is STOP and self.rover.at_rest and name not in self.arrived:
                    self.arrived.add(name)
                    self.arrived_at[name] = t
            for var, (name, target, tol) in self.axis_goal.items():
                if abs(self.axis[var] - target) <= tol:
                    self.arrived.add(name)
            if not self._group_complete(t):
                self._timeouts(t)
                return command, False
            if self._boundary(t):
                return STOP, True
            self._monitor(t)
        return STOP, False

    def _move_axes(self, dt: float) -> None:
        """Scalar actuators: ``x <- x + clip(target - x, -hi dt, hi dt)`` (rate-limited, exact)."""
        for var, (_, target, _) in self.axis_goal.items():
            step = self.m.axes[var][1] * dt
            self.axis[var] += min(max(target - self.axis[var], -step), step)

    def _start_safing(self, t: float, safe: _Safe) -> None:
        self.failure = safe
        self.t_fail = t
        self._stop_driving(t, arrived=False)
        self.log(t, "fail", safe.reason, safe.goal)
        self.log(t, "safing", "Safing: stop and hold", safe.goal)
        self.visits.append(Visit(t, -1, frozenset(), ("Safing",)))


def _rules_read_values(net: ir.GoalNetwork) -> bool:
    """Does a discrete variable's rule read a continuous value (then its level depends on the estimate)?"""
    return any(isinstance(v.rule, tuple)
               and any(case.when is not None and ir.linear_vars(case.when) for case in v.rule)
               for v in net.states.values() if v.is_discrete)


def _ranks(domain: ir.LevelType) -> dict[str, int]:
    """``level -> domain.rank(level)`` as a dict."""
    return {level: domain.rank(level) for level in domain.levels}


def fly(mission: Mission, injections: tuple[Injection, ...], seed: int, config: ExecutiveConfig) -> RunResult:
    """Fly ``mission`` once (:meth:`Mission.fly <gnc.runtime.executive.mission.Mission.fly>`)."""
    return _Flight(mission, injections, seed, config).run()
