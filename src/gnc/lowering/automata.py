"""Goal network -> linear hybrid automata (the paper's Section IV, steps 1-5).

Input: the prepared network (:class:`gnc.analysis.report.StaticReport`).  Output: a
:class:`gnc.ir.automaton.System` — one automaton ``goals`` for the controllable variables
and one automaton per degrading discrete variable — with the initial region and the unsafe
set derived from the goals.  The construction, in the paper's terms:

**Configurations (locations of ``goals``).**  Walking the groups in temporal order, a
configuration is a group together with the tactic choices made so far: the goals *running*
in it (active in the group, in the chosen tactics) and where the controllable variables are.
Only configurations reachable from the initial one are built (step 5: unreachable locations
are never made).  A location is named after its *branch goals* — running goals on
controllable variables that are not ancestors of other running ones (``GetToC1``).

**Flows and invariants (step 1).**  A running ``achieve V at P`` branch goal drives the leg
from where ``V`` is to ``P`` along the straight line, at a speed in the variable's
``speed in [lo, hi]``: the paper's ``dx in [1/10, 1], dy = 0``.  The invariant keeps the
progress along the leg at most the target's (``x <= 6``) and the exit guard requires it
(``x >= 6``).  Other controllable components are still (rate 0).

**Elaboration and transition logic (steps 2-3).**  Leaving a group requires the completion
of the goals that end there and their constraints (transition logic).  The goals that start
there are then elaborated: each goal with tactics takes its first *viable* tactic — guard
true, preceding (``before``) conditions held, entry constraints hold — and when none is, or
a starting goal's constraint is already violated, the exit goes to ``Safing`` (the fault
response of re-elaboration failing).  After the last group: ``Success``.

**Timed goals (step 4).**  A goal with ``duration [lb, ub]`` gets a clock, reset when it
starts; ``t <= ub`` is an invariant while it runs, ``t >= lb`` part of its completion; an
achieve goal still running at ``ub`` times out to ``Safing``.

**Uncontrollable and discrete dependent variables.**  Each variable with a degradation model
in the ``verify`` block gets an automaton whose locations are the levels it can take.  A
threshold model is the paper's Fig. 7: a clock rising at a rate in ``[a, b]``, leaving level
``L_k`` when it reaches ``theta_k`` (invariant ``s <= theta_k``); the last level holds the
clock still.  Its thresholds are ordered (``theta_0 < theta_1 < ...``, an initial constraint).
``goals`` reads such a level through the clock, as the paper does: ``L_k`` iff
``theta_{k-1} <= s < theta_k``.  An ``anytime`` model may drop to any lower level at any
moment; its level is kept in a discrete variable that ``goals`` reads.  A dependent
variable without a model of its own is read through its rule from the variables it depends
on; a variable without a model keeps its initial level.

**Uncontrollable events are never blocked.**  Every degradation is a labelled transition
(the label names the level reached, ``Fair``, or ``var_Fair`` when several variables
degrade); ``goals`` offers every label in every location: to ``Safing`` where a running goal's
constraint is violated by it (its fault response), a self-loop elsewhere.  This is the
deliberate correction of Fig. 8, where a declared but unoffered label blocks the health
automaton.

**Unsafe set.**  Derived from the goals: for every location and every running goal with a
level constraint, the location together with each level assignment violating it; ``Safing``
with every degrading variable still at its initial level (safing no fault justified); and the
user's ``unsafe`` sets.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from fractions import Fraction
from math import isqrt
from typing import Iterable

from gnc.analysis.report import StaticReport
from gnc.analysis.schedule import Choice, Schedule
from gnc.diagnostics import Diagnostic, GncError, Span
from gnc.ir import automaton as ha
from gnc.ir import goalnet as ir
from gnc.ir.linear import CONVERSE, format_number, gn_spelling
from gnc.lowering.elaboration import NEXT, SAFING, SUCCESS, Env, NotRepresentable, Semantics

GOALS = "goals"
MAX_CONFIGURATIONS = 10_000


class LoweringError(GncError):
    pass


# ---- degrading variables --------------------------------------------------------------


@dataclass
class Degrading:
    """A discrete variable with a degradation model: its automaton and how ``goals`` reads it."""

    var: ir.StateVar
    model: ir.Degradation
    levels: tuple[str, ...]  # the levels it can take, from the initial one downwards
    automaton: str
    clock: str | None = None  # threshold model: the clock's HA name
    thresholds: tuple[ha.LinExpr, ...] = ()  # threshold model: leaving levels[k] at thresholds[k]
    level_var: str = ""  # the discrete variable holding the level's rank (0: the lowest reachable)
    labels: dict[str, str] = field(default_factory=dict)  # level reached -> label

    @property
    def initial(self) -> str:
        return self.levels[0]

    def reads(self, allowed: Iterable[str]) -> list[list[ha.Constraint]]:
        """Conjunctions (a union) that ``goals`` tests for 'the variable is in ``allowed``'."""
        ks = sorted(k for k, level in enumerate(self.levels) if level in allowed)
        if len(ks) == len(self.levels):
            return [[]]
        out = []
        v = ha.LinExpr.var(self.level_var)
        for segment in _segments(ks):
            lo, hi = segment[0], segment[-1]  # levels[lo..hi]; a higher index is a lower level
            rank_hi, rank_lo = self.rank(self.levels[lo]), self.rank(self.levels[hi])
            if rank_lo == rank_hi:
                out.append([ha.Constraint(v - rank_lo, "=")])
                continue
            cons = []
            if hi < len(self.levels) - 1:
                cons.append(ha.Constraint(v - rank_lo, ">="))
            if lo > 0:
                cons.append(ha.Constraint(v - rank_hi, "<="))
            out.append(cons)
        return out

    def rank(self, level: str) -> int:
        return len(self.levels) - 1 - self.levels.index(level)


def _segments(ks: list[int]) -> list[list[int]]:
    out: list[list[int]] = []
    for k in ks:
        if out and out[-1][-1] == k - 1:
            out[-1].append(k)
        else:
            out.append([k])
    return out


# ---- the lowering ---------------------------------------------------------------------


@dataclass(frozen=True)
class Config:
    group: int  # index into schedule.groups
    running: frozenset[str]
    position: tuple[tuple[str, tuple[Fraction, ...]], ...]  # CSV -> value at the group's start
    decided: frozenset[Choice]


@dataclass
class Lowered:
    """The system and the bookkeeping that maps it back to the goal network."""

    system: ha.System
    locations: dict[str, Config]  # goals location name -> configuration
    degrading: dict[str, Degrading]
    names: dict[str, str]  # state component / clock -> HA variable
    notes: list[str] = field(default_factory=list)  # approximations made, for the output's header
    unsafe_reasons: list[str] = field(default_factory=list)  # one per disjunct of system.unsafe
    holds: dict[str, Config] = field(default_factory=dict)  # hold location -> its configuration
    corridors: frozenset[str] = frozenset()  # locations whose legs are corridors (not the centre line)


def lower(report: StaticReport) -> Lowered:
    first = _Lowering(report)
    lowered = first.run()
    if not first.corridor_vars:
        return lowered
    # Legs become corridors where a position property is live (a region goal runs, a user unsafe
    # set reads the position there) and in the locations that lead into those (their arrival, anywhere
    # within the tolerance, is where the live location starts); elsewhere the centre line gives the
    # same verdicts at a fraction of the cost.
    live = first.position_live(lowered)
    if not live:
        return lowered
    goals = lowered.system.automaton(GOALS)
    by_name = dict(lowered.locations)
    wanted = set(live)
    for loc in goals.locations:
        if loc.name in by_name and any(t.target in live for t in loc.transitions):
            wanted.add(loc.name)
    second = _Lowering(report)
    second.corridor_configs = {by_name[n] for n in wanted if n in by_name}
    return second.run()


class _Lowering:
    def __init__(self, report: StaticReport):
        self.report = report
        self.net: ir.GoalNetwork = report.network
        self.sched: Schedule = report.schedule
        self.sem = Semantics(report)
        self.parents = self.net.parents()
        self.csv = [v for v in self.net.states.values() if v.category == "controllable"]
        self.names: dict[str, str] = {}
        self.variables: list[ha.Variable] = []
        self.degrading: dict[str, Degrading] = {}
        self._labels_taken: set[str] = set()  # labels given so far (see _label)
        self.notes: list[str] = []
        self.errors: list[Diagnostic] = []
        self.timed = [g for g in self.net.goals.values() if g.duration is not None and not g.is_implicit]
        self.timers = self.sem.timers()
        self.corridor_vars = self._position_read()
        self.corridor_configs: set[Config] = set()  # configurations whose legs are corridors
        self.corridor_locations: set[str] = set()
        self._here = ""
        self._config: Config | None = None  # the configuration being built
        self.taken: set[str] = {SUCCESS, SAFING}
        self.holds: dict[Config, list[ha.Location]] = {}  # configuration -> its hold locations
        self.hold_of: dict[str, Config] = {}
        self.unjustified: list[tuple[str, tuple, str]] = []  # (location, guard, why): safing no fault justifies

    # -------------------------------------------------------------- names and variables
    def _declare(self, preferred: str, fallback: str, kind: str, span=None) -> str:
        taken = {v.name for v in self.variables} | {GOALS}
        name = preferred if preferred not in taken else fallback
        k = 2
        base = name
        while name in taken:
            name = f"{base}{k}"
            k += 1
        self.variables.append(ha.Variable(name, kind, span))
        return name

    def _setup_variables(self) -> None:
        components = [c for v in self.csv for c in v.components]
        short = [c.split(".")[-1] for c in components]
        for full, s in zip(components, short):
            preferred = s if short.count(s) == 1 else full.replace(".", "_")
            self.names[full] = self._declare(preferred, full.replace(".", "_"), "analog",
                                             self.net.states[full.split(".")[0]].span)
        for model in self.net.verify.degradations:
            var = self.net.states[model.var]
            if isinstance(model, ir.ThresholdDegradation):
                clock = self._declare(model.clock, f"{var.name}_{model.clock}", "analog", model.span)
                self.names[f"{var.name}.{model.clock}"] = clock
        for p in self.net.verify.params:
            self.names[p.name] = self._declare(p.name, f"param_{p.name}", "parameter", p.span)
        for model in self.net.verify.degradations:
            var = self.net.states[model.var]
            self.names[f"{var.name}.level"] = self._declare(f"{var.name}_level", f"{var.name}_level", "discrete",
                                                             model.span)
        for goal in self.timed:
            self.names[f"{goal.name}.clock"] = self._declare(f"t_{goal.name}", f"t_{goal.name}", "clock", goal.span)
        for timer in self.timers:
            self.names[f"{timer.name}.clock"] = self._declare(f"t_{timer.name}", f"t_{timer.name}", "clock",
                                                              timer.span)

    def _lin(self, e: ir.LinExpr) -> ha.LinExpr:
        """An IR expression over the model's variables (a continuous dependent variable through its rule)."""
        out = ha.LinExpr.constant(e.const)
        for v, c in e.coeffs:
            var = self.net.states.get(v)
            if var is not None and var.category == "dependent" and isinstance(var.rule, ir.LinExpr):
                out = out + self._lin(var.rule) * c
            elif v in self.names:
                out = out + ha.LinExpr.var(self.names[v], c)
            else:
                raise LoweringError(Diagnostic("GN305", f"the model has no variable for '{v}' (only controllable "
                                               "components, their dependent combinations and parameters)"))
        return out

    def _setup_degrading(self) -> None:
        several = len(self.net.verify.degradations) > 1
        for model in self.net.verify.degradations:
            var = self.net.states[model.var]
            initial = var.initial if isinstance(var.initial, str) else var.domain.levels[-1]
            if isinstance(model, ir.ThresholdDegradation):
                levels, thresholds = [initial], []
                steps = {s.source: s for s in model.steps}
                while levels[-1] in steps:
                    step = steps.pop(levels[-1])
                    if step.target in levels:
                        break
                    levels.append(step.target)
                    thresholds.append(self._lin(step.threshold))
                for leftover in steps.values():
                    self.errors.append(Diagnostic(
                        "GN301", f"the step {leftover.source} -> {leftover.target} of '{var.name}' is never taken: "
                        f"the chain of steps starts at the initial level {initial}", leftover.span))
                d = Degrading(var, model, tuple(levels), self._automaton_name(var.name),
                              clock=self.names[f"{var.name}.{model.clock}"],
                              thresholds=tuple(thresholds), level_var=self.names[f"{var.name}.level"])
            else:
                top = var.domain.levels.index(initial)
                levels = tuple(reversed(var.domain.levels[: top + 1]))
                d = Degrading(var, model, levels, self._automaton_name(var.name),
                              level_var=self.names[f"{var.name}.level"])
            for level in d.levels[1:]:
                d.labels[level] = self._label(level, var.name if several else None)
            self.degrading[var.name] = d

    @staticmethod
    def _automaton_name(var_name: str) -> str:
        """The degrading variable's automaton: its own name, unless that is the goals automaton's."""
        return var_name if var_name != GOALS else f"{var_name}_var"

    def _label(self, level: str, prefix: str | None) -> str:
        """The label of reaching ``level``: ``Fair`` (``var_Fair``); unique even when level names
        differ only in case (``Wait`` and ``wait``: ``Wait``, then ``wait``, then ``wait_2``)."""
        taken = {l for d in self.degrading.values() for l in d.labels.values()} | self._labels_taken
        for candidate in (level.capitalize(), level):
            label = f"{prefix}_{candidate}" if prefix else candidate
            if label not in taken:
                break
        k = 2
        base = label
        while label in taken:
            label, k = f"{base}_{k}", k + 1
        self._labels_taken.add(label)
        return label

    # -------------------------------------------------------------- level semantics
    def _assignments(self) -> list[dict[str, str]]:
        names = list(self.degrading)
        return [dict(zip(names, combo)) for combo in itertools.product(*(self.degrading[n].levels for n in names))]

    def _holds(self, cond: ir.Condition, assignment: dict[str, str]) -> bool:
        """A condition on the levels of an assignment of the degrading variables (the shared semantics)."""
        try:
            return self.sem.holds(cond, Env(assignment))
        except NotRepresentable as e:
            raise LoweringError(_not_lowered(e)) from None

    def _goal_ok(self, goal: ir.Goal, assignment: dict[str, str]) -> bool:
        return self.sem.goal_holds(goal, Env(assignment))

    def _cubes(self, assignments: list[dict[str, str]]) -> list[dict[str, frozenset[str]]]:
        """A compact union of cubes (per-variable level sets) covering exactly ``assignments``."""
        names = list(self.degrading)
        rows = {tuple(a[n] for n in names) for a in assignments}

        order = [self.degrading[n].levels for n in names]

        def key(row: tuple) -> tuple:
            return tuple(order[i].index(v) if v is not None else -1 for i, v in enumerate(row))

        def split(rows: set[tuple], depth: int) -> list[dict[str, frozenset[str]]]:
            # Iterate in level order, never in set order: the output must not depend on hashing.
            if not rows:
                return []
            if depth == len(names):
                return [{}]
            by_value: dict[str, set] = {}
            for r in sorted(rows, key=key):
                by_value.setdefault(r[depth], set()).add(r[depth + 1:])
            groups: dict[frozenset, set[str]] = {}
            for value, rest in by_value.items():
                groups.setdefault(frozenset(rest), set()).add(value)
            out = []
            full = set(self.degrading[names[depth]].levels)
            for rest, values in groups.items():
                prefix = {} if values == full else {names[depth]: frozenset(values)}
                for cube in split({(None,) * (depth + 1) + r for r in rest}, depth + 1):
                    out.append({**prefix, **cube})
            return out

        return split(rows, 0)

    def _cube_guards(self, cube: dict[str, frozenset[str]]) -> list[list[ha.Constraint]]:
        parts = [self.degrading[v].reads(levels) for v, levels in cube.items()]
        return [[c for conj in combo for c in conj] for combo in itertools.product(*parts)] if parts else [[]]

    def _partition_guards(self, outcome_of) -> dict[object, list[list[ha.Constraint]]]:
        """Group level assignments by ``outcome_of(assignment)``; guards for each outcome."""
        by_outcome: dict[object, list[dict[str, str]]] = {}
        for a in self._assignments():
            by_outcome.setdefault(outcome_of(a), []).append(a)
        if len(by_outcome) == 1:
            return {next(iter(by_outcome)): [[]]}
        return {o: [g for cube in self._cubes(assigns) for g in self._cube_guards(cube)]
                for o, assigns in by_outcome.items()}

    # -------------------------------------------------------------- configurations
    def _initial_config(self) -> list[tuple[Config, dict[str, str] | None]]:
        position = []
        for v in self.csv:
            if v.initial is None or isinstance(v.initial, str):
                self.errors.append(Diagnostic("GN303", f"the lowering needs the initial value of '{v.name}' "
                                              "('initially ...')", v.span))
                return []
            position.append((v.name, tuple(v.initial)))
        if not self.sched.groups:
            return []
        return [(Config(-1, frozenset(), tuple(position), frozenset()), None)]

    def _branches(self, running: frozenset[str]) -> list[str]:
        return list(self.sem.branches(running))

    def _entering(self, config: Config, assignment: dict[str, str]):
        """Where a boundary leads under ``assignment``: a next configuration, Success or Safing."""
        try:
            crossing = self.sem.cross(config.group, config.running, config.decided, Env(assignment))
        except NotRepresentable as e:
            raise LoweringError(_not_lowered(e)) from None
        if crossing.outcome != NEXT:
            return crossing.outcome, crossing
        position = self.sem.position_after(dict(config.position), crossing.ending)
        return Config(crossing.group, crossing.running, tuple(sorted(position.items())), crossing.decided), crossing

    # -------------------------------------------------------------- geometry
    def _leg(self, var: ir.StateVar, start, goal: ir.Goal):
        target = goal.constraint.point
        d = [Fraction(b) - Fraction(a) for a, b in zip(start, target)]
        comps = [self.names[c] for c in var.components]
        if not any(d):
            return [], [], [], []  # already there
        progress = ha.LinExpr.of({n: k for n, k in zip(comps, d)})
        goal_value = sum((k * t for k, t in zip(d, target)), Fraction(0))
        if var.name in self.corridor_vars and self._config in self.corridor_configs:
            return self._corridor_leg(var, comps, d, start, target, progress, goal_value, goal)
        invariant = [_normalised(ha.Constraint(progress - goal_value, "<=", goal.span))]
        arrived = [_normalised(ha.Constraint(progress - goal_value, ">=", goal.span))]
        rates = self._leg_rates(var, comps, d, goal, start)
        return rates, invariant, arrived, d

    def _corridor_leg(self, var, comps, d, start, target, progress, goal_value, goal):
        """A leg as a region: any path inside the corridor (``within W``; none: any lateral offset),
        arriving anywhere within the tolerance (a square of half-side ``T`` in the leg's frame, which
        contains the executive's tolerance disc), progressing at a speed in ``[lo, hi]``."""
        if len(comps) != 2:
            raise LoweringError(Diagnostic("GN305", f"a position property on '{var.name}' needs its legs as "
                                           "corridors, which the lowering builds for planar variables only",
                                           goal.span))
        at: ir.AtPoint = goal.constraint
        self.corridor_locations.add(self._here)
        norm2 = d[0] * d[0] + d[1] * d[1]
        norm = _exact_sqrt(norm2)
        if norm is None:
            low, high = _sqrt_bounds(norm2)
            self.notes.append(f"{_leg_name(goal, start)} has an irrational length; its corridor, tolerance and "
                              "speed are widened to rational outer bounds (sound for safety)")
        else:
            low = high = norm
        tol = Fraction(at.tolerance)
        if at.corridor is not None:  # the previous leg arrives anywhere in its tolerance square
            for prev in self.net.goals.values():
                if prev.var == var.name and isinstance(prev.constraint, ir.AtPoint) and not prev.is_implicit \
                        and self.sched.end(prev.name) == self.sched.start(goal.name) \
                        and prev.constraint.point == tuple(start) \
                        and Fraction(prev.constraint.tolerance) * Fraction(3, 2) > Fraction(at.corridor):
                    raise LoweringError(Diagnostic(
                        "GN305", f"{prev.name} arrives within {prev.constraint.tolerance} of its target, but the "
                        f"corridor of {goal.name} from there is only {at.corridor} wide: arrivals the executive "
                        "accepts would start outside the model's corridor (a time-lock)", goal.span,
                        help=f"give {goal.name} 'within' at least 3/2 of {prev.name}'s tolerance"))
        normal = ha.LinExpr.of({comps[0]: -d[1], comps[1]: d[0]})
        lateral0 = -d[1] * Fraction(target[0]) + d[0] * Fraction(target[1])
        span = goal.span
        invariant = [_normalised(ha.Constraint(progress - goal_value - tol * high, "<=", span))]
        if at.corridor is not None:
            w = Fraction(at.corridor) * high
            invariant += [_normalised(ha.Constraint(normal - lateral0 - w, "<=", span)),
                          _normalised(ha.Constraint(normal - lateral0 + w, ">=", span))]
        lo, hi = var.speed or (Fraction(0), Fraction(1))
        if lo > 0:
            # The funnel: near the corridor's end it narrows to the arrival square, |lateral| <= T +
            # k (end - progress) with k = the steepest lateral-to-progress rate ratio the speeds admit.
            # A point outside it cannot reach the arrival square at any admitted speed (the lateral
            # offset cannot shrink faster than k times the progress grows): formerly the rover could
            # drive there and stop, time unable to pass and no exit enabled (a time-lock, HY202:
            # the runs died and a 'safe' held vacuously for them).  On the funnel's faces time can
            # pass (lateral rate -k lo, progress rate lo), so no reachable state of the leg is stuck.
            k = (hi * high) / (lo * low)
            end = goal_value + tol * high
            for sign in (1, -1):
                invariant.append(_normalised(ha.Constraint(
                    (normal - lateral0) * sign - tol * high - (progress - end) * (-k), "<=", span)))
        arrived = [_normalised(ha.Constraint(progress - goal_value + tol * high, ">=", span)),
                   _normalised(ha.Constraint(normal - lateral0 - tol * high, "<=", span)),
                   _normalised(ha.Constraint(normal - lateral0 + tol * high, ">=", span))]
        along = ha.LinExpr.of({c: k for c, k in zip(comps, d)})
        rates = [_normalised(ha.Constraint(along - lo * low, ">=", span)),
                 _normalised(ha.Constraint(along - hi * high, "<=", span)),
                 _normalised(ha.Constraint(normal - hi * high, "<=", span)),
                 _normalised(ha.Constraint(normal + hi * high, ">=", span))]
        return rates, invariant, arrived, d

    def _leg_rates(self, var, comps, d, goal, start) -> list[ha.Constraint]:
        if isinstance(var.domain, ir.RealDomain):
            lo, hi = var.rate or (Fraction(0), Fraction(1))
            sign = 1 if d[0] > 0 else -1
            a, b = sorted((sign * lo, sign * hi))
            return list(ha.rate_interval(comps[0], a, b, goal.span))
        lo, hi = var.speed or (Fraction(0), Fraction(1))
        nonzero = [i for i, k in enumerate(d) if k]
        rates: list[ha.Constraint] = []
        for i, k in enumerate(d):
            if not k:
                rates.append(ha.rate_equals(comps[i], 0, goal.span))
        if len(nonzero) == 1:
            i = nonzero[0]
            sign = 1 if d[i] > 0 else -1
            a, b = sorted((sign * lo, sign * hi))
            return list(ha.rate_interval(comps[i], a, b, goal.span)) + rates
        p = nonzero[0]
        for j in nonzero[1:]:  # stay on the line: d_p * dv_j - d_j * dv_p = 0
            rates.append(_normalised(ha.Constraint(ha.LinExpr.of({comps[j]: d[p], comps[p]: -d[j]}), "=",
                                                   goal.span)))
        norm2 = sum((k * k for k in d), Fraction(0))
        norm = _exact_sqrt(norm2)
        if norm is None:
            low, high = _sqrt_bounds(norm2)
            self.notes.append(f"{_leg_name(goal, start)} has an irrational length; its speed interval is widened "
                              "to a rational outer bound (sound for safety)")
        else:
            low = high = norm
        along = ha.LinExpr.of({c: k for c, k in zip(comps, d)})  # d . v = |v| |d| on the line
        rates.append(_normalised(ha.Constraint(along - lo * low, ">=", goal.span)))
        rates.append(_normalised(ha.Constraint(along - hi * high, "<=", goal.span)))
        return rates

    # -------------------------------------------------------------- construction
    def run(self) -> Lowered:
        refusals = self.sem.refusals()
        if refusals:
            raise LoweringError(refusals)
        self._setup_variables()
        self._setup_degrading()
        for name in sorted(self.sem.stands_in()):
            by = sorted(d.var for d in self.net.verify.degradations if name in self.sem.depends(d.var))
            initial = self.net.states[name].initial
            self.notes.append(f"'{name}' has no 'degrades' of its own: {' and '.join(by)} stands for it where "
                              f"{'their rules read' if len(by) > 1 else 'its rule reads'} it, but the "
                              f"conditions that read '{name}' directly see it at {initial} in the model "
                              f"(add '{name} degrades ...' to 'verify' to verify its faults there)")
        if self.errors:
            raise LoweringError(self.errors)
        labels = [(d, level, label) for d in self.degrading.values() for level, label in d.labels.items()]
        start = self._initial_config()
        if self.errors:
            raise LoweringError(self.errors)
        locations: dict[Config, ha.Location] = {}
        names: dict[Config, str] = {}
        taken = self.taken
        pending: list[Config] = []
        initial_disjuncts: list[tuple[Config | str, list[ha.Constraint]]] = []

        def name_of(config: Config | str) -> str:
            if isinstance(config, str):
                return config
            if config not in names:
                base = "_".join(self._branches(config.running)) or f"Group{config.group + 1}"
                name, k = base, 2
                while name in taken:
                    name, k = f"{base}_{k}", k + 1
                taken.add(name)
                names[config] = name
                pending.append(config)
                if len(names) > MAX_CONFIGURATIONS:
                    raise LoweringError(Diagnostic("GN304", f"the goal network has more than {MAX_CONFIGURATIONS} "
                                                   "configurations; the lowering stopped"))
            return names[config]

        # The initial elaboration: the boundary before the first group, at the initial levels.
        initial_levels = {n: d.initial for n, d in self.degrading.items()}
        target = self._entering(start[0][0], initial_levels)[0] if start else SAFING
        initial_disjuncts.append((target, []))
        name_of(target)
        while pending:
            config = pending.pop(0)
            locations[config] = self._location(config, name_of, labels)
        for config, holds in self.holds.items():
            for hold in holds:
                self.hold_of[hold.name] = config
        automata = [self._goals_automaton(locations, names, initial_disjuncts, labels)]
        automata += [self._degrading_automaton(d) for d in self.degrading.values()]
        initial = self._initial_region(initial_disjuncts, name_of)
        unsafe, reasons = self._unsafe_region(locations, names)
        system = ha.System(tuple(self.variables), tuple(automata), initial, unsafe, span=None)
        problems = [d for d in system.validate() if d.severity == "error"]
        if problems:
            raise RuntimeError("the lowering built an ill-formed system: " + "; ".join(p.message for p in problems))
        self._check_initial(initial)
        by_name = {names[c]: c for c in locations}
        by_name.update(self.hold_of)
        return Lowered(system, by_name, self.degrading, self.names, self.notes, reasons, dict(self.hold_of),
                       frozenset(self.corridor_locations))

    def _location(self, config: Config, name_of, labels) -> ha.Location:
        here = name_of(config)
        self._config = config
        self._here = here
        first_unjustified = len(self.unjustified)
        running = [self.net.goals[g] for g in sorted(config.running, key=list(self.net.goals).index)]
        position = dict(config.position)
        rates: list[ha.Constraint] = []
        forced: list[tuple[str, list, list, list]] = []  # legs whose motion is forced: goal, arrival, rates, still
        invariant: list[ha.Constraint] = []
        arrived: list[ha.Constraint] = []
        forced_arrival: list[ha.Constraint] = []
        branches = set(self._branches(config.running))
        group = self.sched.groups[config.group]
        rank_end = self.sem.end_of(config.group, config.running, config.decided)
        for var in self.csv:
            leg_goal = next((g for g in running if g.name in branches and g.var == var.name
                             and isinstance(g.constraint, ir.AtPoint)), None)
            still = [ha.rate_equals(self.names[c], 0) for c in var.components]
            if leg_goal is None:
                rates += still
                continue
            r, inv, arr, _ = self._leg(var, position[var.name], leg_goal)
            if not r:
                r = still
            rates += r
            invariant += inv
            if self.sched.end(leg_goal.name) != rank_end:
                # the leg goes on past this boundary (a time point of another goal, or of an
                # alternative tactic: nothing happens at it in this configuration): leaving the
                # group does not wait for the arrival, as the executive does not
                continue
            arrived += arr
            if arr and self._forced(var):
                forced_arrival += arr
                forced.append((leg_goal.name, arr, r, still))
        # timed goals and timing constraints: clocks with upper bounds (invariants, timeouts) and
        # lower bounds (part of the completion)
        uppers: list[tuple[str, Fraction, bool, object, str]] = []  # clock, ub, ends here, span, what
        for g in running:
            bounds = self.sem.timed(g)
            if bounds is None:
                continue
            clock = self.names[f"{g.name}.clock"]
            lb, ub = bounds
            if ub is not None:
                uppers.append((clock, ub, self.sched.end(g.name) == rank_end, g.span, f"{g.name} times out"))
            if self.sched.end(g.name) == rank_end and lb:
                arrived.append(ha.Constraint(ha.LinExpr.var(clock) - lb, ">=", g.span))
        for timer in self.timers:
            if not (timer.source <= group.start and rank_end <= timer.target):
                continue
            clock = self.names[f"{timer.name}.clock"]
            if timer.hi is not None:
                uppers.append((clock, timer.hi, rank_end == timer.target, timer.span,
                               f"the timing constraint {_timing_text(timer.timing)} is missed"))
            if rank_end == timer.target and timer.lo:
                arrived.append(ha.Constraint(ha.LinExpr.var(clock) - timer.lo, ">=", timer.span))
        timeout: list[ha.Transition] = []
        for clock, ub, ends_here, span, what in uppers:
            invariant.append(ha.Constraint(ha.LinExpr.var(clock) - ub, "<=", span))
            at_ub = ha.Constraint(ha.LinExpr.var(clock) - ub, ">=", span)
            # the bound is inclusive: completing exactly at ub is not a timeout
            guards = [(at_ub, n) for c in arrived for n in c.negated() if not _disjoint_bounds(at_ub, n)] \
                if ends_here else [(at_ub,)]
            for guard in guards:
                timeout.append(ha.Transition(SAFING, tuple(guard), span=span))
                self.unjustified.append((here, tuple(guard), f"{here}: {what} {UNJUSTIFIED_SUFFIX}"))
        # holds: a leg whose motion is forced (speed >= lo > 0) has arrived and the group cannot end
        # yet (a lower duration bound, another leg): it rests at its target instead of time-locking
        variants: dict[frozenset[int], str] = {frozenset(): here}
        if len(forced) > 1 or (forced and len(arrived) > len(forced_arrival)):
            for k in range(1, len(forced) + 1):
                for subset in itertools.combinations(range(len(forced)), k):
                    rest = "" if k == len(forced) else "_" + "_".join(forced[i][0] for i in subset)
                    variants[frozenset(subset)] = self._hold_name(f"{here}_Hold{rest}")
        # Transition and elaboration logic: leaving the group.
        transitions: list[ha.Transition] = []
        initial = {n: d.initial for n, d in self.degrading.items()}

        def boundary(a):
            target, crossing = self._entering(config, a)
            if target == SAFING and a != initial and \
                    not self.sem.justified(self.sem.failure_reads(crossing), a, initial):
                return _UNJUSTIFIED
            return target

        for target, guards in self._partition_guards(boundary).items():
            if target is _UNJUSTIFIED:
                for guard in guards:
                    self.unjustified.append((here, tuple(arrived) + tuple(guard),
                                             f"{here}: the boundary safes while no fault its goals read has occurred"))
                target = SAFING
            target_name = name_of(target)
            resets = self._resets_into(target) if isinstance(target, Config) else ()
            span = _span_of_entry(self.net, target)
            for guard in guards:
                transitions.append(ha.Transition(target_name, tuple(arrived) + tuple(guard), None, resets, span=span))
        transitions += timeout
        # A region (where, a continuous during) left is a violation: Safing (the fault response).
        for g in running:
            if isinstance(g.constraint, ir.Region) and self.sem.response(g) == "safe":
                for c in self._region(g):
                    for n in c.negated():
                        transitions.append(ha.Transition(SAFING, (n,), span=g.span))
        # Failure logic: every degradation is offered; a violated running goal safes.
        failure: list[tuple[object, tuple, str, object]] = []
        for d, level, label in labels:
            def outcome(a, d=d, level=level):
                after = dict(a)
                after[d.var.name] = level
                broken = [g for g in running if self.sem.response(g) == "safe" and not self._goal_ok(g, after)]
                return SAFING if broken else None
            for target, guards in self._partition_guards(outcome).items():
                for guard in guards:
                    failure.append((target, tuple(guard), label, d.model.span))
        span = next((self.net.goals[b].span for b in self._branches(config.running)), None)

        def edges(me: str) -> list[ha.Transition]:
            return [ha.Transition(me if target is None else target, guard, label, span=sp)
                    for target, guard, label, sp in failure]

        out = []
        for subset, name in variants.items():
            own = transitions + edges(name)
            for i, (_, arr, _, _) in enumerate(forced):
                if i not in subset and subset | {i} in variants:
                    own.append(ha.Transition(variants[subset | {i}], tuple(arr), span=span))
            vrates = list(rates)
            for i in subset:
                _, _, moving, still = forced[i]
                vrates = [r for r in vrates if r not in moving] + list(still)
            out.append(ha.Location(name, tuple(invariant), tuple(vrates), tuple(own), span=span))
        if len(out) > 1:
            self.holds[config] = out[1:]
            mine = self.unjustified[first_unjustified:]
            for loc in out[1:]:
                if here in self.corridor_locations:
                    self.corridor_locations.add(loc.name)
                self.unjustified += [(loc.name, guard, why.replace(f"{here}:", f"{loc.name}:", 1))
                                     for _, guard, why in mine]
        return out[0]

    def position_live(self, lowered: Lowered) -> set[str]:
        """Locations of ``goals`` where a property reads the position of a corridor variable."""
        comps = {self.names[c] for v in self.csv if v.name in self.corridor_vars for c in v.components}
        live: set[str] = set()
        for disjunct in lowered.system.unsafe.disjuncts:
            if any(set(c.variables) & comps for c in disjunct.constraints):
                where = dict(disjunct.locations).get(GOALS)
                if where is None:
                    live |= {loc.name for loc in lowered.system.automaton(GOALS).locations}
                else:
                    live.add(where)
        return live

    def _position_read(self) -> frozenset[str]:
        """Vector controllable variables whose position a property reads (a region, a user unsafe set):
        their legs are lowered as corridors, so that every path the rover may take is checked.  Where
        nothing reads the position the centre line gives the same verdicts (the timing is the same)."""
        vectors = {v.name for v in self.csv if isinstance(v.domain, ir.VectorDomain)}
        read: set[str] = set()

        def linear(cond) -> None:
            match cond:
                case ir.Linear(constraint=k):
                    read.update(x.split(".")[0] for x in k.expr.variables)
                case ir.AllOf(items=items) | ir.AnyOf(items=items):
                    for i in items:
                        linear(i)
                case ir.Negation(item=item):
                    linear(item)

        for g in self.net.goals.values():
            if isinstance(g.constraint, ir.Region):
                read.update(x.split(".")[0] for k in g.constraint.constraints for x in k.expr.variables)
                read.add(g.var)
        for unsafe in self.net.verify.unsafe:
            linear(unsafe.when)
        closure = set()
        for name in read:
            closure |= self.sem.depends(name)
        return frozenset(closure & vectors)

    def _forced(self, var: ir.StateVar) -> bool:
        """Is the variable's motion forced while it drives a leg (its speed bounds exclude 0)?"""
        if isinstance(var.domain, ir.RealDomain):
            lo, hi = var.rate or (Fraction(0), Fraction(1))
            return lo > 0 or hi < 0
        lo, _ = var.speed or (Fraction(0), Fraction(1))
        return lo > 0

    def _hold_name(self, base: str) -> str:
        name, k = base, 2
        while name in self.taken:
            name, k = f"{base}{k}", k + 1
        self.taken.add(name)
        return name

    def _region(self, goal: ir.Goal) -> list[ha.Constraint]:
        out = []
        for k in goal.constraint.constraints:
            if k.op not in ("<=", "<", "="):
                raise LoweringError(Diagnostic("GN305", f"the region of {goal.name} uses '{gn_spelling(k.op)}'",
                                               k.span))
            out.append(ha.Constraint(self._lin(k.expr), k.op, k.span or goal.span))
        return out

    def _resets_into(self, target: Config) -> tuple[ha.Reset, ...]:
        rank = self.sched.groups[target.group].start
        out = []
        for g in self.timed:
            if g.name in target.running and self.sched.start(g.name) == rank:
                out.append(ha.Reset(self.names[f"{g.name}.clock"], ha.LinExpr.constant(0), g.span))
        for timer in self.timers:
            if timer.source == rank:
                out.append(ha.Reset(self.names[f"{timer.name}.clock"], ha.LinExpr.constant(0), timer.span))
        return tuple(out)

    def _goals_automaton(self, locations, names, initial_disjuncts, labels) -> ha.Automaton:
        still = tuple(ha.rate_equals(self.names[c], 0) for v in self.csv for c in v.components)
        final = []
        for name in (SUCCESS, SAFING):
            loops = tuple(ha.Transition(name, (), label) for _, _, label in labels)
            final.append(ha.Location(name, (), still, loops))
        locs = []
        for c in sorted(locations, key=lambda c: list(names).index(c)):
            locs.append(locations[c])
            locs += self.holds.get(c, [])
        locs += final
        first = initial_disjuncts[0][0] if initial_disjuncts else SAFING
        init_name = names[first] if isinstance(first, Config) else first
        position_cons = self._initial_position()
        return ha.Automaton(GOALS, tuple(label for _, _, label in labels), tuple(locs), init_name,
                            tuple(position_cons))

    def _initial_position(self) -> list[ha.Constraint]:
        cons = []
        for v in self.csv:
            for comp, value in zip(v.components, v.initial):
                cons.append(ha.Constraint(ha.LinExpr.var(self.names[comp]) - value, "=", v.span))
        return cons

    def _degrading_automaton(self, d: Degrading) -> ha.Automaton:
        locs = []
        span = d.model.span
        if d.clock is not None:
            model: ir.ThresholdDegradation = d.model  # type: ignore[assignment]
            clock = ha.LinExpr.var(d.clock)
            for k, level in enumerate(d.levels):
                if k < len(d.thresholds):
                    theta = d.thresholds[k]
                    loc = ha.Location(level, (ha.Constraint(clock - theta, "<=", span),),
                                      ha.rate_interval(d.clock, model.rate[0], model.rate[1], span),
                                      (ha.Transition(d.levels[k + 1], (ha.Constraint(clock - theta, ">=", span),),
                                                     d.labels[d.levels[k + 1]],
                                                     (self._set_level(d, d.levels[k + 1]),), span=span),), span=span)
                else:
                    inv = (ha.Constraint(clock - d.thresholds[k - 1], ">=", span),) if k else ()
                    loc = ha.Location(level, inv, (ha.rate_equals(d.clock, 0, span),), (), span=span)
                locs.append(loc)
            init = (ha.Constraint(clock - model.initial, "=", span),
                    ha.Constraint(ha.LinExpr.var(d.level_var) - d.rank(d.initial), "=", span))
        else:
            v = d.level_var
            for k, level in enumerate(d.levels):
                # The guard (true here) states the level the event leaves: it marks the
                # degradation as the event's source for the vacuity analysis.
                here = (ha.Constraint(ha.LinExpr.var(v) - d.rank(level), "=", span),)
                jumps = tuple(ha.Transition(lower, here, d.labels[lower], (self._set_level(d, lower),), span=span)
                              for lower in d.levels[k + 1:])
                locs.append(ha.Location(level, (), (), jumps, span=span))
            init = (ha.Constraint(ha.LinExpr.var(v) - d.rank(d.initial), "=", span),)
        return ha.Automaton(d.automaton, tuple(d.labels.values()), tuple(locs), d.initial, init, span=span)

    @staticmethod
    def _set_level(d: Degrading, level: str) -> ha.Reset:
        return ha.Reset(d.level_var, ha.LinExpr.constant(d.rank(level)), d.model.span)

    def _initial_region(self, initial_disjuncts, name_of) -> ha.Region:
        base_locs = tuple((d.automaton, d.initial) for d in self.degrading.values())
        base = self._initial_position()
        for d in self.degrading.values():
            if d.clock is not None:
                base.append(ha.Constraint(ha.LinExpr.var(d.clock) - d.model.initial, "="))
                for a, b in zip(d.thresholds, d.thresholds[1:]):
                    base.append(ha.Constraint(a - b, "<"))  # thresholds are ordered
            base.append(ha.Constraint(ha.LinExpr.var(d.level_var) - d.rank(d.initial), "="))
        for p in self.net.verify.params:
            if p.lo is not None:
                base.append(ha.Constraint(ha.LinExpr.var(self.names[p.name]) - p.lo, ">=", p.span))
            if p.hi is not None:
                base.append(ha.Constraint(ha.LinExpr.var(self.names[p.name]) - p.hi, "<=", p.span))
        for g in self.timed:
            if self.sched.start(g.name) == 0:
                base.append(ha.Constraint(ha.LinExpr.var(self.names[f"{g.name}.clock"]), "="))
        for timer in self.timers:
            if timer.source == 0:
                base.append(ha.Constraint(ha.LinExpr.var(self.names[f"{timer.name}.clock"]), "=", timer.span))
        disjuncts = []
        for target, guard in initial_disjuncts:
            disjuncts.append(ha.RegionDisjunct(((GOALS, name_of(target)),) + base_locs, tuple(base) + tuple(guard)))
        return ha.Region(tuple(disjuncts))

    def _unsafe_region(self, locations, names) -> tuple[ha.Region, list[str]]:
        out: dict[ha.RegionDisjunct, str] = {}
        assignments = self._assignments()
        for config in locations:
            here = names[config]
            for g in sorted(config.running, key=list(self.net.goals).index):
                goal = self.net.goals[g]
                if not isinstance(goal.constraint, ir.LevelSet):
                    continue
                bad = [a for a in assignments if not self._goal_ok(goal, a)]
                levels = self.net.states[goal.var].domain.levels
                need = "{" + ", ".join(l for l in levels if l in goal.constraint.allowed) + "}"
                who = goal.owner or goal.name
                for cube in self._cubes(bad):
                    for combo in itertools.product(*[sorted(levels, key=self.degrading[v].levels.index)
                                                     for v, levels in cube.items()]):
                        atoms = ((GOALS, here),) + tuple((self.degrading[v].automaton, level)
                                                         for v, level in zip(cube, combo))
                        state = ", ".join(f"{v} is {level}" for v, level in zip(cube, combo))
                        out.setdefault(ha.RegionDisjunct(atoms, (), span=goal.span),
                                       f"{here} runs while {state}, but {who} needs {goal.var} in {need}")
        if self.degrading:
            atoms = ((GOALS, SAFING),) + tuple((d.automaton, d.initial) for d in self.degrading.values())
            state = ", ".join(f"{d.var.name} is {d.initial}" for d in self.degrading.values())
            out.setdefault(ha.RegionDisjunct(atoms, (), span=None),
                           f"Safing while {state}: no fault justified safing")
        else:
            out.setdefault(ha.RegionDisjunct(((GOALS, SAFING),), (), span=None),
                           "Safing: the verify block models no fault, so no fault justified safing")
        all_names = dict(names)
        for config, holds in self.holds.items():
            for hold in holds:
                all_names[(config, hold.name)] = hold.name
        for key, here in all_names.items():  # regions (where, continuous during) left while their goal runs
            config = key[0] if isinstance(key, tuple) else key
            for g in sorted(config.running, key=list(self.net.goals).index):
                goal = self.net.goals[g]
                if not isinstance(goal.constraint, ir.Region):
                    continue
                for c in self._region(goal):
                    for n in c.negated():
                        out.setdefault(ha.RegionDisjunct(((GOALS, here),), (n,), span=goal.span),
                                       f"{here} runs while {goal.var} leaves the region of {goal.owner or goal.name}")
        for here, guard, why in self.unjustified:
            out.setdefault(ha.RegionDisjunct(((GOALS, here),), guard, span=None), why)
        for unsafe in self.net.verify.unsafe:
            for disjunct in self._user_unsafe(unsafe, locations, names):
                out.setdefault(disjunct, f"the unsafe set '{unsafe.name}' of the verify block")
        return ha.Region(tuple(out)), list(out.values())

    def _check_initial(self, initial: ha.Region) -> None:
        """An empty initial region makes every verdict vacuous: refuse it, with the reason."""
        from gnc.backends.reach.exact import feasible, rows_from

        for disjunct in initial.disjuncts:
            rows = rows_from((dict(c.expr.coeffs), c.rel, -c.expr.const) for c in disjunct.constraints)
            if not rows or feasible(rows).feasible:
                return
        params = [c for d in initial.disjuncts for c in d.constraints
                  if set(c.variables) <= {self.names[p.name] for p in self.net.verify.params}
                  or any(v in {d.clock for d in self.degrading.values()} for v in c.variables)]
        text = " & ".join(str(c) for c in dict.fromkeys(params)) or "the initial constraints"
        raise LoweringError(Diagnostic(
            "GN306", f"the initial region is empty ({text} cannot all hold): every verdict would be vacuous",
            self.net.verify.span, help="order the thresholds of each degradation model and give parameter ranges "
            "that admit them"))

    def _user_unsafe(self, unsafe: ir.UnsafeSet, locations, names) -> list[ha.RegionDisjunct]:
        all_locs = [names[c] for c in locations] + [SUCCESS, SAFING]
        running = {names[c]: c.running for c in locations}
        out = []
        for conj in _dnf(unsafe.when):
            locs = set(all_locs)
            assigns = self._assignments()
            cons: list[ha.Constraint] = []
            for atom, positive in conj:
                match atom:
                    case ir.GoalActive(goal=goal):
                        here = {n for n in all_locs if goal in running.get(n, ())}
                        locs &= here if positive else set(all_locs) - here
                    case ir.Safing():
                        locs &= {SAFING} if positive else set(all_locs) - {SAFING}
                    case ir.LevelIn():
                        assigns = [a for a in assigns if self._holds(atom, a) == positive]
                    case ir.Linear(constraint=k):
                        c = ha.Constraint(self._lin(k.expr), "=" if k.op == "!=" else k.op, atom.span)
                        if k.op == "!=":
                            positive = not positive
                        cons += [c] if positive else list(c.negated())[:1]
                        if not positive and len(c.negated()) > 1:
                            raise LoweringError(Diagnostic("GN302", "an unsafe set cannot negate an equality yet",
                                                           atom.span))
                    case ir.Always():
                        if not positive:
                            locs = set()
            for loc in sorted(locs, key=all_locs.index):
                for cube in self._cubes(assigns):
                    for combo in itertools.product(*[sorted(levels, key=self.degrading[v].levels.index)
                                                     for v, levels in cube.items()]):
                        atoms = ((GOALS, loc),) + tuple((self.degrading[v].automaton, lv)
                                                        for v, lv in zip(cube, combo))
                        out.append(ha.RegionDisjunct(atoms, tuple(cons), span=unsafe.span))
        return out


