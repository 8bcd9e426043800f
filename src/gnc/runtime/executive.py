"""The goal executive: fly a goal network on the built-in rover (``gnc run``).

Input: the prepared network (:class:`gnc.lowering.restrictions.StaticReport`: the network, its time
points, groups and tactic contexts).  :func:`prepare` turns it into a :class:`Mission` — the world
built from the mission's sites and the corridors (``within``) of its achieve-at goals, the runtime
sensors of its ``sensor`` declarations — and :meth:`Mission.fly` flies it.

Semantics (:mod:`gnc.lowering.elaboration`, the one the lowering builds the verified model from)
-----------------------------------------------------------------------------------------------
The executive steps with :class:`gnc.lowering.elaboration.Semantics`: which goals run, which choice
points open, which tactic is viable, where a boundary leads and how conditions evaluate are answered
there, on the levels the health monitor estimates, and nowhere else.  In words: it walks the schedule's groups in temporal order.  A *configuration* is a group with the
tactic choices made so far; the goals *running* in it are the group's goals whose tactic context is
chosen.  At a group boundary (time point of rank ``r``):

1. the running goals that end at ``r`` must hold (their constraints on the *estimated* levels),
   else **Safing**;
2. after the last group: **Success**;
3. every goal with tactics that starts at ``r`` (outermost first, then the goals those choices bring
   in) takes its first *viable* tactic: guard true, its preceding (``before``) goals held, and the
   goals it starts at ``r`` hold; none viable: **Safing**;
4. the goals starting at ``r`` must hold, else **Safing**.

Between boundaries every running goal's constraint is monitored at every control step (levels of
uncontrollable variables from the health monitor, dependent ones through the mission's rule, the
first case whose condition holds); a violated goal with ``on fail safe`` (the default) starts the
fault response: stop, hold, result ``safed``.  ``on fail ignore`` logs the violation and carries on
while the goal runs (as the model's failure edges do); the boundary checks 1 and 4 still apply, as
in the model.  A timed goal (``duration [lb, ub]``) cannot complete
before ``lb`` (the rover holds at its target) and fails at ``ub`` if its group cannot end then (timeout:
Safing; the bound is inclusive); a ``timing`` constraint between two time points is a timer started
when its source is crossed: its lower bound holds the boundary of its target, its upper bound is a
timeout.  Completion of a group: every achieve-at branch goal ending there has arrived —
the waypoint controller, closing the loop on the selected filter's estimate, stopped within the
goal's ``tolerance`` and the rover is at rest; a scalar actuator (a camera angle: a rate-limited
integrator at the top of its ``rate in [lo, hi]``) is within ``tolerance`` of its target — and every
timed goal ending there has run ``lb``.  A region (``where``, a continuous ``during``) is a fault
condition on the estimate, as in the model (where leaving it goes to Safing and is in the derived
unsafe set); ``on route`` is judged on the truth (below).

Preceding goals of a tactic not yet chosen (the paper's ``GetToP1.before``) are watched from their
start: when one fails the log says so and that the parent will re-elaborate with its next tactic;
the failure is latched, so the tactic is not viable at the boundary.  The model checks the condition
at the boundary; since estimated levels never rise and the model's degradations only lower levels,
for monotone rules (the paper's) the two agree.

The run also monitors the **true** rover against the corridor of the leg it drives and reports
whether it ever left it (the mission's success criterion, which the executive cannot see).  A level
change the verified model does not cover (a variable without ``degrades`` in ``verify`` that no
modelled variable reads) is noted in the log: the run has left the model's assumptions.

Loop order at one instant (as :func:`gnc.runtime.driver.drive`): due sensors measure and update the
bank; the health vote, levels and filter selection; at a control step, goal monitoring, completion,
boundaries (re-elaboration, safing) and the controller command on the selected estimate; the trace
row.  Then the rover is integrated to the next event under the held command.

Runtime error codes
-------------------
=======  =====================================================================
RT010    unknown or bad binding option (:mod:`gnc.runtime.bindings`; sensors: ``hz`` all; ``sigma`` dgps, ladar (range noise);
         ``beams``, ``range`` ladar; ``tau`` odometry)
RT011    the runtime cannot fly this network (no pose, two poses, a continuous
         condition it cannot read, a level type it cannot estimate)
=======  =====================================================================
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from gnc.diagnostics import Diagnostic, GncError, did_you_mean
from gnc.ir import goalnet as ir
from gnc.lowering.restrictions import StaticReport
from gnc.lowering.elaboration import SUCCESS, Env, Semantics, elaboration_text
from gnc.lowering.schedule import Choice
from gnc.runtime.driver import (
    DriverConfig,
    Injection,
    Recorder,
    Trace,
    deviation,
    validate_injections,
    warm_start,
)
from gnc.runtime.bindings import (
    binding_problems,
    build_sensors,
    mission_injections,
    process_noise,
    rover_limits,
    rover_truth,
)
from gnc.runtime.consistency import Consistency
from gnc.runtime.faults import detection_report, late_injection_warnings
from gnc.runtime.health import Health, HealthMonitor, healthy_set
from gnc.runtime.kalman import FilterBank
from gnc.runtime.rover import STOP, Command, Rover, WaypointController
from gnc.runtime.types import RoverState, Sensor
from gnc.runtime.world import Leg, Site, World, room_world, world_from_route

__all__ = [
    "COMPLETED",
    "SAFED",
    "TIMEOUT",
    "Event",
    "ExecutiveConfig",
    "LegReport",
    "Mission",
    "RunResult",
    "Visit",
    "prepare",
    "result_text",
    "visited_locations",
]

COMPLETED, SAFED, TIMEOUT = "completed", "safed", "timeout"
DEFAULT_CORRIDOR = 1.0  # m: world geometry for a leg without 'within' (its corridor is not checked)
_EPS = 1e-9


# ---------------------------------------------------------------------------- results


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


@dataclass(frozen=True, slots=True)
class Visit:
    """A configuration the executive entered: group ``group`` (0-based) with its running goals."""

    t: float
    group: int
    running: frozenset[str]
    branches: tuple[str, ...]

    @property
    def name(self) -> str:
        """The location's name as the lowering spells it (branch goals joined by ``_``)."""
        return "_".join(self.branches) or f"Group{self.group + 1}"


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
    """

    goal: str
    leg: str
    half_width: float | None
    t_start: float
    t_end: float
    arrived: bool
    max_deviation: float
    final_error: float

    @property
    def left_corridor(self) -> bool:
        return self.half_width is not None and self.max_deviation > self.half_width

    def to_json(self) -> dict:
        return {"goal": self.goal, "leg": self.leg, "half_width": self.half_width,
                "t_start": round(self.t_start, 6), "t_end": round(self.t_end, 6), "arrived": self.arrived,
                "max_deviation": round(self.max_deviation, 6), "final_error": round(self.final_error, 6),
                "left_corridor": self.left_corridor}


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
        The trace (:class:`gnc.runtime.driver.Trace` with extra columns ``location`` — index into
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


# ---------------------------------------------------------------------------- elaboration logic


_elab_text = elaboration_text


# ---------------------------------------------------------------------------- the mission


def _rt(code: str, message: str, span=None, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, span, help=help))


@dataclass(frozen=True, slots=True)
class _LegSpec:
    goal: str
    start: tuple[float, float]
    end: tuple[float, float]
    leg: Leg | None  # None: zero length (the goal is achieved where it starts)
    checked: bool  # the goal gave a corridor

    @property
    def geometry(self) -> tuple[float, float, float, float]:
        """``(Ax, Ay, Bx - Ax, By - Ay)`` for the driver's fast deviation."""
        return (self.start[0], self.start[1], self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclass(frozen=True, slots=True, eq=False)
class Mission:
    """A network ready to fly: its world, sensors, legs and level bindings (build with :func:`prepare`).

    Attributes
    ----------
    report : StaticReport
    world : World
        Sites and legs from the mission, walls and pillars from :func:`world_from_route` (or, for a
        mission that drives no leg, the room of :func:`~gnc.runtime.world.room_world` around the start).
    pose : str
        The rover's controllable state variable (e.g. ``position``).
    start : tuple of float
        Its initial point (m).
    legs : mapping (goal, start point) -> _LegSpec
        Every leg an achieve-at goal may drive, for every tactic choice.
    usv_sensor : mapping of str to str
        Uncontrollable level variable -> the sensor whose health vote estimates it.
    speed : tuple of float
        The pose's speed bounds ``speed in [lo, hi]`` (m/s): ``hi`` is the rover's ``v_max``.
    axes : mapping of str to (float, float)
        Scalar controllable variables (a camera or antenna angle): initial value and largest rate
        ``|dx/dt| <= hi`` of their ``rate in [lo, hi]``.  Each is a rate-limited integrator driven
        straight at its goal's target, ``x <- x + clip(target - x, -hi dt, hi dt)`` every control
        step, known exactly (no sensor: its estimate is its commanded value).
    modelled : frozenset of str
        Level variables whose changes the verified model covers: those with a ``degrades`` model
        and those a modelled dependent variable reads (the log notes a change of any other).
    """

    report: StaticReport
    world: World
    pose: str
    start: tuple[float, float]
    legs: Mapping[tuple[str, tuple[float, float]], _LegSpec]
    usv_sensor: Mapping[str, str]
    speed: tuple[float, float]
    axes: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    modelled: frozenset[str] = frozenset()

    @property
    def network(self) -> ir.GoalNetwork:
        return self.report.network

    @property
    def sensor_names(self) -> tuple[str, ...]:
        return tuple(self.network.sensors)

    def sensors(self) -> list[Sensor]:
        """Fresh runtime sensors of the mission's declarations (injections mutate them)."""
        return build_sensors(self.network)

    @property
    def truth(self):
        """The true rover of the ``controlled by`` options (``None``: the configuration's)."""
        return rover_truth(self.network)

    @property
    def injections(self) -> tuple[Injection, ...]:
        """The mission's own ``inject`` declarations (:meth:`fly` adds them to its argument's)."""
        return mission_injections(self.network)

    def fly(self, injections: Iterable[Injection] = (), seed: int = 0,
            config: ExecutiveConfig | None = None) -> RunResult:
        """Fly the mission once.

        Parameters
        ----------
        injections : iterable of Injection
            Faults (sensor names must be the mission's; else ``RT004``).
        seed : int
            Seeds one generator per sensor (``numpy.random.SeedSequence(seed).spawn``): the same
            seed and injections give the same run.
        config : ExecutiveConfig, optional
        """
        return _Flight(self, self.injections + tuple(injections), seed, config or ExecutiveConfig()).run()


def prepare(report: StaticReport) -> Mission:
    """Build the :class:`Mission` of a prepared network.

    Raises
    ------
    GncError
        ``RT010`` an unknown sensor option, ``RT011`` a network the runtime cannot fly.
    """
    net = report.network
    problems: list[Diagnostic] = []
    problems += binding_problems(net)
    if not net.sensors:
        problems.append(Diagnostic("RT011", "the mission declares no sensor (write 'use rover' for the built-in ones)"))
    poses = [v for v in net.states.values() if v.category == "controllable" and isinstance(v.domain, ir.VectorDomain)]
    scalars = [v for v in net.states.values() if v.category == "controllable" and isinstance(v.domain, ir.RealDomain)]
    if len(poses) != 1:
        problems.append(Diagnostic("RT011", f"the runtime flies one rover: the mission needs exactly one controllable "
                                   f"vector state variable, it has {len(poses)}"))
    axes: dict[str, tuple[float, float]] = {}
    for v in scalars:
        if v.initial is None or isinstance(v.initial, str):
            problems.append(Diagnostic("RT011", f"the runtime needs the initial value of '{v.name}' ('initially ...')",
                                       v.span))
            continue
        _, hi = v.rate or (Fraction(0), Fraction(1))
        if not hi > 0:
            problems.append(Diagnostic("RT011", f"'{v.name}' cannot move: its rate bound is {hi}", v.span))
            continue
        axes[v.name] = (float(v.initial[0]), float(hi))
    usv_sensor: dict[str, str] = {}
    health_names = {h.name for h in Health}
    for v in net.states.values():
        if v.is_discrete and v.category == "uncontrollable" and v.estimator is not None \
                and v.estimator.func == "health_vote":
            if len(v.estimator.args) != 1 or v.estimator.args[0] not in net.sensors:
                problems.append(Diagnostic("RT011", f"'{v.name}' is estimated by health_vote of an unknown sensor",
                                           v.estimator.span or v.span))
                continue
            if not set(v.domain.levels) <= health_names:
                problems.append(Diagnostic("RT011", f"'{v.name}' is voted by the health monitor, whose levels are "
                                           f"{', '.join(h.name for h in Health)}; its type has other levels", v.span))
                continue
            usv_sensor[v.name] = v.estimator.args[0]
    if problems:
        raise GncError(problems)
    pose = poses[0]
    if pose.initial is None or isinstance(pose.initial, str) or len(pose.initial) != 2:
        raise _rt("RT011", f"the runtime needs the initial point of '{pose.name}' ('initially (x, y)')", pose.span)
    components = set(pose.components) | set(axes)
    for cond in _conditions(net):
        for var in _linear_vars(cond):
            if var not in components:
                raise _rt("RT011", f"the runtime cannot read '{var}' in a condition (only the components of "
                          f"'{pose.name}' and the scalar actuators are known)", getattr(cond, "span", None))
    logic = Semantics(report)
    refusals = logic.refusals()
    if refusals:
        raise GncError(refusals)
    for g in net.goals.values():
        if isinstance(g.constraint, ir.Region):
            for k in g.constraint.constraints:
                for var in k.expr.variables:
                    if var not in components:
                        raise _rt("RT011", f"the runtime cannot fly the region of {g.owner or g.name}: it reads "
                                  f"'{var}', which has no value in flight (a verification parameter?)",
                                  k.span or g.span)
    start = (float(pose.initial[0]), float(pose.initial[1]))
    specs = _enumerate_legs(logic, pose.name, start)
    # Sites of the world: the declared ones that legs touch, the start, unnamed targets by goal.
    point_name: dict[tuple[float, float], str] = {}
    for site in net.sites.values():
        if len(site.point) == 2:
            point_name.setdefault((float(site.point[0]), float(site.point[1])), site.name)
    point_name.setdefault(start, "start")
    for (goal, _), (a, b, _w, _c) in specs.items():
        point_name.setdefault(b, goal)
    seen: dict[tuple, float] = {}
    for (goal, _), (a, b, w, _c) in specs.items():
        if a != b:
            key = (a, b)
            seen[key] = min(seen.get(key, w), w)
    sites = {point_name[p]: p for key in seen for p in key} or {"start": start}
    world_legs = [(point_name[a], point_name[b], w) for (a, b), w in seen.items()]
    if world_legs:
        world = world_from_route(sites, world_legs)
    else:  # nothing to drive: a room around the start, so that the LADAR still has a map to match
        world = room_world(Site(point_name[start], *start))
    legs = {}
    for (goal, a), (_, b, _w, checked) in specs.items():
        leg = world.leg(point_name[a], point_name[b]) if a != b else None
        legs[(goal, a)] = _LegSpec(goal, a, b, leg, checked)
    speed = tuple(float(s) for s in (pose.speed or (Fraction(1, 10), Fraction(1))))
    return Mission(report, world, pose.name, start, legs, usv_sensor, speed, axes, _modelled(net))


def _modelled(net: ir.GoalNetwork) -> frozenset[str]:
    """Variables with a degradation model, and the variables their rules read (transitively)."""
    out: set[str] = set()
    stack = [d.var for d in net.verify.degradations]
    while stack:
        name = stack.pop()
        if name in out:
            continue
        out.add(name)
        rule = net.states[name].rule
        if isinstance(rule, tuple):
            for case in rule:
                if case.when is not None:
                    stack.extend(ir.condition_vars(case.when))
    return frozenset(out)


def _conditions(net: ir.GoalNetwork) -> list[ir.Condition]:
    out: list[ir.Condition] = []
    for v in net.states.values():
        if isinstance(v.rule, tuple):
            out += [c.when for c in v.rule if c.when is not None]
    for g in net.goals.values():
        out += [t.guard for t in g.tactics if t.guard is not None]
    return out


def _linear_vars(cond: ir.Condition) -> set[str]:
    match cond:
        case ir.Linear(constraint=c):
            return set(c.expr.variables)
        case ir.AllOf(items=items) | ir.AnyOf(items=items):
            return set().union(*(_linear_vars(i) for i in items))
        case ir.Negation(item=item):
            return _linear_vars(item)
    return set()


def _enumerate_legs(logic: Semantics, pose: str, start: tuple[float, float]):
    """Every leg an achieve-at branch goal on ``pose`` may drive, over all tactic choices."""
    net, sched = logic.net, logic.sched
    out: dict[tuple[str, tuple[float, float]], tuple] = {}
    if not sched.groups:
        return out

    def expand(rank: int, decided: frozenset[Choice]):
        frontier = logic.choice_points(rank, decided)
        if not frontier:
            yield decided
            return
        goal = frontier[0]
        for tactic in goal.tactics:
            yield from expand(rank, decided | {Choice(goal.name, tactic.index)})

    visited: set = set()
    stack = [(0, d, start) for d in expand(0, frozenset())]
    while stack:
        gi, decided, where = stack.pop()
        if (gi, decided, where) in visited:
            continue
        visited.add((gi, decided, where))
        running = logic.running(gi, decided)
        nxt = where
        for name in logic.branches(running):
            g = net.goals[name]
            if g.var == pose and isinstance(g.constraint, ir.AtPoint):
                target = (float(g.constraint.point[0]), float(g.constraint.point[1]))
                corridor = g.constraint.corridor
                width = float(corridor) if corridor is not None else DEFAULT_CORRIDOR
                out.setdefault((name, where), (where, target, width, corridor is not None))
                if sched.end(name) == sched.groups[gi].end:
                    nxt = target
        rank = sched.groups[gi].end
        if gi + 1 < len(sched.groups):
            for d in expand(rank, decided):
                stack.append((gi + 1, logic.live(d, rank), nxt))
    return out


# ---------------------------------------------------------------------------- the flight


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
        self.ignored: set[str] = set()
        self.unmodelled: set[str] = set()
        self.before_failed: set[str] = set()
        self.timer_t0: dict[str, float] = {}  # timing constraints started (source time point crossed) -> when
        self.where = mission.start  # the pose's planned point at the current group's start
        self.drive: tuple[str, WaypointController, _LegSpec] | None = None
        self.axis = {name: value for name, (value, _) in mission.axes.items()}
        self.axis_goal: dict[str, tuple[str, float, float]] = {}  # var -> (goal, target, tolerance)
        self.leg_dev = 0.0
        self.leg_t0 = 0.0
        self.levels: dict[str, str] = {}
        self.estimate = np.zeros(3)
        self.failure: _Safe | None = None
        self.t_fail: float | None = None

    # ------------------------------------------------------------------ levels
    def _env(self, sensor_levels: Mapping[str, Health], memo: dict[str, str] | None = None) -> Env:
        """What a condition is evaluated on: the voted levels, the estimate, the running goals, safing."""
        base = {v: Health(sensor_levels[s]).name for v, s in self.m.usv_sensor.items()}
        return Env(base, self._continuous(), self.running, self.failure is not None, {} if memo is None else memo)

    def _continuous(self) -> dict[str, float]:
        cx, cy = self.net.states[self.m.pose].components
        return {cx: float(self.estimate[0]), cy: float(self.estimate[1]), **self.axis}

    def _compute_levels(self, sensor_levels: Mapping[str, Health]) -> dict[str, str]:
        return self.logic.levels(self._env(sensor_levels))

    def _current(self) -> Env:
        """The current levels (as last computed) with the estimate, the running goals and safing."""
        return self._env(self.sensor_levels, dict(self.levels))

    def _cond(self, cond: ir.Condition) -> bool:
        return self.logic.holds(cond, self._current())

    def _ok(self, name: str) -> bool:
        """Does goal ``name``'s constraint hold, as the model judges it (levels only)?"""
        return self.logic.goal_holds(self.net.goals[name], self._current())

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
        visit = Visit(t, group, running, self.logic.branches(running))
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
                                          v_cruise=min(0.5, hi), v_min=min(max(lo, 0.05), min(0.5, hi)))
                self.drive = (name, ctrl, spec)
                self.leg_dev, self.leg_t0 = 0.0, t
        self._announce_pending(t)
        return False

    def _pending_before(self) -> list[str]:
        """Preceding goals of tactics not yet chosen, whose interval covers the current group."""
        if self.group < 0:
            return []
        here = self.sched.groups[self.group]
        out = []
        for g in self.net.goals.values():
            if g.origin != "before" or g.name in self.running or g.name in self.before_failed:
                continue
            if self.sched.start(g.name) <= here.start and self.sched.end(g.name) >= here.end \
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
        for name in sorted(self.running, key=self.logic.order.__getitem__):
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
        for name in sorted(self.running, key=self.logic.order.__getitem__):
            bounds = self.logic.timed(self.net.goals[name])
            if bounds is None or bounds[1] is None:
                continue
            ub = bounds[1]
            if t - self.started_at[name] >= float(ub) - _EPS:
                self.log(t, "timeout", f"{name} timed out after {float(ub):g} s", name)
                raise _Safe(name, f"{name} timed out (duration ub {float(ub):g} s)")
        for timer in self.logic.timers():
            if timer.name in self.timer_t0 and timer.hi is not None \
                    and t - self.timer_t0[timer.name] >= float(timer.hi) - _EPS:
                what = f"timing {timer.timing.source} -> {timer.timing.target} in [{timer.lo}, {timer.hi}]"
                self.log(t, "timeout", f"{what} missed", timer.timing.target.goal)
                raise _Safe(timer.timing.target.goal, f"{what} missed after {float(timer.hi):g} s")

    def _complete(self, name: str, t: float) -> bool:
        g = self.net.goals[name]
        lb = self.logic.timed(g)[0] if self.logic.timed(g) is not None else 0
        if lb and t - self.started_at[name] < float(lb) - _EPS:
            return False
        if self.drive is not None and self.drive[0] == name:
            return name in self.arrived
        if any(goal == name for goal, _, _ in self.axis_goal.values()):
            return name in self.arrived
        if g.kind == "achieve" and isinstance(g.constraint, ir.LevelSet):
            return self._ok(name)
        return True

    def _group_complete(self, t: float) -> bool:
        rank = self.sched.groups[self.group].end
        for timer in self.logic.timers():  # a timing constraint's lower bound holds the group
            if timer.target == rank and timer.name in self.timer_t0 and timer.lo \
                    and t - self.timer_t0[timer.name] < float(timer.lo) - _EPS:
                return False
        return all(self._complete(g, t) for g in self.running if self.sched.end(g) == rank)

    def _stop_driving(self, t: float, arrived: bool) -> None:
        if self.drive is None:
            return
        name, _, spec = self.drive
        state = self.rover.state
        if spec.leg is not None:
            self.legs.append(LegReport(name, spec.leg.name, spec.leg.half_width if spec.checked else None,
                                       self.leg_t0, t, arrived, self.leg_dev,
                                       math.hypot(state.x - spec.end[0], state.y - spec.end[1])))
        self.drive = None

    # ------------------------------------------------------------------ the loop
    def run(self) -> RunResult:
        m, cfg = self.m, self.config.driver
        sensors = m.sensors()
        names = [s.name for s in sensors]
        validate_injections(self.injections, names)
        for inj in self.injections:
            sensors[names.index(inj.sensor)].inject(inj.mode, inj.t, severity=inj.severity)
        # one generator per sensor, then one for the true rover's slip and disturbances
        rngs = [np.random.default_rng(c) for c in np.random.SeedSequence(self.seed).spawn(len(sensors) + 1)]
        heading = self._initial_heading()
        state0 = RoverState(0.0, m.start[0], m.start[1], heading, 0.0, 0.0)
        limits = replace(cfg.limits, v_max=max(m.speed[1], 1e-3))  # the filters' actuator model
        true_limits = replace(rover_limits(self.net, cfg.limits), v_max=limits.v_max)  # the true rover's
        truth = rover_truth(self.net, cfg.truth)
        self.rover = rover = Rover(state0, true_limits, truth=truth, rng=rngs[-1])
        x0 = np.array([state0.x, state0.y, state0.theta, 0.0, 0.0])
        bank = FilterBank([(s.name, s.kind) for s in sensors], x0,
                          np.square(np.asarray(cfg.initial_sigma, dtype=float)),
                          noise=process_noise(self.net, cfg.noise),
                          rate_limits=(limits.accel_max, limits.alpha_max), backend=cfg.backend)
        bank.warm_up()  # a one-time kernel load is not flight time (the real-time factor below)
        m.world.map_model()  # nor is building the LADAR's map lookup (cached on the world)
        m.world.warm_up()  # nor loading the compiled ray fan
        for s in sensors:  # nor a sensor's own one-time loading (the scan matcher's KD-tree)
            if hasattr(s, "warm_up"):
                s.warm_up()
        monitor = HealthMonitor(bank, cfg.health, periods={s.name: 1.0 / s.rate_hz for s in sensors})
        self.sensor_levels = monitor.levels
        self.levels = self._compute_levels(self.sensor_levels)
        selected = bank.select(healthy_set(self.sensor_levels)).index
        self.estimate = bank.x[selected, :3].copy()
        recorder = Recorder(bank, names, len(m.world.legs))
        warm = [hasattr(s, "set_prior") for s in sensors]
        discrete = [n for n, v in self.net.states.items() if v.is_discrete]
        extra: dict[str, list] = {"location": []} | {f"level_{n}": [] for n in discrete}
        stats = Consistency(names, bank.dims)
        extra |= {"nees": []} | {f"nis_{n}": [] for n in names}
        extra |= {f"csv_{n}": [] for n in self.axis}
        axis_t = 0.0
        system_var = next((n for n, v in self.net.states.items() if v.is_discrete and v.category == "dependent"
                           and set(v.domain.levels) <= {h.name for h in Health}), None)
        leg_index = {leg.name: i for i, leg in enumerate(m.world.legs)}

        n_s = len(sensors)
        periods = [1.0 / s.rate_hz for s in sensors] + [cfg.control_period, cfg.health_period, cfg.record_period]
        ks, nxt = [0] * len(periods), [0.0] * len(periods)
        i_ctrl, i_health, i_rec = n_s, n_s + 1, n_s + 2
        n_changes = 0
        outcome: str | None = None
        command: Command = STOP
        wall0 = time.perf_counter()
        pending = sorted(self.injections, key=lambda i: i.t)
        self.log(0.0, "note", f"mission {self.net.file}: sensors {', '.join(names)}; "
                 + (f"injections {', '.join(map(str, self.injections))}" if self.injections else "no injection")
                 + f"; seed {self.seed}")
        for root in self.net.roots:
            self.log(0.0, "elaborate", f"root {root} elaborated at t0", root)
        try:
            if self._boundary(0.0):
                outcome = COMPLETED
        except _Safe as safe:
            self._start_safing(0.0, safe)
        while True:
            state = rover.state
            t = state.t
            due = t + _EPS
            while pending and pending[0].t <= due:
                inj = pending.pop(0)
                self.log(inj.t, "inject", f"fault {inj.label} injected into {inj.sensor}")
            for i in range(n_s):
                if nxt[i] <= due:
                    ks[i] += 1
                    nxt[i] = ks[i] * periods[i]
                    if warm[i]:
                        warm_start(sensors[i], bank, selected, t)
                    meas = sensors[i].measure(state, m.world, rngs[i])
                    if meas is not None:
                        res = bank.update(meas)
                        if res is not None and bank.member[selected, i]:
                            stats.add_nis(i, float(res.nis[selected]))
            if nxt[i_health] <= due:
                ks[i_health] += 1
                nxt[i_health] = ks[i_health] * periods[i_health]
                self.sensor_levels = monitor.evaluate(t)
                selected = bank.select(healthy_set(self.sensor_levels)).index
                for change in monitor.changes[n_changes:]:
                    var = next((v for v, s in m.usv_sensor.items() if s == change.sensor), change.sensor)
                    self.log(change.t, "health", f"{var} {change.old.name} -> {change.new.name} ({change.reason})",
                             None)
                n_changes = len(monitor.changes)
                new_levels = self._compute_levels(self.sensor_levels)
                for name, level in new_levels.items():
                    if level == self.levels.get(name):
                        continue
                    if name not in m.usv_sensor:
                        self.log(t, "health", f"{name} {self.levels.get(name)} -> {level} (derived)", None)
                    if name not in m.modelled and name not in self.unmodelled:
                        self.unmodelled.add(name)
                        self.log(t, "note", f"{name} changed, but the verified model keeps it at its initial "
                                 "level (no 'degrades' for it, or for a variable derived from it, in 'verify')")
                self.levels = new_levels
            if nxt[i_ctrl] <= due:
                ks[i_ctrl] += 1
                nxt[i_ctrl] = ks[i_ctrl] * periods[i_ctrl]
                bank.predict(t)
                if self.failure is None:  # safing holds the actuators where they are
                    self._move_axes(t - axis_t)
                axis_t = t
                self.estimate = bank.x[selected, :3].copy()
                if outcome is None and self.failure is None:
                    try:
                        command, done = self._control(t)
                        if done:
                            outcome = COMPLETED
                            self.log(t, "success", "Success: " + (f"reached {', '.join(self.reached)}"
                                                                  if self.reached else "every goal achieved"))
                    except _Safe as safe:
                        self._start_safing(t, safe)
                if self.failure is not None:
                    command = STOP
                    if rover.at_rest:
                        outcome = SAFED
                        self.log(t, "safing", "rover at rest; holding")
                bank.set_control(t, command.v, command.omega)
            spec = self.drive[2] if self.drive is not None else None
            dev = deviation(spec.geometry, state.x, state.y) if spec is not None and spec.leg is not None else 0.0
            self.leg_dev = max(self.leg_dev, dev)
            if nxt[i_rec] <= due:
                ks[i_rec] += 1
                nxt[i_rec] = ks[i_rec] * periods[i_rec]
                li = leg_index.get(spec.leg.name, -1) if spec is not None and spec.leg is not None else -1
                system = Health[self.levels[system_var]] if system_var else min(self.sensor_levels.values())
                recorder.add(state, selected, self.sensor_levels, system, li, dev)
                extra["location"].append(len(self.visits) - 1)
                extra["nees"].append(stats.add_nees((state.x, state.y, state.theta), bank.x[selected], bank.P[selected]))
                for j, name in enumerate(names):
                    extra[f"nis_{name}"].append(stats.last_nis[j])
                    stats.last_nis[j] = math.nan
                for n in discrete:
                    extra[f"level_{n}"].append(self.net.states[n].domain.rank(self.levels[n]))
                for n, value in self.axis.items():
                    extra[f"csv_{n}"].append(value)
            if outcome is not None:
                break
            if t >= self.config.max_time:
                outcome = TIMEOUT
                self.log(t, "timeout", f"simulation budget of {self.config.max_time:g} s exhausted")
                self._stop_driving(t, arrived=False)
                break
            rover.step(max(min(nxt) - t, 0.0), command)
        wall = time.perf_counter() - wall0
        self._stop_driving(rover.state.t, arrived=False)
        trace = recorder.finish(tuple(leg.name for leg in m.world.legs))
        columns = dict(trace.columns)
        for key, values in extra.items():
            columns[key] = np.asarray(values, dtype=float if key.startswith(("csv_", "nees", "nis_")) else np.int64)
        trace = Trace(columns=columns, filters=trace.filters, sensors=trace.sensors, legs=trace.legs)
        t_end = rover.state.t
        faults, wrong = detection_report(self.injections, monitor.changes, t_end)
        warnings = late_injection_warnings(self.injections, t_end)
        for w in warnings:
            self.log(t_end, "warning", w.message)
        f = self.failure
        return RunResult(
            outcome=outcome, t_end=rover.state.t, achieved=tuple(self.achieved), reached=tuple(self.reached),
            failed_goal=f.goal if f else None,
            safed_by=(self.net.goals[f.goal].owner or f.goal) if f and f.goal in self.net.goals else None,
            reason=f.reason if f else None, t_fail=self.t_fail, events=tuple(self.events),
            visits=tuple(self.visits), legs=tuple(self.legs), injections=self.injections, seed=self.seed,
            final_levels=dict(self.levels), trace=trace, wall_time=wall,
            faults=tuple(faults), wrong_blame=tuple(wrong), warnings=tuple(warnings),
            consistency=stats.summary(),
        )

    def _initial_heading(self) -> float:
        """Along the first leg the initial elaboration drives (the rover starts lined up, as in drive())."""
        for (goal, a), spec in self.m.legs.items():
            if a == self.m.start and spec.leg is not None and self.sched.start(goal) == 0:
                return spec.leg.heading
        return 0.0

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

