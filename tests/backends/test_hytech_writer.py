"""The HyTech writer: read(write(S)) == S (spans aside), on Fig. 8 and on generated systems."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gnc.backends.hytech_writer import write_hytech
from gnc.ir.automaton import (
    Automaton,
    Constraint,
    LinExpr,
    Location,
    Region,
    RegionDisjunct,
    Reset,
    System,
    Transition,
    Variable,
)
from gnc.parser.hytech import read_hytech, read_hytech_file

DATA = Path(__file__).resolve().parents[1] / "data"


def test_fig8_round_trip_and_paper_spelling():
    s = read_hytech_file(str(DATA / "fig8.hy"))
    text = write_hytech(s)
    assert read_hytech(text, "w.hy") == s
    # written as people write HyTech (the paper's guards and rates)
    assert "when x >= 6 & s >= alpha & s < beta goto GetToP2;" in text
    assert "wait {dx in [1/10, 1], dy = 0}" in text
    assert "hide non_parameters in reached & unsafe_reg endhide" in text


FRACTIONS = st.builds(Fraction, st.integers(-7, 7), st.integers(1, 4))


@st.composite
def systems(draw):
    kinds = draw(st.lists(st.sampled_from(["analog", "clock", "discrete", "parameter", "stopwatch"]),
                          min_size=1, max_size=4))
    variables = tuple(Variable(f"v{i}", k) for i, k in enumerate(kinds))
    names = [v.name for v in variables]
    assignable = [v.name for v in variables if v.kind != "parameter"]
    free_rate = [v.name for v in variables if v.kind in ("analog", "stopwatch")]

    def expr(over=names):
        coeffs = draw(st.dictionaries(st.sampled_from(over), FRACTIONS, max_size=3)) if over else {}
        return LinExpr.of(coeffs, draw(FRACTIONS))

    def cons(over=names, n=3):
        return tuple(Constraint(expr(over), draw(st.sampled_from(["<", "<=", "=", ">=", ">"])))
                     for _ in range(draw(st.integers(0, n))))

    n_aut = draw(st.integers(1, 2))
    labels = ["a", "b"]
    automata = []
    for ai in range(n_aut):
        synclabs = tuple(draw(st.lists(st.sampled_from(labels), unique=True, max_size=2)))
        n_loc = draw(st.integers(1, 3))
        locs = []
        for li in range(n_loc):
            trans = []
            for _ in range(draw(st.integers(0, 2))):
                resets = tuple(Reset(v, expr()) for v in draw(st.lists(st.sampled_from(assignable), unique=True,
                                                                      max_size=2))) if assignable else ()
                label = draw(st.sampled_from((None,) + synclabs))
                trans.append(Transition(f"L{draw(st.integers(0, n_loc - 1))}", cons(), label, resets))
            locs.append(Location(f"L{li}", cons(), cons(free_rate, 2) if free_rate else (), tuple(trans)))
        automata.append(Automaton(f"A{ai}", synclabs, tuple(locs), "L0", cons()))

    def region():
        ds = []
        for _ in range(draw(st.integers(0, 2))):
            located = tuple((a.name, draw(st.sampled_from(a.location_names)))
                            for a in automata if len(a.locations) > 1 and draw(st.booleans()))
            ds.append(RegionDisjunct(located, cons()))
        return Region(tuple(ds))

    initial = region()
    if not initial.disjuncts:
        initial = Region((RegionDisjunct(),))
    return System(variables, tuple(automata), initial, region())


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(systems())
def test_round_trip_generated(system):
    assert system.validate() == []
    text = write_hytech(system)
    assert read_hytech(text, "w.hy") == system
