"""When an answer would say less than it seems: every rule that refuses or weakens a trivial answer.

* :func:`initial_problems` -- no run starts (empty initial region ``HY210``, or every initial state
  violates its invariant ``HY211``): an error, nothing is verified;
* :func:`question_warnings` -- the model has no unsafe region (``HY212``): *safe* says nothing;
* :func:`no_goals_guard` -- a goal network without goals (``HY212``): *safe* because nothing runs;
* :func:`vacuity_guard` -- a lowered goal network whose reachable state time-locks (``HY202``), or
  whose time-lock freedom is not established (``HY204``): *safe* becomes *inconclusive*.

The engine policy (:func:`gnc.backends.reach.policy.decide`) applies the first two to every model;
``gnc check FILE.gn`` applies the last two to a goal network's answer (:func:`guard_goal_network`).
"""

from __future__ import annotations

import dataclasses

from gnc.diagnostics import Diagnostic


def initial_problems(system) -> list[Diagnostic]:
    """Errors when no run starts: the initial region is empty, or its states violate the invariant."""
    from gnc.backends.reach import exact
    from gnc.backends.reach.product import Product

    if not system.initial.disjuncts:
        return [Diagnostic("HY210", "the initial region is empty: no run starts, so nothing is verified",
                           system.initial.span or system.span,
                           help="check the initial region of the analysis (`init := ...`) and the "
                                "automata's `initially` clauses")]
    product = Product(system)
    some_region, some_invariant = False, False
    budget = 2000  # location tuples looked at before giving up the check (then: no claim)
    for d in system.initial.disjuncts:
        region_rows = _rows(d.constraints)
        if not exact.feasible(region_rows).feasible:
            continue
        some_region = True
        tuples = product.initial_tuples(d.locations)
        if len(tuples) > budget:
            return []
        budget -= len(tuples)
        for locs in tuples:
            inv = [c for a, name in zip(system.automata, locs) for c in a.location(name).invariant]
            if exact.feasible(region_rows + _rows(inv)).feasible:
                some_invariant = True
                break
        if some_invariant:
            break
    if not some_region:
        return [Diagnostic("HY210", "the initial region is empty (its constraints contradict each other): "
                           "no run starts, so nothing is verified", system.initial.span or system.span,
                           help="check the initial region of the analysis (`init := ...`)")]
    if not some_invariant:
        return [Diagnostic("HY211", "every initial state violates the invariant of its location: no run "
                           "starts, so nothing is verified", system.initial.span or system.span,
                           help="make the initial region satisfy the initial locations' invariants")]
    return []


def _rows(constraints):
    from gnc.backends.reach.exact import rows_from

    return rows_from((dict(c.expr.coeffs), c.rel, -c.expr.const) for c in constraints)


def question_warnings(system) -> list[Diagnostic]:
    """Warnings about the safety question: no unsafe region means *safe* says nothing."""
    if not system.unsafe.disjuncts:
        return [Diagnostic("HY212", "the model has no unsafe region: 'safe' holds trivially",
                           system.unsafe.span or system.span, severity="warning",
                           help="state what must not happen (a goal network's `unsafe` sets and "
                                "goal constraints; a HyTech model's bad region)")]
    return []


def vacuity_guard(result):
    """A *safe* verdict on a lowered goal network while a reachable state time-locks (``HY202``), or
    may (``HY204``: a possible time-lock, or a check that could not finish), is *inconclusive*: the
    runs that die there would make 'safe' hold vacuously for them."""
    if result.verdict != "safe":
        return result
    locks = [w for w in result.warnings if w.code == "HY202"]
    if locks:
        return dataclasses.replace(result, verdict="inconclusive",
                                   reason=f"a reachable state time-locks ({locks[0].message}): the model "
                                   "cannot represent what the mission does there, so 'safe' would be vacuous")
    possible = [w for w in result.warnings if w.code == "HY204"]
    if possible:
        return dataclasses.replace(result, verdict="inconclusive",
                                   reason=f"runs may stop ({possible[0].message}), so 'safe' may be vacuous")
    return result


def no_goals_guard(result, goals: int):
    """A network without goals (``goals == 0``) is safe only because nothing runs: say so (HY212),
    never a silent safe."""
    if result.verdict != "safe" or goals or any(w.code == "HY212" for w in result.warnings):
        return result
    return with_warnings(result, [Diagnostic("HY212", "the goal network has no goals: 'safe' holds trivially",
                                             None, severity="warning",
                                             help="declare the goals the mission must achieve")])


def with_warnings(result, extra):
    """``result`` with the warnings ``extra`` appended (the verdict unchanged)."""
    if not extra:
        return result
    return dataclasses.replace(result, warnings=type(result.warnings)([*result.warnings, *extra]))


def guard_goal_network(result, goals: int):
    """The answer for a lowered goal network with ``goals`` goals, after both of its guards."""
    return no_goals_guard(vacuity_guard(result), goals)
