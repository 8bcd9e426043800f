"""Run what you verify: a flown run is a path of the lowered automata, and the simulator is an oracle.

:func:`model_path` maps the configurations a run entered (``RunResult.visits``) to the locations of
``lower(report).system.automaton("goals")`` and checks that every step between two of them is a
transition of the model whose guard holds at the state the run had when it jumped:

* levels: the ranks the executive saw (the trace's ``level_<var>`` columns), before the jump for a
  degradation label (whose label must name the level reached), at the jump for the others;
* clocks: the time since each timed goal started (the log's ``start`` events) and since each timing
  constraint's source time point was crossed;
* positions: in a location whose legs are corridors (the model's arrival is a tolerance square) the
  estimate itself; on a centre-line leg the estimate projected on the leg, and at the target when it is
  within the goal's tolerance (the centre-line model idealises arrival within tolerance as arrival);
* a hold location of the model (resting at a reached target until a lower bound) is a stutter of the
  executive's configuration, and a Safing on a region violated at a goal's start is the boundary into
  that goal's location followed, in zero time, by its region's failure edge.

:func:`oracle_states` lists the states of a run (every jump, and the end) that lie in the model's unsafe
set (derived or the user's); when the run's faults are ones the model admits, ``gnc check`` must not say
*safe* for that mission.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from gnc.ir import goalnet as ir
from gnc.lowering.automata import GOALS, SAFING, SUCCESS

SLACK = Fraction(1, 10**6)


def _holds(c, vals) -> bool:
    v = c.expr.evaluate(vals)
    return {"<": v < SLACK, "<=": v <= SLACK, "=": abs(v) <= SLACK, ">=": v >= -SLACK, ">": v > -SLACK}[c.rel]


def _guard_holds(guard, vals) -> bool:
    return all(_holds(c, vals) for c in guard)


class Run:
    """What a run's state was at any time, as the model's variables."""

    def __init__(self, report, lowered, result):
        self.report, self.lowered, self.result = report, lowered, result
        self.net = report.network
        self.sched = report.schedule
        self.cols = result.trace.columns
        self.starts: dict[str, list[float]] = {}
        for e in result.events:
            if e.kind == "start" and e.goal is not None:
                self.starts.setdefault(e.goal, []).append(e.t)

    def row(self, t: float, before: bool = False) -> int:
        ts = self.cols["t"]
        i = int(np.searchsorted(ts, t - 1e-9))
        if before:
            i -= 1
        return max(0, min(i, len(ts) - 1))

    def levels(self, t: float, before: bool = False) -> dict[str, str]:
        i = self.row(t, before)
        out = {}
        for name in self.lowered.degrading:
            domain = self.net.states[name].domain
            out[name] = domain.levels[int(self.cols[f"level_{name}"][i])]
        return out

    def values(self, t: float, location: str, before: bool = False) -> dict[str, Fraction]:
        low = self.lowered
        vals: dict[str, Fraction] = {}
        for name, level in self.levels(t, before).items():
            d = low.degrading[name]
            vals[d.level_var] = Fraction(d.rank(level))
        for key, var in low.names.items():
            if key.endswith(".clock"):
                goal = key[: -len(".clock")]
                if goal in self.net.goals:
                    started = [s for s in self.starts.get(goal, []) if s <= t + 1e-9]
                    vals[var] = Fraction(t - started[-1]) if started else Fraction(0)
        for timer_index, timing in enumerate(self.net.timings):
            var = low.names.get(f"timing{timer_index + 1}.clock")
            if var is None:
                continue
            source = self.sched.rank[timing.source]
            t0 = 0.0 if source == 0 else next((v.t for v in self.result.visits if v.group >= 0
                                               and self.sched.groups[v.group].start == source), 0.0)
            vals[var] = Fraction(t - t0)
        vals.update(self.positions(t, location))
        return vals

    def positions(self, t: float, location: str) -> dict[str, Fraction]:
        low = self.lowered
        i = self.row(t)
        config = low.locations.get(location)
        out = {}
        for var in self.net.states.values():
            if var.category != "controllable":
                continue
            if isinstance(var.domain, ir.VectorDomain):
                est = [float(self.cols["est_x"][i]), float(self.cols["est_y"][i])]
            else:
                est = [float(self.cols[f"csv_{var.name}"][i])]
            point = est
            leg = self._leg(config, var.name) if config is not None else None
            if leg is not None and not self._corridor(location):
                start, goal = leg
                target = [float(c) for c in goal.constraint.point]
                if math.dist(est, target) <= float(goal.constraint.tolerance) + 1e-6:
                    point = target
                else:  # on the centre line: the projection of the estimate, clamped to the leg
                    d = [b - a for a, b in zip(start, target)]
                    n2 = sum(k * k for k in d) or 1.0
                    s = min(1.0, max(0.0, sum((e - a) * k for e, a, k in zip(est, start, d)) / n2))
                    point = [a + s * k for a, k in zip(start, d)]
            for comp, value in zip(var.components, point):
                out[low.names[comp]] = Fraction(value).limit_denominator(10**9)
        return out

    def _leg(self, config, var: str):
        position = dict(config.position)
        for name in sorted(config.running, key=list(self.net.goals).index):
            g = self.net.goals[name]
            if g.var == var and isinstance(g.constraint, ir.AtPoint) and name in self._branches(config):
                return [float(c) for c in position[var]], g
        return None

    def _branches(self, config) -> set[str]:
        from gnc.lowering.elaboration import Semantics

        return set(Semantics(self.report).branches(config.running))

    def _corridor(self, location: str) -> bool:
        return location in self.lowered.corridors


def location_names(lowered, result) -> list[str]:
    """The model's location of each visit: the name the flight gives it, which must be a
    configuration of the lowering with the visit's group and running goals."""
    known = {(c.group, c.running, name) for name, c in lowered.locations.items() if name not in lowered.holds}
    names = []
    for v in result.visits:
        if v.branches == ("Safing",):
            names.append(SAFING)
            continue
        assert (v.group, v.running, v.name) in known, f"the flight names its visit {v.name}, which is no " \
            f"configuration of the model with group {v.group} and running {sorted(v.running)}"
        names.append(v.name)
    if result.outcome == "completed":
        names.append(SUCCESS)
    return names


