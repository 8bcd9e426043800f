"""Property tests of the front end: whatever the input, gnc answers with a diagnostic or a result.

* programs generated from the grammar (``hypothesis.extra.lark.from_lark``), whole files and goal
  declarations placed after a realistic prelude (so resolution and the Section IV checks run);
* random mutations of the shipped examples (tokens deleted, duplicated, swapped; truncation;
  garbage characters inserted);

never raise anything but :class:`GncError` (whose diagnostics must render as text and JSON), and
through the CLI never exit with anything but 0 or 2 (70 is an internal error, a bug).  Byte-level
damage (truncation, NUL, CRLF, a BOM, absurdly long numbers, random and invalid-UTF-8 bytes) of
the ``.gn`` and ``.hy`` examples, through every command including a bounded ``check``, gives only
0/1/2/3.  ``fmt``
round-trips: ``parse(fmt(x)) == parse(x)`` (equality ignores spans) and ``fmt(fmt(x)) == fmt(x)``.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.lark import from_lark

from gnc.diagnostics import GncError, render_all
from gnc.parser.goalnet import _parser, parse_text
from gnc.parser.printer import format_module
from gnc.pipeline import analyse_text

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.gn")) + sorted((ROOT / "examples" / "invalid").glob("*.gn"))
VALID = sorted((ROOT / "examples").glob("*.gn"))

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                          HealthCheck.filter_too_much])
GRAMMAR_SETTINGS = settings(SETTINGS, max_examples=15)  # drawing from the grammar is the slow part

# Names a generated program uses: some are declared by the prelude or the rover module, so that
# generated goals resolve often enough to reach the static checks.  None is a keyword.
NAMES = ["position", "camera", "gps_health", "ladar_health", "system_health", "GOOD", "FAIR", "POOR",
         "FAILED", "Health", "Pose", "c1", "p1", "x", "y", "s", "alpha", "rover", "A", "B", "C", "D"]
NUMBERS = ["0", "1", "2", "3", "6", "0.5", "0.3", "10", "1e1", "0.25"]

PRELUDE = """use rover
site c1 = (6, 0)
site p1 = (6, 4)
state camera : controllable real rate in [-1, 1] initially 0
state system_health : dependent Health =
    GOOD if gps_health == GOOD
    POOR otherwise