# The reason suffix of a derived region whose unsafe event is a jump to Safing no fault justifies
# (read by gnc.runtime.scenario, which flies that jump).
UNJUSTIFIED_SUFFIX = "(safing that no fault justifies)"
_UNJUSTIFIED = object()  # a boundary outcome: Safing that no fault the failure reads justifies


def _timing_text(t: ir.Timing) -> str:
    hi = "inf" if t.hi is None else str(t.hi)
    return f"{t.source} -> {t.target} in [{t.lo if t.lo is not None else 0}, {hi}]"


def _not_lowered(e: NotRepresentable) -> Diagnostic:
    return Diagnostic("GN302", "only level conditions can be lowered here (a tactic guard or entry condition on a "
                      f"continuous variable is not supported yet; this is {e.what})", e.span)


def _dnf(cond: ir.Condition, positive: bool = True) -> list[list[tuple[ir.Condition, bool]]]:
    """Disjunctive normal form over atoms (atom, polarity)."""
    match cond:
        case ir.AllOf(items=items) if positive:
            out = [[]]
            for item in items:
                out = [a + b for a in out for b in _dnf(item, True)]
            return out
        case ir.AnyOf(items=items) if positive:
            return [c for item in items for c in _dnf(item, True)]
        case ir.AllOf(items=items):
            return [c for item in items for c in _dnf(item, False)]
        case ir.AnyOf(items=items):
            out = [[]]
            for item in items:
                out = [a + b for a in out for b in _dnf(item, False)]
            return out
        case ir.Negation(item=item):
            return _dnf(item, not positive)
    return [[(cond, positive)]]