def model_path(report, lowered, result) -> list[str]:
    """The run's locations; ``AssertionError`` if a step is not an enabled transition of the model."""
    goals = lowered.system.automaton(GOALS)
    run = Run(report, lowered, result)
    names = location_names(lowered, result)
    if names[0] == SAFING and goals.initial_location != SAFING:
        names.insert(0, goals.initial_location)  # a region violated at the start: the failure edge at t = 0
        result_visits = (result.visits[0],) + tuple(result.visits)
    else:
        result_visits = tuple(result.visits)
    assert names[0] == goals.initial_location, f"the run starts in {names[0]}, the model in {goals.initial_location}"
    holds: dict[str, list[str]] = {}
    for h, c in lowered.holds.items():
        main = next(n for n, cc in lowered.locations.items() if cc == c and n not in lowered.holds)
        holds.setdefault(main, []).append(h)
    for k in range(len(names) - 1):
        a, b = names[k], names[k + 1]
        t = result_visits[k + 1].t if k + 1 < len(result_visits) else result.t_end
        vals = run.values(t, a)
        # degradations first: each changed variable steps through its levels (a threshold model passes
        # every level in between), the goals automaton taking each label from where it is
        old, new = run.levels(t, before=True), run.levels(t)
        here = dict(run.values(t, a, before=True))
        current = {a}
        for name, d in lowered.degrading.items():
            if old[name] == new[name]:
                continue
            i, j = d.levels.index(old[name]), d.levels.index(new[name])
            chain = d.levels[i + 1: j + 1] if d.clock is not None else (new[name],)
            for level in chain:
                nxt = set()
                for loc in current:
                    for src in [loc] + holds.get(loc, []):
                        for tr in goals.location(src).transitions:
                            if tr.label == d.labels[level] and _guard_holds(tr.guard, here):
                                nxt.add(tr.target)
                assert nxt, f"{a}: the model cannot take the degradation of {name} to {level} at t={t:.2f}"
                current = {c for c in nxt}
                here[d.level_var] = Fraction(d.rank(level))
        ok = b in current
        for loc in current:
            if ok:
                break
            for src in [loc] + holds.get(loc, []):
                for tr in goals.location(src).transitions:
                    if tr.label is not None or not _guard_holds(tr.guard, vals):
                        continue
                    if tr.target == b:
                        ok = True
                    elif b == SAFING and tr.target in lowered.locations:
                        # the boundary into a location whose starting region is violated, then its failure edge
                        ok = any(u.label is None and u.target == SAFING and _guard_holds(u.guard, vals)
                                 for u in goals.location(tr.target).transitions)
                    if ok:
                        break
                if ok:
                    break
        assert ok, f"{a} -> {b} at t={t:.2f} with {new}: no enabled transition of the model ({result.reason})"
    return names


def admitted(report, lowered, result) -> bool:
    """The run's level changes are ones the model's degradation models can make: every variable that
    changed has a model or is read only by a variable with one (through its rule:
    ``Semantics.covered``), and a modelled variable only takes levels its model reaches."""
    from gnc.lowering.elaboration import Semantics

    sem = Semantics(report)
    modelled = sem.covered()
    for name, ranks in lowered_levels(result).items():
        if len(set(ranks)) <= 1:
            continue
        var = report.network.states[name]
        if var.category == "dependent" and name not in lowered.degrading:
            continue  # follows the variables it reads
        if name not in modelled:
            return False
        if name in lowered.degrading:
            levels = {var.domain.levels[r] for r in ranks}
            if not levels <= set(lowered.degrading[name].levels):
                return False
    return True


def lowered_levels(result) -> dict[str, list[int]]:
    return {k[len("level_"):]: list(v) for k, v in result.trace.columns.items() if k.startswith("level_")}


def oracle_states(report, lowered, result) -> list[str]:
    """Reasons of the unsafe disjuncts the run's states lie in (jumps and the end)."""
    run = Run(report, lowered, result)
    names = location_names(lowered, result)
    times = [v.t for v in result.visits] + ([result.t_end] if result.outcome == "completed" else [])
    times.append(result.t_end)
    names.append(names[-1])
    # The user's unsafe sets of dependent or uncontrollable variables without a model are evaluated by
    # the model through its own rules: only the degrading variables' automata appear in disjuncts.
    out = []
    for name, t in zip(names, times):
        vals = run.values(t, name)
        levels = run.levels(t)
        here = {GOALS: name} | {lowered.degrading[n].automaton: lv for n, lv in levels.items()}
        for reason, disjunct in zip(lowered.unsafe_reasons, lowered.system.unsafe.disjuncts):
            if all(here.get(a) == loc for a, loc in disjunct.locations) and all(
                    set(c.variables) <= set(vals) and c.holds(vals) for c in disjunct.constraints):
                out.append(f"{name} at t={t:.2f}: {reason}")
    return out
