"""The time-lock check of the whole reachable set (``backends/reach/timelock.py``: HY202, HY204).

Exact diagnostics on small HyTech models (a full, a partial, a strict-invariant, a label-blocked,
a parameter-only time-lock, and a free model whose boundary has an enabled jump), a goal network
whose *safe* becomes *inconclusive*, and a hypothesis property: on generated automata every stuck
vertex of an exact reachable state -- judged pointwise by an independent test (an exact LP on the
rates, the IR's guards and updates evaluated) -- lies in a tuple the hull check flags, "proved"
never meets one, and every confirmed time-lock's valuation is stuck pointwise.
"""

from __future__ import annotations

import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

pytest.importorskip("ppl")

sys.path.insert(0, str(Path(__file__).parent))
from automata_gen import small_systems  # noqa: E402

from gnc.backends.reach import exact, timelock  # noqa: E402
from gnc.backends.reach.overapprox import overapproximate  # noqa: E402
from gnc.backends.reach.policy import Budget, decide  # noqa: E402
from gnc.backends.reach.product import FIXED_RATE, Product as PathProduct  # noqa: E402
from gnc.backends.reach.search import Product, Search, Targets, explore  # noqa: E402
from gnc.parser.hytech import read_hytech  # noqa: E402


def _outcome(system, max_states: int = 5000):
    product = Product(system)
    search = Search(product, discrete_dims=tuple(i for i, k in enumerate(product.space.kinds) if k == "discrete"))
    hull = overapproximate(system, product, search, Targets(product, system), max_states, None)
    return product, hull, timelock.check(system, product, hull, seconds=None, max_states=max_states)


def _model(body: str, init: str, bad: str = "False") -> str:
    return f"""{body}
var i, b: region;
i := {init};
b := {bad};
if empty(reach forward from i endreach & b) then prints "safe"; endif;
"""


def _warnings(text: str) -> list:
    system = read_hytech(text)
    return [w for w in decide(system, "auto", Budget()).warnings if w.code in ("HY202", "HY204")]


ONE = """var x: clock; y: analog;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= 5 wait {{dy = 0}}
{exits}
loc L1: while True wait {{dy = 0}}
end"""


def test_full_time_lock():
    text = _model(ONE.format(exits=""), "loc[A] = L0 & x = 0 & y = 0", "loc[A] = L1")
    w = _warnings(text)
    assert [x.code for x in w] == ["HY202"]
    assert w[0].message.startswith("time-lock in (A=L0): time can pass at most 5")  # the probe's


def test_partial_time_lock_names_the_stuck_valuation():
    text = _model(ONE.format(exits="  when x >= 5 & y <= 1 goto L1;"),
                  "loc[A] = L0 & x = 0 & y >= 0 & y <= 2", "loc[A] = L1 & y > 1")
    (w,) = _warnings(text)
    assert w.code == "HY202" and w.severity == "warning"
    assert w.message == ("time-lock in (A=L0): from the reachable states such as x = 5, y = 2 time cannot "
                         "pass and no transition can be taken")
    assert w.span.line == 5


def test_boundary_with_an_enabled_jump_is_proved_free():
    text = _model(ONE.format(exits="  when x >= 5 goto L1;"), "loc[A] = L0 & x = 0 & y >= 0 & y <= 2",
                  "loc[A] = L1 & y > 2")
    assert _warnings(text) == []
    _p, _h, out = _outcome(read_hytech(text))
    assert out.proved and out.candidates == 0


def test_strict_invariant_supremum_is_a_possible_time_lock():
    # x < 5: the dwell approaches 5 and never reaches it, the exit needs x >= 5: a Zeno-like stop
    text = _model(ONE.format(exits="  when x >= 5 goto L1;").replace("x <= 5", "x < 5"),
                  "loc[A] = L0 & x = 0 & y = 0", "loc[A] = L1")
    _p, _h, out = _outcome(read_hytech(text))
    assert not out.proved and not out.locks
    assert [l.locs for l in out.possible] == [("L0",)] and out.possible[0].point["x"] == 5
    # with an exit whose guard holds near the supremum (x >= 4), nothing is stuck
    free = text.replace("when x >= 5 goto", "when x >= 4 goto")
    assert _outcome(read_hytech(free))[2].proved


