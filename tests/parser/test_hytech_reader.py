"""The HyTech reader: the paper's Fig. 8, the accepted subset, and exact diagnostics."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gnc.diagnostics import GncError
from gnc.ir.automaton import Constraint, LinExpr, constraint
from gnc.parser.hytech import read_hytech, read_hytech_file

DATA = Path(__file__).resolve().parents[1] / "data"
FIG8 = DATA / "fig8.hy"


def errors(text: str) -> list[tuple[str, int, int]]:
    with pytest.raises(GncError) as info:
        read_hytech(text, "t.hy")
    return [(d.code, d.span.line if d.span else 0, d.span.col if d.span else 0) for d in info.value.diagnostics]


def codes(text: str) -> list[str]:
    return [c for c, _, _ in errors(text)]


HEAD = "var x, y: analog; c: clock; a: parameter;\n"
TAIL = "\nvar i, b: region;\ni := loc[A] = L0 & x = 0;\nb := loc[A] = L1;\nif empty(reach forward from i endreach & b) then prints \"ok\"; endif;\n"


def model(body: str) -> str:
    return HEAD + "automaton A\nsynclabs: go;\ninitially L0 & x = 0;\n" + body + "\nend" + TAIL


def test_fig8_structure():
    s = read_hytech_file(str(FIG8))
    assert s.names == ("x", "y", "s", "alpha", "beta")
    assert s.parameters == ("alpha", "beta")
    assert [a.name for a in s.automata] == ["health", "goals"]
    goals = s.automaton("goals")
    assert goals.location_names == ("GetToC1", "GetToP1", "GetToP2", "Success", "Safing")
    assert goals.synclabs == ("Fair", "Poor")
    c1 = goals.location("GetToC1")
    # dx in [1/10, 1], dy = 0
    assert c1.rates == (constraint("x", ">=", Fraction(1, 10)), constraint("x", "<=", 1), constraint("y", "=", 0))
    assert c1.transitions[0].guard == (constraint("x", ">=", 6), constraint("s", ">=", "alpha"),
                                       constraint("s", "<", "beta"))
    assert [t.label for t in c1.transitions] == [None, None, "Poor"]
    assert s.automaton("health").initial_constraints == (constraint("s", "=", 1),)
    # four unsafe regions; the third (not GOOD) expands to FAIR | POOR
    locs = [dict(d.locations) for d in s.unsafe.disjuncts]
    assert locs == [
        {"goals": "Safing", "health": "GOOD"},
        {"goals": "GetToC1", "health": "POOR"},
        {"goals": "GetToP1", "health": "FAIR"},
        {"goals": "GetToP1", "health": "POOR"},
        {"goals": "GetToP2", "health": "POOR"},
    ]
    (init,) = s.initial.disjuncts
    assert dict(init.locations) == {"goals": "GetToC1", "health": "GOOD"}
    assert set(init.constraints) == {constraint("x", "=", 0), constraint("y", "=", 0), constraint("s", "=", 1)}


def test_spans_point_at_the_source():
    s = read_hytech_file(str(FIG8))
    t = s.automaton("goals").location("GetToC1").transitions[2]
    line = FIG8.read_text().splitlines()[t.span.line - 1]
    assert "sync Poor goto Safing" in line
    assert line[t.label_span.col - 1:t.label_span.end_col - 1] == "Poor"


def test_arithmetic_forms():
    s = read_hytech(model("loc L0: while 2x + 1/10y - 0.5c <= 3a & 0 <= x <= 5 wait {dx in [1, 2]}\n"
                          "  when 3*(x - y)/2 >= -1 sync go do {x' = 2x + 1, y' = y} goto L1;\n"
                          "loc L1: while True wait {}"), "t.hy")
    l0 = s.automaton("A").location("L0")
    assert l0.invariant[0] == Constraint(LinExpr.of({"x": 2, "y": Fraction(1, 10), "c": Fraction(-1, 2), "a": -3}),
                                         "<=")
    assert l0.invariant[1:] == (constraint(0, "<=", "x"), constraint("x", "<=", 5))
    t = l0.transitions[0]
    assert t.guard == (Constraint(LinExpr.of({"x": Fraction(3, 2), "y": Fraction(-3, 2)}, 1), ">="),)
    assert [(r.var, r.expr) for r in t.resets] == [("x", LinExpr.of({"x": 2}, 1)), ("y", LinExpr.var("y"))]


def test_open_rate_intervals_are_strict():
    s = read_hytech(model("loc L0: while True wait {dx in (0, 1], dy in [1, 2)}\nloc L1: while True wait {}"), "t.hy")
    assert [c.rel for c in s.automaton("A").location("L0").rates] == [">", "<=", ">=", "<"]


@pytest.mark.parametrize(
    "body, expected",
    [
        ("loc L0: while z <= 1 wait {}\nloc L1: wait {}", [("HY101", 5, 15)]),
        ("loc L0: while x <= 1 wait {}\n  when True goto L9;\nloc L1: wait {}", [("HY102", 6, 18)]),
        ("loc L0: while x <= 1 wait {}\n  when True sync stop goto L1;\nloc L1: wait {}", [("HY103", 6, 18)]),
        ("loc L0: while x*y <= 1 wait {}\nloc L1: wait {}", [("HY104", 5, 15)]),
        ("loc L0: while x <= 1/0 wait {}\nloc L1: wait {}", [("HY113", 5, 22)]),
        ("loc L0: while x == 1 wait {}\nloc L1: wait {}", [("HY010", 5, 17)]),
        ("loc L0: while x <= 1 | y <= 2 wait {}\nloc L1: wait {}", [("HY119", 5, 15)]),
        ("loc L0: while True wait {dc = 2}\nloc L1: wait {}", [("HY106", 5, 26)]),
        ("loc L0: while True wait {}\n  when True do {a' = 1} goto L1;\nloc L1: wait {}", [("HY107", 6, 17)]),
        ("loc L0: while True wait {}\n  when True do {x' >= 1} goto L1;\nloc L1: wait {}", [("HY116", 6, 17)]),
        ("loc L0: while True wait {x = 1}\nloc L1: wait {}", [("HY109", 5, 26)]),
    ],
)
def test_semantic_errors(body, expected):
    assert errors(model(body)) == expected


def test_all_errors_are_collected():
    text = model("loc L0: while z <= 1 & x*y <= 2 wait {}\n  when True sync stop goto L7;\nloc L1: wait {}")
    assert sorted(codes(text)) == ["HY101", "HY102", "HY103", "HY104"]


def test_did_you_mean():
    with pytest.raises(GncError) as info:
        read_hytech(model("loc L0: while xx <= 1 wait {}\nloc L1: wait {}"), "t.hy")
    assert info.value.diagnostics[0].help == "did you mean 'x'?"


@pytest.mark.parametrize(
    "text, expected",
    [
        ("var x: analog;\nautomaton A\ninitially L & x = 0\nloc L: wait {}\nend\n", ("HY001", 4, 1)),
        ("var x: analog;\nautomaton A\ninitially L;\nloc L: wait {", ("HY003", 4, 14)),
        ("var x: analog; $", ("HY002", 1, 16)),
        ("var x: flux;\n", ("HY118", 1, 8)),
    ],
)
def test_syntax_errors(text, expected):
    assert errors(text)[0] == expected


def test_region_errors_and_missing_question():
    base = HEAD + "automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nloc L1: wait {}\nend\n"
    assert codes(base) == ["HY111"]
    assert codes(base + "var r: region;\nr := loc[B] = L0;\n") == ["HY108"]
    assert codes(base + "var r: region;\nr := loc[A] = L5;\n") == ["HY102"]
    assert codes(base + "r := loc[A] = L0;\n") == ["HY110"]
    assert codes(base + "var r: region;\nr := loc[A] = L0;\n") == ["HY111"]
    assert codes(base + "var r: region;\nif empty(reach forward from q endreach & r) then endif;\n") == ["HY110",
                                                                                                       "HY110"]


def test_negated_location_atoms_and_constraints():
    base = HEAD + "automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nloc L1: wait {}\nloc L2: wait {}\nend\n"
    s = read_hytech(base + "var i, b: region;\ni := loc[A] = L0;\nb := ~(loc[A] = L0 | x > 1);\n"
                    "if empty(reach forward from i endreach & b) then endif;\n", "t.hy")
    assert [(d.locations, d.constraints) for d in s.unsafe.disjuncts] == [
        ((("A", "L1"),), (constraint("x", "<=", 1),)),
        ((("A", "L2"),), (constraint("x", "<=", 1),)),
    ]


def test_hide_print_and_trace_are_accepted():
    s = read_hytech(HEAD + "automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nend\n"
                    "var i, r: region;\ni := loc[A] = L0;\nr := reach forward from i endreach;\n"
                    "print omit all locations hide non_parameters in r & x >= 1 endhide;\n"
                    "print trace to i using r;\nprints \"done\";\n", "t.hy")
    assert s.unsafe.disjuncts[0].constraints == (constraint("x", ">=", 1),)


_GARBAGE = st.lists(st.sampled_from(list("abxyLA01/*+-<=>&|~()[]{}:;,' \n") + [
    "var ", "loc ", "when ", "goto ", "sync ", "automaton ", "end ", "wait ", "while ", "reach forward from ",
    "endreach", "empty(", "region", "analog", "True"]), max_size=60).map("".join)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_GARBAGE)
def test_never_a_traceback_on_garbage(text):
    try:
        read_hytech(text, "f.hy")
    except GncError as exc:
        assert exc.diagnostics and all(d.code.startswith("HY") for d in exc.diagnostics)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 3000), st.integers(0, 3000), st.text(max_size=3))
def test_never_a_traceback_on_mutated_fig8(cut, length, insert):
    text = FIG8.read_text()
    mutated = text[:cut] + insert + text[cut + length % 40:]
    try:
        read_hytech(mutated, "f.hy")
    except GncError:
        pass


def test_grammar_fuzz_only_gnc_errors():
    from importlib import resources

    from hypothesis.extra.lark import from_lark
    from lark import Lark

    # from_lark needs the grammar object, which a parser loaded from lark's cache does not keep.
    grammar = resources.files("gnc.parser").joinpath("hytech.lark").read_text(encoding="utf-8")
    parser = Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=True)
    strategy = from_lark(parser, explicit={"WS": st.just(" "), "COMMENT": st.just("-- c\n")})

    @settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
    @given(strategy)
    def run(text):
        try:
            read_hytech(text, "f.hy")
        except GncError as exc:
            assert all(d.code.startswith("HY") for d in exc.diagnostics)

    run()


def test_unsupported_hytech_features_are_named():
    with pytest.raises(GncError) as info:
        read_hytech(model("loc L0: while True wait {}\n  when asap sync go goto L1;\nloc L1: wait {}"), "t.hy")
    assert info.value.diagnostics[0].code == "HY112" and "asap" in info.value.diagnostics[0].message
    with pytest.raises(GncError) as info:
        read_hytech(HEAD + "automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nend\n"
                    "var r, i: region;\ni := loc[A] = L0;\nr := hull(reach forward from i endreach);\n", "t.hy")
    assert info.value.diagnostics[0].code == "HY001" and "convex hulls" in info.value.diagnostics[0].help


def test_printing_the_whole_reach_set_asks_no_question():
    """`print omit all locations reached;` prints the reach set: it is not the question "is the
    reach set empty?" (which every model answers 'no', and gnc had reported 'unsafe (True)' at the
    initial state); the `if empty(reached & bad)` beside it is the question."""
    base = (HEAD + "automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nloc L1: wait {}\nend\n"
            "var i, r, b: region;\ni := loc[A] = L0;\nb := loc[A] = L1;\nr := reach forward from i endreach;\n")
    s = read_hytech(base + "print omit all locations r;\nif empty(r & b) then prints \"safe\"; endif;\n", "t.hy")
    assert [d.locations for d in s.unsafe.disjuncts] == [(("A", "L1"),)]
    # a print of the reach set alone is no question: HY111, pointing at the print
    assert errors(base + "print omit all locations r;\n") == [("HY111", 12, 26)]


def test_a_long_disjunction_reads_at_the_default_recursion_limit():
    """`bad := x = 1 | x = 2 | ...` nests as deep as it is long; read from Python (not through
    `gnc check`, which raises the limit for the whole command) it was HY004 'nested too deeply'."""
    import sys

    terms = " | ".join(f"loc[A] = L0 & x = {k}" for k in range(1, 2500))
    text = HEAD + ("automaton A\nsynclabs: ;\ninitially L0;\nloc L0: wait {}\nend\nvar i, b: region;\n"
                   f"i := loc[A] = L0 & x = 0;\nb := {terms};\n"
                   "if empty(reach forward from i endreach & b) then prints \"safe\"; endif;\n")
    before = sys.getrecursionlimit()
    sys.setrecursionlimit(1000)
    try:
        system = read_hytech(text, "t.hy")
        assert sys.getrecursionlimit() == 1000  # restored
    finally:
        sys.setrecursionlimit(before)
    assert len(system.unsafe.disjuncts) == 2499
