"""The goal semantics of gnc, written once: the lowering builds automata from it, the executive steps with it.

Everything that decides *what a goal network does* lives here, and only here:

* **which goals run** in a group under the tactic choices made so far (:meth:`Semantics.running`),
  and which of them are *branch goals* (running goals on controllable variables that are not
  ancestors of other running ones: the location's name, the leg that is driven);
* **which choice points open** at a time point (:meth:`Semantics.choice_points`): goals with
  several tactics that start there, whose own context is chosen; nested ones open once their
  parent has chosen (outermost first);
* **which tactic is viable** (:meth:`Semantics.viable`): its ``when`` guard holds, its goals'
  ``before`` conditions held (at the boundary, and in a flight also never failed while watched),
  and the goals it starts at the time point hold on entry; goals under a nested choice that is
  not made yet are judged when it is made;
* **what a boundary leads to** (:meth:`Semantics.cross`): the goals that end must hold, else
  Safing; after the last group Success; else the choice points elaborate (none viable: Safing),
  then the goals that start must hold, else Safing; else the next configuration;
* **what a violation leads to** (:meth:`Semantics.response`): ``safe`` (the default, the
  fault response: Safing) or ``ignore`` (``on fail ignore``: logged and reported, no fault
  response — the violation still counts in the derived unsafe set);
* **how a condition evaluates** (:meth:`Semantics.holds`) on levels (dependent variables
  through the mission's own rule, the first case whose condition holds), linear comparisons
  of positions, ``active(G)`` and ``safing``.  Where a quantity is not known (the lowering
  evaluates boundaries on levels only), :class:`NotRepresentable` is raised and the caller
  turns it into a diagnostic; nothing is silently taken as true or false.

:mod:`gnc.lowering.automata` enumerates level assignments of the degrading variables and asks
this module where each leads; :mod:`gnc.runtime.executive` asks it with the levels it
estimates.  Neither keeps a copy of these rules.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction

from gnc.diagnostics import Diagnostic
from gnc.ir import goalnet as ir
from gnc.analysis.report import StaticReport
from gnc.analysis.schedule import Choice, Schedule

SUCCESS = "Success"
SAFING = "Safing"
NEXT = "next"

__all__ = ["NEXT", "SAFING", "SUCCESS", "Crossing", "Env", "NotRepresentable", "Semantics", "elaboration_text"]


class NotRepresentable(Exception):
    """A condition reads something the caller cannot supply (the lowering: positions, ``active``)."""

    def __init__(self, what: str, node: object | None = None) -> None:
        super().__init__(what)
        self.what = what
        self.span = getattr(node, "span", None)


@dataclass(frozen=True)
class Env:
    """What a condition is evaluated on.

    ``base`` gives the level of the variables that are observed directly (the degrading
    variables of the model; the voted sensor healths of a flight); every other discrete
    variable is derived from it (rule, initial level, or its best level).  ``values`` maps
    continuous components (``position.x``) to numbers, ``running`` is the set of running goals,
    ``safing`` whether the fault response has started; ``None``: not known to the caller.
    """

    base: Mapping[str, str]
    values: Mapping[str, object] | None = None
    running: frozenset[str] | None = None
    safing: bool | None = None
    memo: dict[str, str] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Decision:
    """One choice point elaborated at a boundary: the tactic picked (``None``: none viable) and why others were not."""

    goal: str
    picked: int | None
    rejected: tuple[tuple[int, str], ...]


@dataclass(frozen=True)
class Crossing:
    """Where a boundary leads.

    ``outcome`` is :data:`NEXT`, :data:`SUCCESS` or :data:`SAFING`; ``stage`` says where a
    Safing came from (``end``: an ending goal does not hold; ``choice``: no tactic of ``goal``
    is viable; ``start``: a starting goal does not hold).
    """

    outcome: str
    rank: int
    ending: tuple[str, ...] = ()
    stage: str | None = None
    goal: str | None = None
    decisions: tuple[Decision, ...] = ()
    group: int = -1
    running: frozenset[str] = frozenset()
    starting: tuple[str, ...] = ()
    decided: frozenset[Choice] = frozenset()  # the live choices (their goals end after the boundary)


@dataclass(frozen=True)
class Timer:
    """A timing constraint ``target - source in [lo, hi]`` between two time points (ranks)."""

    name: str
    source: int
    target: int
    lo: Fraction
    hi: Fraction | None
    timing: ir.Timing
    span: object = None


def elaboration_text(elab: ir.Elaboration) -> str:
    match elab:
        case ir.Ref(goal=goal):
            return goal
        case ir.Seq(items=items):
            return " then ".join(elaboration_text(i) for i in items)
        case ir.Par(items=items):
            return "(" + " with ".join(elaboration_text(i) for i in items) + ")"
    raise TypeError(f"not an elaboration: {elab!r}")


class Semantics:
    """The goal semantics of one prepared network."""

    def __init__(self, report: StaticReport) -> None:
        self.report = report
        self.net: ir.GoalNetwork = report.network
        self.sched: Schedule = report.schedule
        self.parents = self.net.parents()
        self.order = {name: i for i, name in enumerate(self.net.goals)}
        self.csv = frozenset(n for n, v in self.net.states.items() if v.category == "controllable")
        self.discrete = tuple(n for n, v in self.net.states.items() if v.is_discrete)
        self._ends: dict[tuple, int] = {}  # end_of, per configuration (the flight asks every step)

    # ------------------------------------------------------------------ which goals run
    def _chosen(self, decided: Iterable[Choice]) -> dict[str, int]:
        return {c.goal: c.tactic for c in decided}

    def compatible(self, name: str, decided: Iterable[Choice], strict: bool = False) -> bool:
        """No choice in ``decided`` excludes goal ``name`` (``strict``: every choice it needs is made)."""
        chosen = self._chosen(decided)
        if strict:
            return all(chosen.get(c.goal) == c.tactic for c in self.sched.contexts[name])
        return all(chosen.get(c.goal, c.tactic) == c.tactic for c in self.sched.contexts[name])

    def running(self, group: int, decided: Iterable[Choice]) -> frozenset[str]:
        """The goals of group ``group`` whose tactic context is chosen."""
        chosen = self._chosen(decided)
        return frozenset(name for name in self.sched.groups[group].goals
                         if all(chosen.get(c.goal) == c.tactic for c in self.sched.contexts[name]))

    def end_of(self, group: int, running: Iterable[str], decided: Iterable[Choice]) -> int:
        """The time point (class index) where a configuration of group ``group`` ends: the group's end,
        or a later one when nothing happens there for it.  The time points inside an alternative
        tactic of a goal already elaborated are no boundary of this configuration (no running goal
        ends there, no goal of its tactics starts there): it spans them, as one location of the model
        and one stretch of the flight (``examples/alternatives.gn``)."""
        key = (group, frozenset(running), frozenset(decided))
        rank = self._ends.get(key)
        if rank is None:
            running, decided = key[1], key[2]
            last = len(self.sched.classes) - 1
            rank = self.sched.groups[group].end
            while rank < last and not any(self.sched.end(g) == rank for g in running) \
                    and not any(self.sched.start(g) == rank and self.compatible(g, decided) for g in self.net.goals):
                rank += 1
            self._ends[key] = rank
        return rank

    def sorted(self, names: Iterable[str]) -> list[str]:
        return sorted(names, key=self.order.__getitem__)

    def choice_points(self, rank: int, decided: Iterable[Choice]) -> list[ir.Goal]:
        """Goals with several tactics that start at ``rank``, not yet chosen, whose context is chosen."""
        chosen = self._chosen(decided)
        return [g for g in self.net.goals.values()
                if len(g.tactics) > 1 and self.sched.start(g.name) == rank and g.name not in chosen
                and all(chosen.get(c.goal) == c.tactic for c in self.sched.contexts[g.name])]

    def branches(self, running: Iterable[str]) -> tuple[str, ...]:
        """Running declared goals on controllable variables that are not ancestors of other running ones
        (a goal's implicit ``during``/``before`` goals do not make it an ancestor: it still drives)."""
        on_csv = [g for g in running if self.net.goals[g].var in self.csv and not self.net.goals[g].is_implicit]
        ancestors: set[str] = set()
        for g in on_csv:
            node = g
            while node in self.parents:
                node = self.parents[node]
                ancestors.add(node)
        return tuple(self.sorted(g for g in on_csv if g not in ancestors))

    def live(self, decided: Iterable[Choice], rank: int) -> frozenset[Choice]:
        """The choices still in force after the boundary ``rank`` (their goal ends later)."""
        return frozenset(c for c in decided if self.sched.end(c.goal) > rank)

    def timed(self, goal: ir.Goal) -> tuple[Fraction, Fraction | None] | None:
        """A goal's own duration bounds (implicit goals have their owner's interval, not a clock)."""
        return goal.duration if goal.duration is not None and not goal.is_implicit else None

    @staticmethod
    def response(goal: ir.Goal) -> str:
        """What a violation of ``goal`` leads to: ``safe`` (Safing) or ``ignore``."""
        return goal.on_fail

    # ------------------------------------------------------------------ conditions
    def level(self, name: str, env: Env) -> str:
        """The level of discrete variable ``name`` under ``env``."""
        memo = env.memo
        if name in memo:
            return memo[name]
        if name in env.base:
            return env.base[name]
        var = self.net.states[name]
        if isinstance(var.rule, tuple):
            value = var.domain.levels[0]
            memo[name] = value  # a cyclic rule (rejected by GN146) would read the lowest level
            for case in var.rule:  # the last case is 'otherwise' (the grammar requires it)
                if case.when is None or self.holds(case.when, env):
                    value = case.level
                    break
        elif isinstance(var.initial, str):
            value = var.initial
        else:
            value = var.domain.levels[-1]  # no model and no initial value: its best level
        memo[name] = value
        return value

    def levels(self, env: Env) -> dict[str, str]:
        """The level of every discrete variable under ``env``."""
        return {n: self.level(n, env) for n in self.discrete}

    def holds(self, cond: ir.Condition, env: Env) -> bool:
        match cond:
            case ir.LevelIn(var=var, allowed=allowed):
                return self.level(var, env) in allowed
            case ir.AllOf(items=items):
                return all(self.holds(i, env) for i in items)
            case ir.AnyOf(items=items):
                return any(self.holds(i, env) for i in items)
            case ir.Negation(item=item):
                return not self.holds(item, env)
            case ir.Always():
                return True
            case ir.Linear(constraint=c):
                if env.values is None:
                    raise NotRepresentable("a condition on a continuous variable", cond)
                return c.holds(env.values)
            case ir.GoalActive(goal=goal):
                if env.running is None:
                    raise NotRepresentable("an active(...) condition", cond)
                return goal in env.running
            case ir.Safing():
                if env.safing is None:
                    raise NotRepresentable("a safing condition", cond)
                return env.safing
        raise TypeError(f"not a condition: {cond!r}")

    def goal_holds(self, goal: ir.Goal, env: Env) -> bool:
        """Does ``goal``'s constraint hold as a fault condition?

        A level set on the levels; a region (``where``, a continuous ``during``) on ``env.values``
        when the caller knows them (the executive: the estimate).  The lowering passes no values:
        it represents regions in the flows' unsafe set and failure edges, not at the discrete
        boundary.  Targets (``at``) and ``on route`` are the controllers' job, not fault conditions.
        """
        if isinstance(goal.constraint, ir.LevelSet):
            return self.level(goal.var, env) in goal.constraint.allowed
        if isinstance(goal.constraint, ir.Region) and env.values is not None:
            return all(c.holds(env.values) for c in goal.constraint.constraints)
        return True

    # ------------------------------------------------------------------ what a failure reads
    def depends(self, name: str) -> frozenset[str]:
        """``name`` and every variable its rule reads, transitively."""
        out: set[str] = set()
        stack = [name]
        while stack:
            v = stack.pop()
            if v in out or v not in self.net.states:
                continue
            out.add(v)
            rule = self.net.states[v].rule
            if isinstance(rule, tuple):
                for case in rule:
                    if case.when is not None:
                        stack.extend(ir.condition_vars(case.when))
            elif rule is not None:
                stack.extend(x.split(".")[0] for x in rule.variables)
        return frozenset(out)

    def covered(self) -> frozenset[str]:
        """The level variables whose changes the lowered model covers.

        A variable with a degradation model; and a variable that a degrading dependent variable's
        rule reads (``system_health`` degrading stands for its sensors' healths) as long as nothing
        else reads it: a goal, a tactic guard, another rule or an unsafe set that reads it directly
        sees its initial level in the model (it has no automaton of its own), so a change of it is
        outside the model's assumptions.
        """
        degrading = {d.var for d in self.net.verify.degradations}
        return frozenset(degrading | (self._proxied() - self._read_directly()))

    def stands_in(self) -> frozenset[str]:
        """Variables that a degrading dependent variable stands for but a condition reads directly
        (the model keeps them at their initial level there: the lowering notes it)."""
        return frozenset(self._proxied() & self._read_directly())

    def _proxied(self) -> set[str]:
        degrading = {d.var for d in self.net.verify.degradations}
        return set().union(*(self.depends(v) for v in degrading)) - degrading

    def _read_directly(self) -> set[str]:
        """Variables read by a goal, a tactic guard, a non-degrading rule or an unsafe set."""
        degrading = {d.var for d in self.net.verify.degradations}
        direct: set[str] = set()
        for goal in self.net.goals.values():
            if isinstance(goal.constraint, ir.LevelSet):
                direct.add(goal.var)
            for tactic in goal.tactics:
                if tactic.guard is not None:
                    direct |= ir.condition_vars(tactic.guard)
        for var in self.net.states.values():
            if var.name not in degrading and isinstance(var.rule, tuple):
                direct |= {n for case in var.rule if case.when is not None for n in ir.condition_vars(case.when)}
        for unsafe in self.net.verify.unsafe:
            direct |= ir.condition_vars(unsafe.when)
        return direct

    def reads(self, goal: ir.Goal) -> frozenset[str]:
        """The state variables ``goal``'s constraint reads (through rules)."""
        if isinstance(goal.constraint, ir.Region):
            names = {c.split(".")[0] for k in goal.constraint.constraints for c in k.expr.variables}
            return frozenset().union(*(self.depends(n) for n in names if n in self.net.states)) | {goal.var}
        return self.depends(goal.var)

    def failure_reads(self, crossing: "Crossing") -> frozenset[str]:
        """What the failure of a boundary reads: the violated goal's constraint, or for a choice point
        with no viable tactic its tactics' guards and the goals they check."""
        if crossing.stage in ("end", "start"):
            return self.reads(self.net.goals[crossing.goal])
        if crossing.stage == "choice":
            goal = self.net.goals[crossing.goal]
            out: set[str] = set()
            for tactic in goal.tactics:
                if tactic.guard is not None:
                    for v in ir.condition_vars(tactic.guard):
                        out |= self.depends(v)
                for name in self.net.subtree(ir.elaboration_goals(tactic.body)):
                    out |= self.reads(self.net.goals[name])
            return frozenset(out)
        return frozenset()

    @staticmethod
    def justified(reads: Iterable[str], base: Mapping[str, str], initial: Mapping[str, str]) -> bool:
        """Is a failure that reads ``reads`` justified by a fault: one of them has left its initial level?"""
        return any(v in base and base[v] != initial.get(v) for v in reads)

    # ------------------------------------------------------------------ timing constraints
    def timers(self) -> list["Timer"]:
        """The ``timing`` constraints of the temporal network as timers between two time points."""
        out = []
        for k, t in enumerate(self.net.timings):
            out.append(Timer(f"timing{k + 1}", self.sched.rank[t.source], self.sched.rank[t.target],
                             t.lo if t.lo is not None else Fraction(0), t.hi, t, t.span))
        return out

    def refusals(self) -> list[Diagnostic]:
        """Constructs neither the model nor the executive represents faithfully (diagnostics, never dropped)."""
        out: list[Diagnostic] = []
        for timer in self.timers():
            t = timer.timing
            ctx = [g for g in (t.source.goal, t.target.goal) if self.sched.contexts.get(g)]
            if ctx:
                out.append(Diagnostic("GN305", f"a timing constraint on a goal inside a tactic ({ctx[0]}) is not "
                                      "lowered yet", t.span))
        seen: set[tuple[str, str]] = set()
        for group in self.sched.groups:
            targets = [self.net.goals[g] for g in group.goals if isinstance(self.net.goals[g].constraint, ir.AtPoint)]
            for a in targets:
                for b in targets:
                    if a.name < b.name and a.var == b.var and a.constraint.point != b.constraint.point \
                            and self.sched.compatible(a.name, b.name) and (a.name, b.name) not in seen:
                        seen.add((a.name, b.name))
                        out.append(Diagnostic(
                            "GN305", f"{a.name} and {b.name} drive {a.var} to different points at the same time; "
                            "concurrent targets must be the same point (the model and the executive drive to one "
                            "point)", b.span))
        return out

    def why(self, goal: ir.Goal, env: Env) -> str:
        if isinstance(goal.constraint, ir.LevelSet):
            levels = self.net.states[goal.var].domain.levels
            need = ", ".join(lv for lv in levels if lv in goal.constraint.allowed)
            return f"{goal.var} is {self.level(goal.var, env)}, {goal.owner or goal.name} needs {{{need}}}"
        return f"{goal.var} left the region of {goal.name}"

    # ------------------------------------------------------------------ boundaries
    def viable(self, goal: ir.Goal, tactic: ir.Tactic, rank: int, trial: frozenset[Choice], env: Env,
               failed_before: Iterable[str] = ()) -> str | None:
        """``None`` when ``tactic`` of ``goal`` is viable at ``rank`` (with ``trial`` decided), else why not."""
        if tactic.guard is not None and not self.holds(tactic.guard, env):
            return "its guard is false"
        failed = set(failed_before)
        for name in self.net.subtree(ir.elaboration_goals(tactic.body)):
            g = self.net.goals[name]
            if not self.compatible(name, trial, strict=True):
                continue  # under a nested choice not made yet: judged when it is made
            if g.origin == "before" and name in failed:
                return f"its preceding goal {name} failed"
            checks_now = (g.origin == "before" and self.sched.end(name) == rank) or self.sched.start(name) == rank
            if checks_now and not self.goal_holds(g, env):
                return f"{name} does not hold ({self.why(g, env)})"
        return None

    def cross(self, group: int, running: Iterable[str], decided: Iterable[Choice], env: Env,
              failed_before: Iterable[str] = ()) -> Crossing:
        """Cross the end of group ``group`` (``-1``: the initial elaboration) under ``env``."""
        rank = self.end_of(group, running, decided) if group >= 0 else 0
        ending = tuple(g for g in self.sorted(running) if self.sched.end(g) == rank)
        for g in ending:
            goal = self.net.goals[g]
            if self.response(goal) == "safe" and not self.goal_holds(goal, env):
                return Crossing(SAFING, rank, ending, "end", g)
        if rank >= len(self.sched.groups):  # group k spans classes k .. k + 1: the last class ends the mission
            return Crossing(SUCCESS, rank, ending)
        chosen = set(decided)
        decisions: list[Decision] = []
        frontier = self.choice_points(rank, chosen)
        while frontier:  # nested choice points elaborate together, outermost first
            for goal in frontier:
                rejected = []
                pick = None
                for tactic in goal.tactics:
                    trial = frozenset(chosen | {Choice(goal.name, tactic.index)})
                    why = self.viable(goal, tactic, rank, trial, env, failed_before)
                    if why is None:
                        pick = tactic.index
                        break
                    rejected.append((tactic.index, why))
                decisions.append(Decision(goal.name, pick, tuple(rejected)))
                if pick is None:
                    return Crossing(SAFING, rank, ending, "choice", goal.name, tuple(decisions))
                chosen.add(Choice(goal.name, pick))
            frontier = self.choice_points(rank, chosen)
        nxt = self.running(rank, chosen)  # group k starts at class k
        starting = tuple(g for g in self.sorted(nxt) if self.sched.start(g) == rank)
        for g in starting:
            goal = self.net.goals[g]
            if self.response(goal) == "safe" and not self.goal_holds(goal, env):
                return Crossing(SAFING, rank, ending, "start", g, tuple(decisions), rank, nxt, starting)
        return Crossing(NEXT, rank, ending, None, None, tuple(decisions), rank, nxt, starting,
                        self.live(chosen, rank))

    def position_after(self, position: Mapping[str, tuple], ending: Iterable[str]) -> dict[str, tuple]:
        """Where the controllable variables are planned to be after ``ending`` goals completed."""
        out = dict(position)
        for name in ending:
            g = self.net.goals[name]
            if isinstance(g.constraint, ir.AtPoint) and g.var in out:
                out[g.var] = g.constraint.point
        return out

    def legs(self, pose: str, start: tuple[float, float]
             ) -> dict[tuple[str, tuple[float, float]], tuple[tuple[float, float], tuple[float, float], object]]:
        """Every leg an achieve-at branch goal on ``pose`` may drive, over all tactic choices:
        ``(goal, from) -> (from, to, corridor)``, ``corridor`` the goal's ``within`` (or ``None``).
        The flight drives these (``runtime.executive.prepare``) and ``gnc check`` judges their
        timing before any flight (``runtime.envelope.leg_envelope_warnings``)."""
        net, sched = self.net, self.sched
        out: dict[tuple[str, tuple[float, float]], tuple] = {}
        if not sched.groups:
            return out

        def expand(rank: int, decided: frozenset[Choice]):
            frontier = self.choice_points(rank, decided)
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
            running = self.running(gi, decided)
            rank = self.end_of(gi, running, decided)
            nxt = where
            for name in self.branches(running):
                g = net.goals[name]
                if g.var == pose and isinstance(g.constraint, ir.AtPoint):
                    target = (float(g.constraint.point[0]), float(g.constraint.point[1]))
                    out.setdefault((name, where), (where, target, g.constraint.corridor))
                    if sched.end(name) == rank:
                        nxt = target
            if rank < len(sched.groups):  # the group starting there: group k starts at class k
                for d in expand(rank, decided):
                    stack.append((rank, self.live(d, rank), nxt))
        return out