def test_label_blocked_exit():
    body = """var x: clock;
automaton A
synclabs: go;
initially P & x = 0;
loc P: while x <= 3 wait {}
  when x >= 3 sync go goto Q;
  when x >= 3 & x <= 2 goto Q;
loc Q: while True wait {}
end
automaton B
synclabs: go;
initially R;
loc R: while True wait {}
  when True goto S;
loc S: while True wait {}
  when True sync go goto S;
end"""
    # B may still be in R when A reaches x = 3: 'go' is blocked there, A stops; B moving to S
    # rescues it only while B has not moved -- in (P, S) 'go' is enabled
    text = _model(body, "loc[A] = P & loc[B] = R & x = 0", "loc[A] = Q & loc[B] = R")
    _p, _h, out = _outcome(read_hytech(text))
    assert out.proved  # B can always move R -> S, then 'go'
    stuck = body.replace("  when True goto S;\n", "  when x <= 1 goto S;\n")
    _p, _h, out = _outcome(read_hytech(_model(stuck, "loc[A] = P & loc[B] = R & x = 0", "loc[A] = Q & loc[B] = R")))
    assert [l.locs for l in out.locks] == [("P", "R")] and out.locks[0].point == {"x": 3}


def test_parameter_only_time_lock_names_the_region():
    body = """var x: clock; a: parameter;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= a wait {}
  when x >= 2 goto L1;
loc L1: while True wait {}
end"""
    text = _model(body, "loc[A] = L0 & x = 0 & a >= 0", "loc[A] = L1 & x < 2")
    (w,) = _warnings(text)
    assert w.code == "HY202"
    assert "(for the parameters a >= 0 & 2 > a)" in w.message
    assert "for the parameters outside 2 > a & a >= 0 no reachable state time-locks" in w.message
    _p, _h, out = _outcome(read_hytech(text))
    (lock,) = out.locks
    assert lock.point["x"] == lock.point["a"] < 2


SHORT_HOP = """\
type Pose = vector(x, y)

state position : controllable Pose
    speed in [1/2, 1]
    initially (0, 0)

site c1 = (6, 0)
site c2 = (6, 1/20)

goal Tour : maintain position on route
    elaborates ToC1 then Hop with Fence

goal ToC1 : achieve position at c1 within 1/2 tolerance 1/4

goal Hop : achieve position at c2 within 1/2 tolerance 1/40

goal Fence : maintain position where x <= 7
"""


SIDESTEP = """\
use rover

site c1 = (6, 0)
site c2 = (6, 1/100)

goal Tour : maintain position on route
    elaborates ToC1 then Sidestep

goal ToC1 : achieve position at c1 within 1 tolerance 1/2

goal Sidestep : achieve position at c2 within 1 tolerance 1/100

verify
    unsafe wall : active(Sidestep) and position.x >= 8
"""


def _long_tour(legs: int) -> str:
    """``legs`` legs between a and b (each arriving within 1/4), then SHORT_HOP's hop."""
    names = [f"L{i}" for i in range(legs)]
    goals = "\n".join(f"goal {n} : achieve position at {'a' if i % 2 == 0 else 'b'} within 1/2 tolerance 1/4"
                      for i, n in enumerate(names))
    head, _, _ = SHORT_HOP.partition("site c1")
    return (head + "site a = (6, 0)\nsite b = (0, 0)\nsite c2 = (0, 1/20)\n\n"
            f"goal Tour : maintain position on route\n    elaborates {' then '.join(names)} then Hop with Fence\n\n"
            f"{goals}\n\ngoal Hop : achieve position at c2 within 1/2 tolerance 1/40\n\n"
            "goal Fence : maintain position where x <= 7\n")