def _span_of_entry(network: ir.GoalNetwork, target) -> Span | None:
    if isinstance(target, Config):
        for g in target.running:
            goal = network.goals[g]
            if not goal.is_implicit:
                return goal.span
    return None


def _normalised(c: ha.Constraint) -> ha.Constraint:
    """Scale ``c`` so that its first coefficient is +-1 (``6x <= 36`` is ``x <= 6``)."""
    if not c.expr.coeffs:
        return c
    k = c.expr.coeffs[0][1]
    return ha.Constraint(c.expr * (1 / abs(k)) * (1 if k > 0 else -1), c.rel if k > 0 else CONVERSE[c.rel], c.span)


def _exact_sqrt(q: Fraction) -> Fraction | None:
    n, d = q.numerator, q.denominator
    rn, rd = isqrt(n), isqrt(d)
    if rn * rn == n and rd * rd == d:
        return Fraction(rn, rd)
    return None


def _disjoint_bounds(a: ha.Constraint, b: ha.Constraint) -> bool:
    """Are ``a`` and ``b`` bounds of one variable that no value meets (``t >= 10`` and ``t < 2``:
    a timeout at the upper bound negating a lower bound below it)?"""
    if len(a.expr.coeffs) != 1 or len(b.expr.coeffs) != 1 or a.expr.coeffs[0][0] != b.expr.coeffs[0][0]:
        return False
    lo: tuple[Fraction, bool] | None = None  # (bound, strict)
    hi: tuple[Fraction, bool] | None = None
    for c in (a, b):
        (_, k), = c.expr.coeffs
        value = -c.expr.const / k
        rel = c.rel if k > 0 else CONVERSE[c.rel]
        if rel in (">", ">=", "=") and (lo is None or value > lo[0] or (value == lo[0] and rel == ">")):
            lo = (value, rel == ">")
        if rel in ("<", "<=", "=") and (hi is None or value < hi[0] or (value == hi[0] and rel == "<")):
            hi = (value, rel == "<")
    if lo is None or hi is None:
        return False
    return lo[0] > hi[0] or (lo[0] == hi[0] and (lo[1] or hi[1]))


def _leg_name(goal: ir.Goal, start) -> str:
    """``the leg of G from (x, y)``: a goal drives one leg per configuration it can start from."""
    point = ", ".join(format_number(Fraction(c)) for c in start)
    return f"the leg of {goal.name} from ({point})"


def _sqrt_bounds(q: Fraction, denominator: int = 1000) -> tuple[Fraction, Fraction]:
    """Rationals ``lo <= sqrt(q) <= hi`` within ``1/denominator``."""
    scaled = q * denominator * denominator
    k = isqrt(int(scaled))
    lo = Fraction(k, denominator)
    hi = Fraction(k + 1, denominator)
    return lo, hi
