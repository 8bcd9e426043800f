"""Mission preparation: from a prepared goal network to a :class:`Mission` ready to fly.

:func:`prepare` checks that the runtime can fly the network (``RT010``, ``RT011``), builds the world
from the mission's sites and the corridors (``within``) of its achieve-at goals, enumerates every
leg an achieve-at goal may drive over all tactic choices, and binds the level variables to the
sensors whose health votes estimate them. :meth:`Mission.fly` flies it
(:mod:`gnc.runtime.executive.flight`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction

from gnc.diagnostics import Diagnostic, GncError
from gnc.ir import goalnet as ir
from gnc.lowering.elaboration import Semantics
from gnc.analysis.report import StaticReport
from gnc.runtime.bindings import binding_problems, build_sensors, mission_injections, rover_truth
from gnc.runtime.executive.flight import ExecutiveConfig, fly
from gnc.runtime.executive.results import RunResult, configuration_key
from gnc.runtime.faults import Injection
from gnc.runtime.health import Health
from gnc.runtime.types import Sensor
from gnc.runtime.world import Leg, Site, World, room_world, world_from_route

__all__ = ["DEFAULT_CORRIDOR", "LegSpec", "Mission", "prepare"]

DEFAULT_CORRIDOR = 1.0  # m: world geometry for a leg without 'within' (its corridor is not checked)


def _rt(code: str, message: str, span=None, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, span, help=help))


@dataclass(frozen=True, slots=True)
class LegSpec:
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
    legs : mapping (goal, start point) -> LegSpec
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
    locations : mapping of configuration key to str
        The lowered model's location name of each configuration (:func:`configuration_key`): the
        flight's visits carry the names the checker's counterexamples use.  Empty when the network
        does not lower (the visits are then named after their branch goals).
    modelled : frozenset of str
        Level variables whose changes the verified model covers (``Semantics.covered``): those
        with a ``degrades`` model, and those only a degrading dependent variable's rule reads.  The
        log notes a change of any other, except of a dependent variable without a model of its
        own: the model evaluates its rule on the levels it tracks, so its change is noted through
        the unmodelled variable it reads (as the conformance oracle judges runs).
    """

    report: StaticReport
    world: World
    pose: str
    start: tuple[float, float]
    legs: Mapping[tuple[str, tuple[float, float]], LegSpec]
    usv_sensor: Mapping[str, str]
    speed: tuple[float, float]
    axes: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    modelled: frozenset[str] = frozenset()
    locations: Mapping[tuple, str] = field(default_factory=dict)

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
        return fly(self, self.injections + tuple(injections), seed, config or ExecutiveConfig())


def prepare(report: StaticReport) -> Mission:
    """Build the :class:`Mission` of a prepared network.

    Raises
    ------
    GncError
        ``RT010`` an unknown sensor option, ``RT011`` a network the runtime cannot fly.
    """
    net = report.network
    _check_extent(net)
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
        for var in ir.linear_vars(cond):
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
    specs = {key: (a, b, float(c) if c is not None else DEFAULT_CORRIDOR, c is not None)
             for key, (a, b, c) in logic.legs(pose.name, start).items()}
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
        legs[(goal, a)] = LegSpec(goal, a, b, leg, checked)
    speed = tuple(float(s) for s in (pose.speed or (Fraction(1, 10), Fraction(1))))
    modelled = logic.covered()
    return Mission(report, world, pose.name, start, legs, usv_sensor, speed, axes, modelled, _location_names(report))


def _location_names(report: StaticReport) -> dict[tuple, str]:
    from gnc.lowering.automata import LoweringError, lower

    try:
        lowered = lower(report)
    except LoweringError:  # the flight still flies; its visits are named after their branch goals
        return {}
    return {configuration_key(c.group, c.running, c.position, c.decided): name
            for name, c in lowered.locations.items() if name not in lowered.holds}


def _conditions(net: ir.GoalNetwork) -> list[ir.Condition]:
    out: list[ir.Condition] = []
    for v in net.states.values():
        if isinstance(v.rule, tuple):
            out += [c.when for c in v.rule if c.when is not None]
    for g in net.goals.values():
        out += [t.guard for t in g.tactics if t.guard is not None]
    return out


#: The simulated world's reach (m): every target of the rover within this distance of its start, per
#: axis.  The world (walls, pillars, the LADAR's map) is built around the whole route; a 10 km route
#: takes about 3 GB and 25 s to build, a route at 1e30 m could not be built at all.
WORLD_REACH = 2000
#: The largest initial value the simulator starts a variable from (its state is in floats).
FLOAT_REACH = 1e9


def _check_extent(net: ir.GoalNetwork) -> None:
    """``RT011`` for a target of a controllable variable beyond :data:`WORLD_REACH` of its initial
    value in some component (exact arithmetic: a coordinate too large for a float is refused, not
    an overflow)."""
    problems = []
    for var in net.states.values():
        if var.category == "controllable" and isinstance(var.initial, tuple) \
                and any(abs(v) > FLOAT_REACH for v in var.initial):
            problems.append(Diagnostic("RT011", f"the runtime cannot fly '{var.name}' from its initial value: "
                                       f"a component is beyond {FLOAT_REACH:g} in magnitude", var.span))
    for goal in net.goals.values():
        c, var = goal.constraint, net.states.get(goal.var)
        if not isinstance(c, ir.AtPoint) or var is None or not isinstance(var.initial, tuple) \
                or len(var.initial) != len(c.point):
            continue
        far = max(abs(p - p0) for p, p0 in zip(c.point, var.initial))
        if far > WORLD_REACH:
            what = f"site '{c.site}'" if c.site else "its target"
            problems.append(Diagnostic(
                "RT011", f"the runtime cannot fly {goal.owner or goal.name}: {what} is {_distance_text(far)} "
                f"from {var.name}'s initial value, beyond the simulated world's reach of {WORLD_REACH}",
                c.span or goal.span, help="the built-in rover's world is built around the whole route; "
                "split the mission, or check the units (metres, radians)"))
    if problems:
        raise GncError(problems)


def _distance_text(d) -> str:
    return f"{float(d):.4g}" if d < 10**300 else f"about 1e{len(str(int(d))) - 1}"
