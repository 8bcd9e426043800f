"""The path engine on hand models with known verdicts; counterexamples replay exactly."""

from __future__ import annotations

import dataclasses
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from gnc.backends.reach import paths
from gnc.backends.reach.replay import replay
from gnc.backends.reach.result import Step
from gnc.ir.automaton import constraint
from gnc.parser.hytech import read_hytech, read_hytech_file

DATA = Path(__file__).resolve().parents[1] / "data"


def load(name):
    return read_hytech_file(str(DATA / name))


@pytest.mark.parametrize(
    "name, verdict",
    [
        ("fig8.hy", "safe"),
        ("fig8_no_p1_response.hy", "safe"),
        ("flow_unsafe.hy", "unsafe"),
        ("param_window.hy", "unsafe"),
        ("strict_safe.hy", "safe"),
        ("strict_unsafe.hy", "unsafe"),
        ("rate_unbounded.hy", "safe"),
        ("rate_strict.hy", "safe"),
        ("sync_blocked.hy", "safe"),
        ("sync_joint.hy", "unsafe"),
    ],
)
def test_verdicts_and_replay(name, verdict):
    system = load(name)
    result = paths.check(system)
    assert result.verdict == verdict
    if verdict == "unsafe":
        assert replay(system, result.counterexample) == []
        assert result.counterexample.steps[-1].jump is None
    else:
        assert result.counterexample is None


def test_fig8_is_fast_and_has_no_unsafe_parameters():
    result = paths.check(load("fig8.hy"))
    assert result.unsafe_parameters == ()
    # a bound on the work, not on the wall clock (the machine's load is not the engine's)
    assert result.stats.iterations < 200  # exact LPs (51 today)
    assert result.stats.locations_reached == 5


def test_strict_boundary_counterexample_is_exact():
    result = paths.check(load("strict_unsafe.hy"))
    first = result.counterexample.steps[0]
    assert dict(first.exit)["x"] == 2 and first.jump is not None


def test_joint_label_and_contradictory_joint_reset():
    system = load("sync_joint.hy")
    result = paths.check(system)
    # `go` would need x' = 0 and x' = 1 at once: only the `tick` region (index 1) is reachable
    assert result.counterexample.unsafe_disjunct == 1
    jump = result.counterexample.steps[0].jump
    assert jump.label == "tick" and jump.automata == ("A", "B")


def test_parameter_region():
    result = paths.check(load("param_window.hy"))
    assert result.unsafe_parameters == ((constraint("a", ">=", 2), constraint("b", ">=", 2)),)
    assert replay(load("param_window.hy"), result.counterexample) == []


def test_parameter_region_strict_and_union():
    text = """
    var x: clock; a: parameter;
    automaton A
    synclabs: ;
    initially L0 & x = 0;
    loc L0: while x <= a wait {}
      when x > 2 goto L1;
      when x <= 1 goto L2;
    loc L1: while True wait {}
    loc L2: while True wait {}
    end
    var i, b: region;
    i := loc[A] = L0 & x = 0 & a >= 0 & a <= 10;
    b := loc[A] = L1 | loc[A] = L2 & a <= 5;
    if empty(reach forward from i endreach & b) then prints "safe"; endif;
    """
    result = paths.check(read_hytech(text, "p.hy"))
    region = {frozenset(conj) for conj in result.unsafe_parameters}
    assert region == {frozenset({constraint("a", ">", 2), constraint("a", "<=", 10)}),
                      frozenset({constraint("a", ">=", 0), constraint("a", "<=", 5)})}


def test_cycle_is_inconclusive_at_the_bound():
    result = paths.check(load("cyclic.hy"), paths.Limits(max_states=20))
    assert result.verdict == "inconclusive"
    assert "20" in result.reason


def test_timeout_is_inconclusive():
    result = paths.check(load("cyclic.hy"), paths.Limits(max_states=10**6, timeout=0.2))
    assert result.verdict == "inconclusive" and "timeout" in result.reason


def test_replay_rejects_tampered_counterexamples():
    system = load("flow_unsafe.hy")
    cex = paths.check(system).counterexample
    first = cex.steps[0]
    faster = dataclasses.replace(first, dwell=first.dwell / 2)  # rates of y would leave [1, 2]
    assert replay(system, dataclasses.replace(cex, steps=(faster,) + cex.steps[1:]))
    moved = Step(first.locations, first.entry, F(0), first.exit, first.jump)  # a jump in zero time
    assert replay(system, dataclasses.replace(cex, steps=(moved,) + cex.steps[1:]))
    assert replay(system, dataclasses.replace(cex, steps=cex.steps[:1]))  # not in the unsafe region