@pytest.mark.parametrize("name, text, where", [
    # the same hop after 70 legs: beyond the vacuity probe's 60 symbolic states, where it claims
    # nothing (this 'safe' was printed without a warning before the check of the whole set)
    ("long_tour", _long_tour(70), "(goals=L69): from the reachable states such as x = -1/4, y = 1/4"),
    # a 5 cm hop after a leg arriving within 1/4: the hop's corridor narrows to its tolerance
    # faster than the rover (at least 1/2 m/s along the leg) can correct a 1/4 offset
    ("short_hop", SHORT_HOP, "(goals=ToC1): from the reachable states such as x = 25/4, y = 1/4"),
    # the built-in rover (1/10 to 1 m/s): a 1 cm sidestep after a leg arriving within 1/2
    ("sidestep", SIDESTEP, "(goals=ToC1): from the reachable states such as x = 13/2, y = 1/2"),
])
def test_goal_network_safe_becomes_inconclusive(tmp_path, name, text, where):
    """Where the first leg arrives at the corner of its square the next leg cannot start and the
    run stops: no unsafe state is reachable, but only because those runs stop."""
    from gnc.backends.reach.guards import guard_goal_network
    from gnc.lowering.automata import lower
    from gnc.parser.loader import load_file
    from gnc.pipeline import analyse

    path = tmp_path / f"{name}.gn"
    path.write_text(text, encoding="utf-8")
    report = analyse(load_file(str(path)))
    system = lower(report).system
    raw = decide(system, "auto", Budget())
    assert raw.verdict == "safe"
    result = guard_goal_network(raw, len(report.network.goals))
    assert result.verdict == "inconclusive"
    (w,) = [w for w in result.warnings if w.code == "HY202"]
    assert w.message.startswith("time-lock in " + where)
    assert "time-locks" in result.reason


# --------------------------------------------------------------------------- the property


def _pointwise_stuck(system, paths: PathProduct, locs, v) -> bool:
    """Independently of :mod:`.timelock`: time cannot pass from ``v`` and no move is enabled."""
    inv = paths.invariant(locs)
    assert all(c.holds(v) for c in inv)
    cons, _free = paths.rates(locs)
    rows = [(dict(c.expr.coeffs), c.rel, -c.expr.const) for c in cons]
    rows += [({n: Fraction(1)}, "=", FIXED_RATE[k]) for n, k in paths.kinds.items() if k in FIXED_RATE]
    for c in inv:
        if c.expr.evaluate(v) == 0 and c.rel in ("<=", ">=", "="):
            rows.append((dict(c.expr.coeffs), c.rel, Fraction(0)))  # a tight constraint may not grow
    if exact.feasible(exact.rows_from(rows)).feasible:
        return False
    for move in paths.moves(locs)[0]:
        if move.is_identity_on(locs) or not all(c.holds(v) for c in move.guard):
            continue
        new = dict(v)
        ok = True
        for var, exprs in move.resets:
            vals = {e.evaluate(v) for e in exprs}
            ok = ok and len(vals) == 1
            new[var] = next(iter(vals))
        if ok and all(c.holds(new) for c in paths.invariant(move.target)):
            return False
    return True


def _vertices(cons, product):
    from gnc.backends.reach.polyhedra import constraints_to_ppl, polyhedron

    P = polyhedron(product.space.dim, constraints_to_ppl(cons, product.index))
    for g in P.minimized_generators():
        if g.is_point():
            d = int(g.divisor())
            coef = list(g.coefficients()) + [0] * product.space.dim
            yield {n: Fraction(int(coef[i]), d) for i, n in enumerate(product.space.names)}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_systems())
def test_hull_check_finds_every_exact_stuck_vertex(system):
    product, hull, out = _outcome(system, max_states=300)  # (a cycle's exact states need not converge)
    if not hull.complete:
        return
    reach = explore(system, max_states=300, keep_reach=True, product=product)
    paths = PathProduct(system)
    flagged = {l.locs for l in out.locks + out.possible}
    stuck_tuples = set()
    for locs, cons in reach.reach:
        for v in _vertices(cons, product):
            if _pointwise_stuck(system, paths, locs, v):
                stuck_tuples.add(locs)
    assert not (out.proved and stuck_tuples)
    if reach.complete:
        assert stuck_tuples <= flagged
        # the check on the exact reachable set itself (the fallback when no hulls were kept)
        from gnc.backends.reach.polyhedra import constraints_to_ppl, polyhedron

        states = [(locs, polyhedron(product.space.dim, constraints_to_ppl(cons, product.index)))
                  for locs, cons in reach.reach]
        direct = timelock.on_exact_states(system, product, states)
        assert stuck_tuples <= {l.locs for l in direct.locks + direct.possible}
        assert {l.locs for l in out.locks} <= {l.locs for l in direct.locks + direct.possible}
        assert not (direct.proved and (out.locks or stuck_tuples))
    for lock in out.locks:  # a confirmed time-lock is stuck at its valuation, and reachable
        assert _pointwise_stuck(system, paths, lock.locs, lock.point)


