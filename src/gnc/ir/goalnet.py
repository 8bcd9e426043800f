"""The goal-network IR: what a ``.gn`` program means, resolved and typed.

Built from the surface AST by :func:`gnc.analysis.resolve.resolve`; every later pass (the
static checks of the paper's Section IV, the lowering to hybrid automata, the runtime
executive) reads this and never the syntax.  All numbers are exact ``Fraction``s; names are
resolved (a site is its point, a level comparison is the set of allowed levels); every node
keeps the span of the source it came from.

Shape of a program::

    GoalNetwork
      types      : LevelType (ordered levels, lowest first) | VectorDomain | RealDomain
      sites      : name -> Site (a point)
      sensors    : name -> Sensor (runtime kind + numeric options)
      states     : name -> StateVar (category, domain, speed/rate bounds, bindings, rule)
      goals      : name -> Goal (kind, constrained state variable, constraint, tactics,
                   implicit 'during'/'before' children, duration, fault response)
      roots      : goals elaborated by no other goal (they run concurrently from the start)
      timings    : extra difference constraints between time points
      verify     : parameters, degradation models of uncontrollable variables, unsafe sets
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Mapping, Union

from gnc.diagnostics import Span
from gnc.ir.linear import LinExpr


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)


# ---- linear constraints (the expressions are :class:`gnc.ir.linear.LinExpr`) --------------------


@dataclass(frozen=True, slots=True)
class LinCon:
    """``expr op 0``, normalised to op in ``<=``, ``<``, ``=`` (and ``!=``) by negating ``>=`` and ``>``.

    Variables are qualified state components (``position.x``), scalar state variables,
    degradation clocks (``system_health.s``) or parameters (``alpha``).
    """

    expr: LinExpr
    op: str
    span: Span | None = _span()

    def holds(self, values: Mapping[str, Fraction]) -> bool:
        v = self.expr.evaluate(values)
        return {"<=": v <= 0, "<": v < 0, "=": v == 0, "!=": v != 0}[self.op]


# ---- conditions ----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LevelIn:
    """A discrete state variable's value lies in ``allowed`` (a comparison, resolved)."""

    var: str
    allowed: frozenset[str]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Linear:
    constraint: LinCon
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class AllOf:
    items: tuple["Condition", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class AnyOf:
    items: tuple["Condition", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Negation:
    item: "Condition"
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class GoalActive:
    goal: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Safing:
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Always:
    span: Span | None = _span()


Condition = Union[LevelIn, Linear, AllOf, AnyOf, Negation, GoalActive, Safing, Always]


def condition_vars(cond: Condition) -> frozenset[str]:
    """State variables (not components) a condition reads."""
    match cond:
        case LevelIn(var=var):
            return frozenset({var})
        case Linear(constraint=c):
            return frozenset(v.split(".")[0] for v in c.expr.variables)
        case AllOf(items=items) | AnyOf(items=items):
            return frozenset().union(*(condition_vars(i) for i in items))
        case Negation(item=item):
            return condition_vars(item)
        case GoalActive() | Safing() | Always():
            return frozenset()
    raise TypeError(f"not a condition: {cond!r}")


def linear_vars(cond: Condition) -> frozenset[str]:
    """The continuous variables and components (``position.x``) the linear comparisons inside a
    condition read: empty when it reads levels, goals and safing only."""
    match cond:
        case Linear(constraint=c):
            return frozenset(c.expr.variables)
        case AllOf(items=items) | AnyOf(items=items):
            return frozenset().union(*(linear_vars(i) for i in items))
        case Negation(item=item):
            return linear_vars(item)
    return frozenset()


# ---- domains and declarations -----------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LevelType:
    name: str
    levels: tuple[str, ...]  # lowest first
    span: Span | None = _span()

    def rank(self, level: str) -> int:
        return self.levels.index(level)


@dataclass(frozen=True, slots=True)
class VectorDomain:
    name: str | None
    components: tuple[str, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class RealDomain:
    name: str | None = None
    span: Span | None = _span()


Domain = Union[LevelType, VectorDomain, RealDomain]


@dataclass(frozen=True, slots=True)
class Site:
    name: str
    point: tuple[Fraction, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Sensor:
    name: str
    kind: str  # dgps | ladar | odometry (the runtime's models)
    options: tuple[tuple[str, Fraction | str], ...] = ()  # str: a word value (mode = scan)
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Binding:
    """A runtime binding: ``estimated by kalman_bank(gps, ladar, odometry)``."""

    func: str
    args: tuple[str, ...] = ()
    options: tuple[tuple[str, Fraction | str], ...] = ()  # keyword options: waypoint(position, slip = 1/50)
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Inject:
    """``inject ladar_drift(1/50) at 10``: ``name`` is SENSOR_MODE; the runtime checks both."""

    name: str
    severity: Fraction | None
    t: Fraction
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class RuleCase:
    level: str
    when: Condition | None  # None: otherwise
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class StateVar:
    name: str
    category: str  # controllable | uncontrollable | dependent
    domain: Domain
    speed: tuple[Fraction, Fraction] | None = None  # |velocity| bounds of a vector CSV (m/s)
    rate: tuple[Fraction, Fraction] | None = None  # d/dt bounds of a scalar CSV
    estimator: Binding | None = None
    controller: Binding | None = None
    initial: tuple[Fraction, ...] | str | None = None  # a point, a scalar (1-tuple) or a level
    rule: tuple[RuleCase, ...] | LinExpr | None = None  # dependent variables
    module: str = ""  # the file that declared it
    span: Span | None = _span()

    @property
    def is_discrete(self) -> bool:
        return isinstance(self.domain, LevelType)

    @property
    def components(self) -> tuple[str, ...]:
        if isinstance(self.domain, VectorDomain):
            return tuple(f"{self.name}.{c}" for c in self.domain.components)
        if isinstance(self.domain, RealDomain):
            return (self.name,)
        return ()


# ---- goals --------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class AtPoint:
    """Reach ``point`` (a site or a value); ``corridor``: half-width of the path there (m)."""

    point: tuple[Fraction, ...]
    site: str | None
    corridor: Fraction | None
    tolerance: Fraction
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class OnRoute:
    """Stay within the corridors of the legs that the goal's elaboration drives."""

    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class LevelSet:
    allowed: frozenset[str]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Region:
    """A convex region: the conjunction of linear constraints over the variable's components."""

    constraints: tuple[LinCon, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Unconstrained:
    span: Span | None = _span()


GoalConstraint = Union[AtPoint, OnRoute, LevelSet, Region, Unconstrained]


@dataclass(frozen=True, slots=True)
class Ref:
    goal: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Seq:
    items: tuple["Elaboration", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Par:
    items: tuple["Elaboration", ...]
    span: Span | None = _span()


Elaboration = Union[Ref, Seq, Par]


def elaboration_goals(elab: Elaboration) -> tuple[str, ...]:
    """Goal names of an elaboration, in order of appearance."""
    match elab:
        case Ref(goal=goal):
            return (goal,)
        case Seq(items=items) | Par(items=items):
            return tuple(g for item in items for g in elaboration_goals(item))
    raise TypeError(f"not an elaboration: {elab!r}")


@dataclass(frozen=True, slots=True)
class Tactic:
    index: int  # 1-based, in order of preference
    body: Elaboration
    guard: Condition | None = None
    explicit: bool = True  # False: written as 'elaborates' (the single, unconditional tactic)
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Goal:
    name: str
    kind: str  # maintain | achieve
    var: str
    constraint: GoalConstraint
    tactics: tuple[Tactic, ...] = ()
    during: tuple[str, ...] = ()  # implicit concurrent goals (same interval)
    before: tuple[str, ...] = ()  # implicit preceding goals (the interval just before the start)
    duration: tuple[Fraction, Fraction | None] | None = None  # [lb, ub]; ub None: unbounded
    on_fail: str = "safe"
    origin: str = "declared"  # declared | during | before
    owner: str | None = None  # for implicit goals: the goal whose clause made them
    span: Span | None = _span()

    @property
    def is_implicit(self) -> bool:
        return self.origin != "declared"

    def children(self) -> tuple[str, ...]:
        """Every goal this goal may elaborate: all tactics' goals, then its during/before goals."""
        names = [g for t in self.tactics for g in elaboration_goals(t.body)]
        return tuple(names) + self.during + self.before


@dataclass(frozen=True, slots=True)
class TimePoint:
    kind: str  # start | end
    goal: str

    def __str__(self) -> str:
        return f"{self.kind}({self.goal})"


@dataclass(frozen=True, slots=True)
class Timing:
    """``target - source in [lo, hi]`` (seconds)."""

    source: TimePoint
    target: TimePoint
    lo: Fraction | None
    hi: Fraction | None
    span: Span | None = _span()


# ---- verification ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Parameter:
    name: str
    lo: Fraction | None = None
    hi: Fraction | None = None
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class ThresholdStep:
    """``source -> target`` when the degradation clock reaches ``op threshold``."""

    source: str
    target: str
    op: str  # >= or >
    threshold: LinExpr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class ThresholdDegradation:
    """Fig. 7: a clock ``clock`` rising at a rate in ``rate``; steps at parameterised thresholds."""

    var: str
    clock: str
    rate: tuple[Fraction, Fraction]
    initial: Fraction
    steps: tuple[ThresholdStep, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class AnytimeDegradation:
    """The variable may drop to any lower level at any time (never rises)."""

    var: str
    span: Span | None = _span()


Degradation = Union[ThresholdDegradation, AnytimeDegradation]


@dataclass(frozen=True, slots=True)
class UnsafeSet:
    name: str
    when: Condition
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Verify:
    params: tuple[Parameter, ...] = ()
    degradations: tuple[Degradation, ...] = ()
    unsafe: tuple[UnsafeSet, ...] = ()
    span: Span | None = _span()


# ---- the program -----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class GoalNetwork:
    file: str
    types: Mapping[str, Domain]
    constants: Mapping[str, Fraction]
    sites: Mapping[str, Site]
    sensors: Mapping[str, Sensor]
    states: Mapping[str, StateVar]
    goals: Mapping[str, Goal]  # declared goals in source order, then implicit ones
    roots: tuple[str, ...]
    timings: tuple[Timing, ...] = ()
    verify: Verify = field(default_factory=Verify)
    modules: tuple[str, ...] = ()  # files read, the main one first
    injections: tuple[Inject, ...] = ()  # fault injections the runtime applies (``inject``)

    def goal(self, name: str) -> Goal:
        return self.goals[name]

    def state(self, name: str) -> StateVar:
        return self.states[name]

    def pose(self) -> StateVar | None:
        """The rover's pose: the network's one controllable vector variable (``None``: none, or several)."""
        poses = [v for v in self.states.values() if v.category == "controllable" and isinstance(v.domain, VectorDomain)]
        return poses[0] if len(poses) == 1 else None

    def subtree(self, names) -> list[str]:
        """``names`` and every goal they may elaborate, transitively, in declaration order."""
        seen, stack = set(), list(names)
        while stack:
            name = stack.pop()
            if name not in seen:
                seen.add(name)
                stack.extend(self.goals[name].children())
        return [name for name in self.goals if name in seen]

    def parents(self) -> dict[str, str]:
        """Goal -> the goal that elaborates it (roots are absent)."""
        out: dict[str, str] = {}
        for goal in self.goals.values():
            for child in goal.children():
                out[child] = goal.name
        return out