def _simulate(system, rng, steps=6):
    """Random runs with interval rates (vertices of the rate box), exact arithmetic; yields states."""
    from gnc.backends.reach.product import FIXED_RATE, Product

    product = Product(system)
    kinds = product.kinds
    init = system.initial.disjuncts[0]
    params = {p: F(int(rng.integers(0, 12)), 2) for p in system.parameters}
    values = {n: F(0) for n in system.names} | params
    for c in init.constraints:  # the models here initialise with `x = c`
        (name, coeff), = c.expr.coeffs
        if c.rel == "=":
            values[name] = -c.expr.const / coeff
    if not all(c.holds(values) for c in init.constraints):
        return
    locs = product.initial_tuples(init.locations)[0]
    for _ in range(steps):
        cons, _free = product.rates(locs)
        rate = {}
        for n in system.names:
            if kinds[n] in FIXED_RATE:
                rate[n] = FIXED_RATE[kinds[n]]
                continue
            lo = [-c.expr.const / c.expr.coeffs[0][1] for c in cons if c.variables == (n,) and c.rel in (">=", "=")]
            hi = [-c.expr.const / c.expr.coeffs[0][1] for c in cons if c.variables == (n,) and c.rel in ("<=", "=")]
            rate[n] = (lo or hi or [F(0)])[0] if rng.random() < 0.5 else (hi or lo or [F(0)])[0]
        dwell = F(int(rng.integers(0, 20)), 4)
        end = {n: values[n] + rate[n] * dwell for n in system.names}
        if all(c.holds(end) for c in product.invariant(locs)):
            values = end
        yield locs, values
        moves, _ = product.moves(locs)
        enabled = [m for m in moves if all(c.holds(values) for c in m.guard)]
        if not enabled:
            return
        move = enabled[int(rng.integers(0, len(enabled)))]
        new = dict(values)
        for var, exprs in move.resets:
            new[var] = exprs[0].evaluate(values)
        if not all(c.holds(new) for c in product.invariant(move.target)):
            return
        locs, values = move.target, new
        yield locs, values


@pytest.mark.parametrize("name", ["fig8.hy", "fig8_no_p1_response.hy", "strict_safe.hy", "sync_blocked.hy"])
def test_random_runs_never_reach_what_the_checker_calls_unreachable(name):
    system = load(name)
    result = paths.check(system)
    assert result.verdict == "safe"
    rng = np.random.default_rng(7)
    index = {a.name: i for i, a in enumerate(system.automata)}
    for _ in range(200):
        for locs, values in _simulate(system, rng):
            assert locs in result.reached_locations
            for d in system.unsafe.disjuncts:
                hit = all(locs[index[a]] == l for a, l in d.locations) and all(c.holds(values) for c in d.constraints)
                assert not hit, (locs, values)


def test_programmatic_system_without_source_text():
    """The lowering builds the IR directly; a two-location timer with a parametric deadline."""
    from gnc.ir.automaton import (Automaton, LinExpr, Location, Region, RegionDisjunct, Reset, System,
                                  Transition, Variable, rate_interval)

    work = Location("Work", (constraint("t", "<=", "d"),), rate_interval("p", 1, 2),
                    (Transition("Done", (constraint("p", ">=", 10),), None, (Reset("t", LinExpr.constant(0)),)),))
    done = Location("Done", (), rate_interval("p", 0, 0))
    system = System(
        (Variable("t", "clock"), Variable("p", "analog"), Variable("d", "parameter")),
        (Automaton("job", (), (work, done), "Work", ()),),
        Region((RegionDisjunct((("job", "Work"),), (constraint("t", "=", 0), constraint("p", "=", 0),
                                                    constraint("d", ">=", 0))),)),
        Region((RegionDisjunct((("job", "Work"),), (constraint("t", ">=", 6),)),)),
    )
    result = paths.check(system)
    # progress p in [t, 2t] reaches 10 by t = 5 at the earliest, so Work at t >= 6 needs d >= 6
    assert result.verdict == "unsafe"
    assert result.unsafe_parameters == ((constraint("d", ">=", 6),),)
    assert replay(system, result.counterexample) == []


def test_ill_formed_programmatic_system_is_reported_not_crashed():
    from gnc.diagnostics import GncError
    from gnc.ir.automaton import Automaton, Location, Region, RegionDisjunct, System, Transition, Variable

    bad = System((Variable("x"),), (Automaton("A", (), (Location("L", (), (), (Transition("Nowhere"),)),), "L"),),
                 Region((RegionDisjunct(),)), Region((RegionDisjunct((), (constraint("y", ">", 0),)),)))
    with pytest.raises(GncError) as info:
        paths.check(bad)
    assert {d.code for d in info.value.diagnostics} == {"HY101", "HY102"}