def test_no_hulls_is_a_possible_time_lock_and_makes_a_goal_network_safe_inconclusive():
    from gnc.backends.reach.guards import vacuity_guard
    from gnc.backends.reach.result import CheckResult
    from gnc.backends.reach.vacuity import timelock_warnings

    system = read_hytech(_model(ONE.format(exits="  when x >= 5 goto L1;"), "loc[A] = L0 & x = 0 & y = 0"))
    out = timelock.check(system, Product(system), None)
    assert not out.proved and out.reason
    (w,) = timelock_warnings(system, out)
    assert w.code == "HY204" and w.message.startswith("time-lock freedom is not established: the over-approx")
    guarded = vacuity_guard(CheckResult("safe", warnings=(w,)))
    assert guarded.verdict == "inconclusive" and guarded.reason.startswith("runs may stop (time-lock freedom")


def test_bounding_box_of_a_state_beyond_the_floats():
    """A cyclic model's exact states (the confirmation's search) can have bounds of hundreds of
    digits: the box is then infinite on that side, never an OverflowError."""
    from ppl import Variable

    from gnc.backends.reach.polyhedra import bounding_box, polyhedron

    big = 10 ** 400
    P = polyhedron(2, [Variable(0) >= big, Variable(0) <= big + 1, Variable(1) >= -big, Variable(1) <= 0])
    assert bounding_box(P) == ((float("inf"), float("-inf")), (float("inf"), 0.0))


def test_a_hull_candidate_the_exact_states_refute():
    # two initial values of y, hulled into [0, 2] by phase 1; the exits cover y <= 1/2 and y >= 3/2
    body = ONE.format(exits="  when x >= 5 & y <= 1/2 goto L1;\n  when x >= 5 & y >= 3/2 goto L1;")
    text = _model(body, "loc[A] = L0 & x = 0 & y = 0 | loc[A] = L0 & x = 0 & y = 2", "loc[A] = L1 & y > 2")
    _p, hull, out = _outcome(read_hytech(text))
    assert out.candidates == 1 and out.proved and not out.locks and not out.possible
    assert _warnings(text) == []


def test_without_a_timeout_the_check_is_bounded_by_states_not_by_the_machines_load(monkeypatch):
    """A wall-clock budget would let a loaded machine turn a goal network's safe inconclusive
    (HY204); without --timeout only state bounds apply, so the answer is the same at any load."""
    from gnc.backends.reach import policy
    from gnc.lowering.automata import lower
    from gnc.pipeline import analyse_file

    root = Path(__file__).resolve().parents[2]
    system = lower(analyse_file(root / "examples" / "timed_survey.gn")).system
    monkeypatch.setattr(policy, "TIMELOCK_SECONDS", 1e-9)  # as if the machine had no time at all
    asked = []
    real = timelock.after_safe
    monkeypatch.setattr(timelock, "after_safe", lambda system, states, seconds: asked.append(seconds)
                        or real(system, states, seconds))
    answer = decide(system, "auto", Budget())
    assert answer.verdict == "safe" and not [w for w in answer.warnings if w.code in ("HY202", "HY204")]
    assert asked == [None]
    # under --timeout the time limit is the user's: the check gets its share of it
    decide(system, "auto", Budget(timeout=60.0))
    assert asked[1] == 1e-9


def test_many_time_locks_of_one_kind_are_folded_into_one_warning():
    from gnc.backends.reach.vacuity import LISTED_TIMELOCKS, _folded
    from gnc.diagnostics import Diagnostic

    many = [Diagnostic("HY202", f"time-lock in (A=L{k}): from the reachable states time cannot pass", None,
                       severity="warning") for k in range(12)]
    out = _folded([(f"(A=L{k})", w) for k, w in enumerate(many)])
    assert [w.message for w in out[:LISTED_TIMELOCKS]] == [w.message for w in many[:LISTED_TIMELOCKS]]
    (rest,) = out[LISTED_TIMELOCKS:]
    assert rest.code == "HY202" and rest.message.startswith(f"time-locks in {12 - LISTED_TIMELOCKS} more location tuples")
    assert "(A=L3), (A=L4)" in rest.message
