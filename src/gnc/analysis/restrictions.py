"""The restrictions that make a goal network verifiable (the paper's Section IV).

* **Splitability** — an achieve goal on a controllable state variable ends on completion and
  is *unsplitable*: no tactic whose goals constrain a controllable variable may introduce a
  time point that can occur strictly inside its interval (the time points of an alternative
  tactic never occur while it runs).
* **Mergeability** — goals on one state variable that can be active together (same group,
  compatible tactic choices) must have a non-empty merged constraint: level sets intersect;
  continuous constraints (regions, targets with their tolerances) have a common point, an
  SOCP solved with cvxpy and confirmed exactly on a rational point (or refuted with margin).

:func:`check_restrictions` checks both; :func:`gnc.pipeline.analyse` runs it after the schedule.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction

from gnc.analysis.schedule import Schedule
from gnc.diagnostics import Diagnostic, Note
from gnc.ir import goalnet as ir
from gnc.ir.linear import gn_spelling

MAX_SCENARIOS = 4096  # combinations of tactic choices examined per group and variable


def check_restrictions(network: ir.GoalNetwork, schedule: Schedule) -> list[Diagnostic]:
    """The diagnostics of both restrictions (the network already scheduled without error)."""
    return check_splitability(network, schedule) + check_mergeability(network, schedule)


# ---- splitability ------------------------------------------------------------------------


def check_splitability(network: ir.GoalNetwork, schedule: Schedule) -> list[Diagnostic]:
    csv = {n for n, v in network.states.items() if v.category == "controllable"}
    unsplitable = [g for g in network.goals.values()
                   if g.kind == "achieve" and g.var in csv and schedule.start(g.name) < schedule.end(g.name)]
    if not unsplitable:
        return []
    # For every class index, the unsplitable goals strictly containing it, narrowest first.
    inside: dict[int, list[ir.Goal]] = {}
    for goal in sorted(unsplitable, key=lambda g: schedule.end(g.name) - schedule.start(g.name)):
        for r in range(schedule.start(goal.name) + 1, schedule.end(goal.name)):
            inside.setdefault(r, []).append(goal)
    out: list[Diagnostic] = []
    reported: set[tuple[str, int]] = set()
    for owner in network.goals.values():
        for tactic in owner.tactics:
            # The tactic introduces the time points of its own sequence/parallel structure (its
            # direct goals); points deeper down are introduced by those goals' own tactics.
            direct = ir.elaboration_goals(tactic.body)
            if not any(network.goals[g].var in csv for g in network.subtree(direct)):
                continue
            for g in direct:
                for point in (ir.TimePoint("start", g), ir.TimePoint("end", g)):
                    r = schedule.rank[point]
                    # a goal of an alternative tactic never runs when this point occurs
                    victim = next((v for v in inside.get(r, ()) if schedule.compatible(v.name, g)), None)
                    if victim is None or (victim.name, r) in reported:
                        continue
                    reported.add((victim.name, r))
                    which = "its elaboration" if not tactic.explicit else f"tactic {tactic.index} of '{owner.name}'"
                    out.append(Diagnostic(
                        "GN210",
                        f"{which} introduces time point {point} strictly inside the unsplitable goal "
                        f"'{victim.name}'",
                        tactic.span,
                        label=f"{point} falls between start({victim.name}) and end({victim.name})",
                        notes=(Note(f"'{victim.name}' achieves a controllable variable ('{victim.var}'): it ends on "
                                    "completion, so it cannot be split", victim.span),),
                        help=f"make '{victim.name}' a maintain goal, or move the sequence out of its interval",
                    ))
    return out


# ---- mergeability ------------------------------------------------------------------------


def check_mergeability(network: ir.GoalNetwork, schedule: Schedule) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    seen: set[frozenset[str]] = set()
    windows = [(g.index, g.goals) for g in schedule.groups]
    windows += [(None, tuple(goals)) for goals in schedule.instants.values()]
    for index, goals in windows:
        by_var: dict[str, list[str]] = {}
        for name in goals:
            by_var.setdefault(network.goals[name].var, []).append(name)
        for var_name, names in by_var.items():
            var = network.states[var_name]
            constrained = [n for n in names if _is_constraining(network.goals[n].constraint)]
            if len(constrained) < 2:
                continue
            for combo in _scenarios(schedule, constrained):
                key = frozenset(combo)
                if len(combo) < 2 or key in seen:
                    continue
                seen.add(key)
                diag = _merge(network, var, [network.goals[n] for n in combo], index)
                if diag is not None:
                    out.append(diag)
    return out


def _is_constraining(c: ir.GoalConstraint) -> bool:
    return not isinstance(c, (ir.Unconstrained, ir.OnRoute))


def _scenarios(schedule: Schedule, names: list[str]):
    """Maximal sets of goals that one choice of tactics activates together."""
    points = sorted({c.goal for n in names for c in schedule.contexts[n]})
    if not points:
        yield names
        return
    tactic_counts = [len(schedule.network.goals[p].tactics) for p in points]
    combos = itertools.product(*[range(1, k + 1) for k in tactic_counts])
    for count, choice in enumerate(combos):
        if count >= MAX_SCENARIOS:
            return
        chosen = dict(zip(points, choice))
        yield [n for n in names if all(chosen[c.goal] == c.tactic for c in schedule.contexts[n])]


def _merge(network: ir.GoalNetwork, var: ir.StateVar, goals: list[ir.Goal], group) -> Diagnostic | None:
    where = f"group {group}" if group is not None else "an instant"
    if isinstance(var.domain, ir.LevelType):
        allowed = set(var.domain.levels)
        for g in goals:
            allowed &= set(g.constraint.allowed)
        if allowed:
            return None
        a, b = _conflicting_pair(goals, lambda x, y: bool(set(x.constraint.allowed) & set(y.constraint.allowed)))
        return Diagnostic(
            "GN220",
            f"goals {_names(goals)} on '{var.name}' are active together ({where}) but their constraints "
            "cannot hold at once",
            a.span,
            label=f"'{_display(a)}' allows {_levels(var, a.constraint.allowed)}",
            notes=(Note(f"'{_display(b)}' allows {_levels(var, b.constraint.allowed)}", b.span),),
            help="mergeable goals need a common level; change a constraint or separate the goals in time",
        )
    try:
        verdict = continuous_merge(var, [g.constraint for g in goals])
    except MergeUndecided as exc:
        return Diagnostic(
            "GN222", f"cannot decide whether goals {_names(goals)} on '{var.name}' ({where}) have a common value: "
            f"{exc}", goals[0].span,
            help="the numbers are beyond what the solver handles (a site at 1e30?); use a smaller scale")
    if verdict.feasible:
        return None
    return Diagnostic(
        "GN221",
        f"goals {_names(goals)} on '{var.name}' are active together ({where}) but no value of "
        f"'{var.name}' satisfies them all",
        goals[0].span,
        notes=tuple(Note(f"'{_display(g)}' requires {_describe(g.constraint)}", g.span) for g in goals[1:])
        + (Note(f"the constraints miss each other by at least {float(verdict.margin):.6g}"),),
        help="mergeable goals need a common region; change a constraint or separate the goals in time",
    )


def _conflicting_pair(goals, compatible):
    for a, b in itertools.combinations(goals, 2):
        if not compatible(a, b):
            return a, b
    return goals[0], goals[-1]


def _display(goal: ir.Goal) -> str:
    return goal.name if not goal.is_implicit else f"{goal.origin} condition of {goal.owner}"


def _names(goals) -> str:
    return ", ".join(f"'{_display(g)}'" for g in goals)


def _levels(var: ir.StateVar, allowed) -> str:
    ordered = [l for l in var.domain.levels if l in allowed]
    return "{" + ", ".join(ordered) + "}" if ordered else "no level"


def _describe(c: ir.GoalConstraint) -> str:
    match c:
        case ir.AtPoint(point=point, tolerance=tol):
            return f"reaching ({', '.join(str(x) for x in point)}) within {tol}"
        case ir.Region(constraints=cons):
            return " and ".join(_lincon_text(k) for k in cons) or "nothing"
    return type(c).__name__


def _lincon_text(con: ir.LinCon) -> str:
    terms = " + ".join(f"{c}*{v}" for v, c in con.expr.coeffs) or "0"
    return f"{terms} + {con.expr.const} {gn_spelling(con.op)} 0"


class MergeUndecided(Exception):
    """The solver failed on the merge problem (numbers out of its range): a diagnostic, not a crash."""


@dataclass(frozen=True)
class MergeVerdict:
    feasible: bool
    witness: tuple[Fraction, ...] | None = None  # an exact common point when feasible
    margin: Fraction = Fraction(0)  # how far apart when infeasible (>= solver tolerance)


def continuous_merge(var: ir.StateVar, constraints: list[ir.GoalConstraint]) -> MergeVerdict:
    """Is there a value of ``var`` meeting every constraint?  Exact on the answer it gives.

    Regions are half-planes ``a.p + b <= 0`` (or ``< 0``, ``== 0``); a target is a disc
    ``||p - c|| <= tol``.  cvxpy solves ``min t`` subject to every constraint relaxed by ``t``;
    a rational rounding of the optimiser is then checked exactly.  A claim of conflict needs
    the optimum ``t*`` clearly positive; near-touching cases are decided on the exact point.
    """
    comps = var.components
    halfplanes: list[ir.LinCon] = []
    discs: list[tuple[tuple[Fraction, ...], Fraction]] = []
    for c in constraints:
        match c:
            case ir.Region(constraints=cons):
                halfplanes += [k for k in cons if not (set(k.expr.variables) - set(comps))]
            case ir.AtPoint(point=point, tolerance=tol):
                discs.append((point, tol))
    candidate = _exact_candidate(comps, halfplanes, discs)
    if candidate is not None:
        return MergeVerdict(True, candidate)
    import cvxpy as cp
    import numpy as np

    try:
        p = cp.Variable(len(comps))
        t = cp.Variable()
        cons = []
        for h in halfplanes:
            a = np.array([float(h.expr.as_dict().get(c, 0)) for c in comps])
            cons.append(a @ p + float(h.expr.const) <= t)
            if h.op == "=":
                cons.append(-(a @ p + float(h.expr.const)) <= t)
        for point, tol in discs:
            cons.append(cp.norm(p - np.array([float(x) for x in point])) <= float(tol) + t)
        problem = cp.Problem(cp.Minimize(t), cons + [t >= -1])
        problem.solve()
        if p.value is not None and not np.all(np.isfinite(p.value)):
            raise OverflowError("the solver's point is not finite")
        if p.value is not None:
            guess = tuple(Fraction(float(x)).limit_denominator(10**9) for x in p.value)
            if _holds_exactly(comps, guess, halfplanes, discs):
                return MergeVerdict(True, guess)
        value = Fraction(float(problem.value)).limit_denominator(10**9) if problem.value is not None \
            and np.isfinite(problem.value) else Fraction(0)
    except (cp.error.SolverError, OverflowError, ValueError, ArithmeticError) as exc:
        raise MergeUndecided(f"the solver failed ({type(exc).__name__}: {exc})") from None
    if value > Fraction(1, 10**6):
        return MergeVerdict(False, None, value)
    # Touching within solver precision: accept, but only on an exact point.
    if p.value is not None:
        for denominator in (10**3, 10**6, 10**12):
            guess = tuple(Fraction(float(x)).limit_denominator(denominator) for x in p.value)
            if _holds_exactly(comps, guess, halfplanes, discs):
                return MergeVerdict(True, guess)
    if any(abs(x) > 10**12 for point, _ in discs for x in point) or \
            any(abs(h.expr.const) > 10**12 for h in halfplanes):
        raise MergeUndecided("the constraints touch within the solver's precision at a scale where it has none")
    return MergeVerdict(False, None, max(value, Fraction(0)))


def _exact_candidate(comps, halfplanes, discs):
    """Cheap exact tries before any solver: the targets themselves, then the origin."""
    for point, _ in discs:
        if _holds_exactly(comps, point, halfplanes, discs):
            return point
    if not discs:
        zero = tuple(Fraction(0) for _ in comps)
        if _holds_exactly(comps, zero, halfplanes, discs):
            return zero
    return None


def _holds_exactly(comps, point, halfplanes, discs) -> bool:
    values = dict(zip(comps, point))
    if not all(h.holds(values) for h in halfplanes):
        return False
    return all(sum((x - c) ** 2 for x, c in zip(point, centre)) <= tol * tol for centre, tol in discs)