"""


def _explicit(start: str = "start") -> dict[str, st.SearchStrategy[str]]:
    """One strategy per terminal reachable from ``start``, every token padded with blanks so that
    adjacent tokens never lex as one; comments always end their line (an ignored COMMENT would
    swallow what follows)."""
    terminals, rules, ignore = _parser().grammar.compile([start], ())
    reachable = {sym.name for rule in rules for sym in rule.expansion} | set(ignore)
    out: dict[str, st.SearchStrategy[str]] = {}
    for terminal in _parser().terminals:
        if terminal.pattern.type == "str":
            out[terminal.name] = st.just(f" {terminal.pattern.value} ")
    out["NAME"] = st.sampled_from(NAMES).map(lambda s: f" {s} ")
    out["NUMBER"] = st.sampled_from(NUMBERS).map(lambda s: f" {s} ")
    out["COMPARE"] = st.sampled_from(["==", "!=", "<=", ">=", "<", ">"]).map(lambda s: f" {s} ")
    out["WS"] = st.sampled_from([" ", "\n", "\t", " \n    "])
    out["COMMENT"] = st.sampled_from(["# note\n", "#\n", "# a # b\n"])
    return {name: strategy for name, strategy in out.items() if name in reachable}


def programs() -> st.SearchStrategy[str]:
    return from_lark(_parser(), explicit=_explicit())


def goal_networks() -> st.SearchStrategy[str]:
    """The prelude, then up to five generated goal declarations and maybe a timing constraint."""
    goal = from_lark(_parser(), start="goal_decl", explicit=_explicit("goal_decl"))
    timing = from_lark(_parser(), start="timing_decl", explicit=_explicit("timing_decl"))
    return st.tuples(st.lists(goal, min_size=1, max_size=5), st.lists(timing, max_size=1)).map(
        lambda parts: PRELUDE + "\n".join(parts[0] + parts[1]) + "\n")


LEVEL_CONDS = ["system_health >= FAIR", "system_health == GOOD", "system_health <= FAIR", "gps_health >= POOR",
               "ladar_health in {FAIR, GOOD}", "gps_health >= FAIR and ladar_health >= FAIR"]
CONSTRAINTS = {
    "position": ["at c1", "at p1 within 0.5", "at (3, 1) tolerance 0.2", "where x <= 5", "where x >= 6 and y <= 1",
                 "on route", ""],
    "camera": ["at 1/2", "where camera <= 0", "where camera >= -1/2 and camera <= 1/2", ""],
    "system_health": [">= FAIR", "== GOOD", "in {POOR, FAIR}", ""],
}


@st.composite
def structured_networks(draw) -> str:
    """Goal networks of a realistic shape: a tree of goals over the prelude's variables, with
    random elaborations (then/with/parentheses), tactics with guards, during/before conditions,
    durations and timing constraints.  Most are valid; the rest exercise the Section IV checks."""
    count = draw(st.integers(2, 9))
    names = [f"G{i}" for i in range(count)]
    children: dict[str, list[str]] = {n: [] for n in names}
    for i in range(1, count):
        children[names[draw(st.integers(0, i - 1))]].append(names[i])

    def elab(items: list[str]) -> str:
        if len(items) == 1:
            return items[0]
        cut = draw(st.integers(1, len(items) - 1))
        op = draw(st.sampled_from([" then ", " with "]))
        left, right = elab(items[:cut]), elab(items[cut:])
        return f"({left}{op}{right})" if draw(st.booleans()) else f"{left}{op}{right}"

    decls = []
    for name in names:
        var = draw(st.sampled_from(sorted(CONSTRAINTS)))
        kind = draw(st.sampled_from(["maintain", "achieve"]))
        lines = [f"goal {name} : {kind} {var} {draw(st.sampled_from(CONSTRAINTS[var]))}".rstrip()]
        kids = children[name]
        if kids and draw(st.booleans()):
            for kid in kids:  # alternatives: one tactic per child
                guard = draw(st.sampled_from([""] + [f" when {c}" for c in LEVEL_CONDS]))
                lines.append(f"    tactic {kid}{guard}")
        elif kids:
            lines.append(f"    elaborates {elab(kids)}")
        for clause in ("during", "before"):
            if draw(st.integers(0, 3)) == 0:
                lines.append(f"    {clause} {draw(st.sampled_from(LEVEL_CONDS))}")
        if draw(st.integers(0, 3)) == 0:
            lo = draw(st.integers(0, 20))
            hi = draw(st.sampled_from(["inf", str(lo + draw(st.integers(0, 50)))]))
            lines.append(f"    duration [{lo}, {hi}]")
        decls.append("\n".join(lines))
    if draw(st.booleans()):
        a, b = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        lo = draw(st.integers(0, 30))
        decls.append(f"timing {draw(st.sampled_from(['start', 'end']))}({a}) -> "
                     f"{draw(st.sampled_from(['start', 'end']))}({b}) in [{lo}, {lo + draw(st.integers(0, 30))}]")
    return PRELUDE + "\n" + "\n\n".join(decls) + "\n"


def _front_end(text: str, file: str = "examples/fuzz.gn") -> None:
    """Parse, resolve and check; a GncError is a fine answer if its diagnostics render."""
    try:
        report = analyse_text(text, file)
    except GncError as exc:
        assert exc.diagnostics, "a GncError without diagnostics"
        rendered = render_all(exc.diagnostics, exc.sources)
        assert re.search(r"error\[GN\d{3}\]", rendered), rendered
        json.dumps([d.to_json() for d in exc.diagnostics])
        return
    # Accepted: nothing the file declares may have been dropped silently.
    from gnc.ir import ast

    module = parse_text(text, file)
    for decl in module.decls:
        if isinstance(decl, ast.GoalDecl):
            assert decl.name in report.network.goals, f"goal {decl.name} vanished"
        elif isinstance(decl, ast.SiteDecl):
            assert decl.name in report.network.sites, f"site {decl.name} vanished"
        elif isinstance(decl, ast.StateDecl):
            assert set(decl.names) <= set(report.network.states), f"state {decl.names} vanished"


def _cli(*argv: str) -> tuple[int, str, str]:
    from gnc.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(list(argv))
    return status, out.getvalue(), err.getvalue()


def _assert_round_trip(text: str) -> None:
    try:
        module = parse_text(text, "t.gn")
    except GncError:
        assume(False)  # not in the language (e.g. 'levels A > B' is grammatical but rejected)
        return
    formatted = format_module(module)
    again = parse_text(formatted, "t.gn")
    assert again == module, formatted
    assert format_module(again) == formatted


# ---- generated from the grammar ----------------------------------------------------------------


@GRAMMAR_SETTINGS
@given(programs())
def test_generated_programs_give_a_diagnostic_or_a_result(text):
    _front_end(text)


@GRAMMAR_SETTINGS
@given(goal_networks())
def test_generated_goal_networks_give_a_diagnostic_or_a_result(text):
    _front_end(text)


@GRAMMAR_SETTINGS
@given(programs())
def test_fmt_round_trips_on_generated_programs(text):
    _assert_round_trip(text)


@GRAMMAR_SETTINGS
@given(goal_networks())
def test_fmt_round_trips_on_generated_goal_networks(text):
    _assert_round_trip(text)


@settings(SETTINGS, max_examples=40)
@given(structured_networks())
def test_structured_goal_networks_give_a_diagnostic_or_a_result(text):
    _front_end(text)


@settings(SETTINGS, max_examples=60)
@given(structured_networks())
def test_fmt_round_trips_on_structured_goal_networks(text):
    _assert_round_trip(text)


def _schedule_invariants(report) -> None:
    """What the time points of a valid network must satisfy (docs/language.md, section 9)."""
    from gnc.ir import goalnet as ir

    sched, goals = report.schedule, report.network.goals

    def span(e) -> tuple[int, int]:
        match e:
            case ir.Ref(goal=g):
                return sched.start(g), sched.end(g)
            case ir.Seq(items=items):
                spans = [span(i) for i in items]
                for (_, end), (start, _) in zip(spans, spans[1:]):
                    assert end == start, "a sequence's items must meet"
                return spans[0][0], spans[-1][1]
            case ir.Par(items=items):
                spans = {span(i) for i in items}
                assert len(spans) == 1, "parallel items share their start and end"
                return spans.pop()
        raise TypeError(e)

    for name, goal in goals.items():
        start, end = sched.start(name), sched.end(name)
        assert start <= end, f"{name} ends before it starts"
        for tactic in goal.tactics:
            assert span(tactic.body) == (start, end), f"{name}'s tactic {tactic.index} has another interval"
        for child in goal.during:
            assert (sched.start(child), sched.end(child)) == (start, end)
        for child in goal.before:
            assert sched.end(child) == start and sched.start(child) <= start
        if goal.duration is not None and goal.duration[0] > 0:
            assert start < end, f"{name} has a positive minimum duration but no length"
    for root in report.network.roots:
        assert sched.start(root) == 0 and sched.end(root) == len(sched.classes) - 1
    for group in sched.groups:
        active = {n for n in goals if sched.start(n) <= group.start and group.end <= sched.end(n)}
        assert set(group.goals) == active, f"group {group.index}"


@settings(SETTINGS, max_examples=40)
@given(structured_networks())
def test_schedules_of_valid_structured_networks_respect_the_semantics(text):
    try:
        report = analyse_text(text, "examples/fuzz.gn")
    except GncError:
        assume(False)
        return
    _schedule_invariants(report)


@pytest.mark.parametrize("path", VALID, ids=[p.stem for p in VALID])
def test_schedules_of_the_examples_respect_the_semantics(path):
    _schedule_invariants(analyse_text(path.read_text(encoding="utf-8"), str(path)))


# ---- mutations of the examples -------------------------------------------------------------------

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|[0-9]+(?:\.[0-9]+)?|->|==|!=|<=|>=|\s+|#[^\n]*|.", re.DOTALL)
GARBAGE = st.text(alphabet=st.sampled_from(list("$@`'\"\\;?!~^%&|{}[]()<>=.,:-+*/#\t\n\r\x00\x7fé∀🚀")),
                  min_size=1, max_size=4)


@st.composite
def mutated_examples(draw) -> tuple[str, str]:
    path = draw(st.sampled_from(EXAMPLES))
    tokens = _TOKEN.findall(path.read_text(encoding="utf-8"))
    for _ in range(draw(st.integers(1, 3))):
        if not tokens:
            break
        i = draw(st.integers(0, len(tokens) - 1))
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "truncate", "garbage", "replace"]))
        if op == "delete":
            del tokens[i]
        elif op == "duplicate":
            tokens.insert(i, tokens[i])
        elif op == "swap" and i + 1 < len(tokens):
            tokens[i], tokens[i + 1] = tokens[i + 1], tokens[i]
        elif op == "truncate":
            tokens = tokens[:i]
        elif op == "garbage":
            tokens.insert(i, draw(GARBAGE))
        elif op == "replace":
            tokens[i] = draw(st.sampled_from(tokens))
    return path.name, "".join(tokens)


@SETTINGS
@given(mutated_examples())
def test_mutated_examples_give_a_diagnostic_or_a_result(case):
    _, text = case
    _front_end(text)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=mutated_examples())
def test_mutated_examples_through_the_cli_exit_0_or_2(case, tmp_path_factory):
    name, text = case
    path = tmp_path_factory.mktemp("mut") / name
    path.write_text(text, encoding="utf-8")
    for argv in (["check", str(path), "--static"], ["compile", str(path), "--target", "ir"],
                 ["compile", str(path), "--target", "hytech"], ["fmt", str(path)],
                 ["check", str(path), "--static", "--format", "json"]):
        status, out, err = _cli(*argv)
        assert status in (0, 2), (argv, err)
        assert "Traceback" not in err and "internal error" not in err
        if "--format" in argv:
            data = json.loads(out)
            assert set(data) >= {"valid", "time_points", "groups", "state_variables", "diagnostics"}


@SETTINGS
@given(mutated_examples())
def test_fmt_round_trips_on_mutated_examples(case):
    _assert_round_trip(case[1])


@pytest.mark.parametrize("path", VALID, ids=[p.stem for p in VALID])
def test_fmt_round_trips_on_the_examples(path):
    text = path.read_text(encoding="utf-8")
    module = parse_text(text, path.name)
    formatted = format_module(module)
    assert parse_text(formatted, path.name) == module
    assert format_module(parse_text(formatted, path.name)) == formatted
    assert formatted == text, f"{path.name} is not in canonical layout: run 'gnc fmt -i'"


# ---- byte-level mutations (any bytes a file may hold) ------------------------------------------

HYTECH_EXAMPLES = sorted((ROOT / "examples" / "hytech").glob("*.hy"))
LONG_DIGITS = st.sampled_from(["1" * 4400, "9" * 5000 + ".5", "0." + "0" * 4400 + "1", "1e999999999", "2E-99999999",
                               "1" * 1001, "3e1001"])


@st.composite
def byte_mutants(draw) -> tuple[str, bytes]:
    """An example (.gn or .hy) with byte-level damage: truncation, NUL, CRLF, a BOM, long digits,
    random bytes (invalid UTF-8 included), deleted ranges."""
    path = draw(st.sampled_from(EXAMPLES + HYTECH_EXAMPLES))
    data = bytearray(path.read_bytes())
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(data)))
        op = draw(st.sampled_from(["truncate", "nul", "crlf", "bom", "digits", "bytes", "delete"]))
        if op == "truncate":
            data = data[:i]
        elif op == "nul":
            data[i:i] = b"\x00"
        elif op == "crlf":
            data = bytearray(bytes(data).replace(b"\n", b"\r\n"))
        elif op == "bom":
            data[0:0] = b"\xef\xbb\xbf"
        elif op == "digits":
            # replace the number at or after i, or insert one
            match = re.compile(rb"[0-9]+(?:\.[0-9]+)?").search(bytes(data), i)
            digits = draw(LONG_DIGITS).encode()
            if match:
                data[match.start():match.end()] = digits
            else:
                data[i:i] = digits
        elif op == "bytes":
            data[i:i] = draw(st.binary(min_size=1, max_size=6))
        elif op == "delete":
            del data[i:i + draw(st.integers(1, 40))]
    return path.suffix, bytes(data)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(case=byte_mutants())
def test_byte_mutations_through_the_cli_give_only_verdicts_or_diagnostics(case, tmp_path_factory):
    suffix, data = case
    path = tmp_path_factory.mktemp("bytes") / f"mutant{suffix}"
    path.write_bytes(data)
    if suffix == ".hy":
        commands = [["check", str(path), "--timeout", "2", "--max-states", "2000"]]
    else:
        commands = [["check", str(path), "--static"], ["fmt", str(path)], ["compile", str(path), "--target", "hytech"],
                    ["check", str(path), "--timeout", "2", "--max-states", "2000"]]
    for argv in commands:
        status, out, err = _cli(*argv)
        assert status in (0, 1, 2, 3), (argv, err)
        assert "Traceback" not in err and "internal error" not in err, err
