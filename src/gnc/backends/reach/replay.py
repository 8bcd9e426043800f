"""Replay a counterexample against the automata, in exact arithmetic, independently of any engine.

:func:`replay` re-checks a :class:`~.result.Counterexample` against the semantics
(``docs/semantics.md``) directly from the IR: the first entry lies in the initial region; in each
step the invariant holds at entry and exit and the average rate ``(exit - entry) / dwell`` lies in
the location tuple's rate set (no change at all for a zero dwell); each jump is a move of the product
(the right automata, a guard that holds, resets applied and every other variable unchanged, joint
labels taken by every automaton that declares them); the last exit lies in the unsafe region.  It
returns the list of problems (empty: the run is valid).  Because invariants and rate sets are
convex, the straight-line flow at the average rate stays inside the invariant, so these checks
are exactly the existence of a run through the given points.
"""

from __future__ import annotations

import itertools

from fractions import Fraction

from gnc.backends.reach.product import FIXED_RATE
from gnc.backends.reach.result import Counterexample
from gnc.ir.automaton import System


def replay(system: System, cex: Counterexample) -> list[str]:
    problems: list[str] = []
    names = system.names
    kinds = {v.name: v.kind for v in system.variables}
    automata = system.automata
    params = dict(cex.parameters)
    if set(params) != set(system.parameters):
        problems.append("the parameter valuation does not name every parameter")
    if not cex.steps:
        return problems + ["a counterexample has at least one step"]

    def holds_all(cons, values, what):
        for c in cons:
            try:
                ok = c.holds(values)
            except KeyError as exc:
                problems.append(f"{what}: no value for {exc}")
                return False
            if not ok:
                problems.append(f"{what}: {c} does not hold")
                return False
        return True

    first = dict(cex.steps[0].entry)
    locs0 = tuple(dict(cex.steps[0].locations)[a.name] for a in automata)
    if not any(all(locs0[[a.name for a in automata].index(an)] == ln for an, ln in d.locations)
               and all(c.holds(first) for c in d.constraints) for d in system.initial.disjuncts):
        problems.append("step 1: the entry is not in the initial region")
    for k, step in enumerate(cex.steps, 1):
        entry, exit_ = dict(step.entry), dict(step.exit)
        if set(entry) != set(names) or set(exit_) != set(names):
            problems.append(f"step {k}: entry and exit must give every variable")
            continue
        for p, v in params.items():
            if entry[p] != v or exit_[p] != v:
                problems.append(f"step {k}: parameter {p} changed")
        located = dict(step.locations)
        try:
            locs = [a.location(located[a.name]) for a in automata]
        except KeyError as exc:
            problems.append(f"step {k}: {exc}")
            continue
        inv = [c for loc in locs for c in loc.invariant]
        holds_all(inv, entry, f"step {k} entry invariant")
        holds_all(inv, exit_, f"step {k} exit invariant")
        if step.dwell < 0:
            problems.append(f"step {k}: negative dwell")
        elif step.dwell == 0:
            if entry != exit_:
                problems.append(f"step {k}: the state changes in zero time")
        else:
            rate = {n: (exit_[n] - entry[n]) / step.dwell for n in names}
            for n in names:
                if kinds[n] in FIXED_RATE and rate[n] != FIXED_RATE[kinds[n]]:
                    problems.append(f"step {k}: {kinds[n]} {n} has rate {rate[n]}")
            holds_all([c for loc in locs for c in loc.rates], rate, f"step {k} rates")
        if step.jump is None:
            if k != len(cex.steps):
                problems.append(f"step {k}: only the last step may end without a jump")
            continue
        if k == len(cex.steps):
            problems.append("the last step must end without a jump")
            continue
        nxt = cex.steps[k]
        nxt_loc = dict(nxt.locations)
        movers = set(step.jump.automata)
        label = step.jump.label
        if label is None:
            if len(movers) != 1:
                problems.append(f"step {k}: an unlabelled jump moves exactly one automaton")
        else:
            owners = {a.name for a in automata if label in a.synclabs}
            if movers != owners:
                problems.append(f"step {k}: label {label} must move exactly {sorted(owners)}")
        entry_next = dict(nxt.entry)
        choices: list[list[dict[str, Fraction]]] = []  # per moving automaton: the resets it may apply
        for a in automata:
            here, there = located[a.name], nxt_loc.get(a.name)
            if a.name not in movers:
                if here != there:
                    problems.append(f"step {k}: automaton {a.name} changed location without moving")
                continue
            options = []
            for t in a.location(here).transitions:
                if t.label == label and t.target == there and all(c.holds(exit_) for c in t.guard):
                    options.append({r.var: r.expr.evaluate(exit_) for r in t.resets})
            if not options:
                problems.append(f"step {k}: no transition of {a.name} from {here} to {there} "
                                f"with label {label} is enabled at the exit")
            choices.append(options)
        if len(choices) == len(movers):
            # Parallel transitions may differ only in their resets: the jump is explained when
            # some choice of one enabled transition per moving automaton gives exactly the entry.
            def explains(combo) -> bool:
                assigned: dict[str, Fraction] = {}
                for vals in combo:
                    for v, val in vals.items():
                        if assigned.setdefault(v, val) != val:
                            return False
                return all(entry_next[n] == assigned.get(n, exit_[n]) for n in names)

            if not any(explains(combo) for combo in itertools.product(*choices)):
                problems.append(f"step {k}: no enabled transitions explain the values after the jump "
                                "(a variable changes without an assignment, or is assigned another value)")
    last = cex.steps[-1]
    d = system.unsafe.disjuncts[cex.unsafe_disjunct] if 0 <= cex.unsafe_disjunct < len(system.unsafe.disjuncts) else None
    located = dict(last.locations)
    if d is None or not all(located.get(a) == l for a, l in d.locations) or not all(
            c.holds(dict(last.exit)) for c in d.constraints):
        problems.append("the last exit is not in the unsafe region")
    return problems
