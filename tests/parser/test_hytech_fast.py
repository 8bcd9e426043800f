"""The fast HyTech front end (``parser/hytech_fast.py``) against the LALR path (``hytech.lark``).

* every shipped and test model, generated automata (``tests/reach/automata_gen.py``) written as
  HyTech text with random layout, and a model using every construct of the grammar: both paths
  give equal IR, spans included;
* texts drawn from the grammar (``hypothesis.extra.lark``): whenever the fast parser accepts a text
  lark accepts it too with the same tree (spans included), and it accepts every text lark accepts
  except where lark's contextual lexer read a keyword as a name; the fast reader never returns a
  system for a text the LALR reader refuses;
* the fast path's keywords are the grammar's, and a valid model is read without importing lark.
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from gnc.backends.hytech_writer import write_hytech
from gnc.diagnostics import GncError, Span
from gnc.parser import hytech_fast
from gnc.parser.hytech import MAX_NESTING, _Node, _parser, _Reader, read_hytech, read_hytech_fast, read_hytech_lalr

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reach"))
from automata_gen import small_systems  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MODELS = sorted((ROOT / "examples" / "hytech").glob("*.hy")) + sorted((ROOT / "tests" / "data").glob("*.hy"))


def assert_same(a, b, path: str = "system") -> None:
    """Equal, field by field, the fields left out of ``==`` (spans) included, and of equal types."""
    assert type(a) is type(b), f"{path}: {type(a).__name__} != {type(b).__name__}"
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), f"{path}: {len(a)} != {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def same_reading(text: str, file: str = "t.hy"):
    """Read ``text`` both ways; the fast reader's system (``None``: it left the text to LALR)."""
    fast = read_hytech_fast(text, file)
    try:
        reference = read_hytech_lalr(text, file)
    except GncError:
        assert fast is None, "the fast reader accepted a text the LALR reader refuses"
        return None
    if fast is not None:
        assert_same(fast, reference)
    return fast


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_every_model_reads_the_same_both_ways(path):
    text = path.read_text(encoding="utf-8")
    assert same_reading(text, path.name) is not None
    assert read_hytech(text, path.name) == read_hytech_lalr(text, path.name)


EVERY_CONSTRUCT = """-- every construct of hytech.lark
var x, y: analog; c: clock; a, b: parameter;
k: discrete;
automaton A
synclabs: go, stop;
initially L0 & x = 0 & (y >= 0);
synclabs: ;
loc L0: while 2x + 1/10y - 0.5c <= 3a & 0 <= x <= 5 & ((y <= 4)) wait {dx in (0, 1], dy in [-1, (2)), dc = 1}
  when 3*(x - y)/2 >= -1 & -x <= -(-2) sync go do {x' = 2x + 1, y' = y, k' = k + 1} goto L1;
  when x >= a do {} goto L0;
  when True sync stop goto L2;
loc L1: while True wait {}
  when False goto L0;
loc L2: wait {dx = 0, dy = 0}
loc L3:
end
automaton B synclabs: go; initially M0; loc M0: wait {} when True sync go goto M0; end
var i, r, q: region;
i := loc[A] = L0 & loc[B] = M0 & x = 0 & y = 0 & a >= 0 & b >= a;
r := (loc[A] = L1 | loc[A] = L2 & ~(x > 1 & y < 1)) & ~(loc[A] = L0);
q := reach forward from i endreach;
if empty(reach forward from i endreach & r) then prints "safe"; else prints "unsafe";
  if empty(q & r) then print omit all locations hide non_parameters in q & r endhide; endif
endif;
print omit variables hide x, y in q & r endhide;
print trace to r using q;
print q & (loc[A] = L1);
"""


def test_every_construct_reads_the_same_both_ways():
    system = same_reading(EVERY_CONSTRUCT)
    assert system is not None and len(system.unsafe.disjuncts) > 1
    for variant in (EVERY_CONSTRUCT.replace("\n", "\r\n"), EVERY_CONSTRUCT.replace(" ", "\t"),
                    EVERY_CONSTRUCT.replace(";", " ; -- note\n")):
        assert same_reading(variant) is not None


# Separators the layout property puts between tokens of the written text
SEPARATORS = st.sampled_from([" ", "  ", "\n", "\t", " -- a note\n", "\r\n  ", " \n\n"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_systems(), st.lists(SEPARATORS, min_size=1, max_size=8), st.booleans())
def test_generated_automata_read_the_same_both_ways(system, separators, parenthesise):
    # no separator inside a string or a comment
    text = re.sub(r"--[^\n]*", "", re.sub(r'"[^"\n]*"', '"message"', write_hytech(system)))
    pieces = text.split(" ")
    text = "".join(p + separators[i % len(separators)] for i, p in enumerate(pieces[:-1])) + pieces[-1]
    if parenthesise:  # parentheses move the spans of the enclosing nodes, not the node's own
        text = re.sub(r"(?<![A-Za-z0-9_.])([0-9]+(?:\.[0-9]+)?)", r"(\1)", text)
    fast = same_reading(text)
    assert fast is not None  # the writer's text is always in the fast path's subset


def test_parenthesised_operands_keep_lark_spans():
    body = ("var x, y: analog;\nautomaton A\nsynclabs: ;\ninitially L0 & (x) = 0;\n"
            "loc L0: while ((x + 1)) * 2 <= (y) & -(x) <= 3 wait {dx in [((1)), 2)}\n"
            "  when (x) >= 1 do {x' = (0)} goto L0;\nend\nvar i, b: region;\ni := loc[A] = L0 & x = 0;\n"
            "b := (loc[A] = L0) & ((x >= 2));\nif empty(reach forward from (i) endreach & (b)) then endif;\n")
    assert same_reading(body) is not None


# ---- the grammar's texts --------------------------------------------------------------------

NAMES = ["x", "y", "c", "a", "A", "B", "L0", "L1", "go", "i", "r", "dx", "analog", "clock", "region",
         "parameter", "asap"]
KEYWORD_NAMES = ["in", "to", "loc", "end", "all", "forward", "when", "True"]  # lark reads some as names

_EXPR_RULES = {"number", "name", "primed", "add", "sub", "mul", "div", "mul_name", "neg_", "relation",
               "true", "false", "and_", "or_", "not_", "loc_atom", "reach", "hide", "empty"}


def _grammar_texts():
    from hypothesis.extra.lark import from_lark

    parser = _parser()
    explicit = {t.name: st.just(f" {t.pattern.value} ") for t in parser.terminals if t.pattern.type == "str"}
    explicit.update(
        NAME=st.sampled_from(NAMES * 4 + KEYWORD_NAMES).map(lambda s: f" {s} "),
        PNAME=st.sampled_from(["x'", "y'", "c'", "to'"]).map(lambda s: f" {s} "),
        NUMBER=st.sampled_from(["0", "1", "2", "10", "0.5", "1.25", "007"]).map(lambda s: f" {s} "),
        STRING=st.just(' "s" '),
        REL=st.sampled_from(["<=", ">=", "==", "<", ">", "="]).map(lambda s: f" {s} "),
        DIRECTION=st.sampled_from([" forward ", " backward "]),
        WS=st.sampled_from([" ", "\n", "\t "]),
        COMMENT=st.just("-- c\n"),
    )
    return from_lark(parser, explicit=explicit)


def _normal(node, reader: _Reader):
    """A tree of either front end as comparable values: expressions as the reader's nodes (lark's
    converted), statement nodes as (rule, span, children), tokens as (type, text, span)."""
    if node is None or isinstance(node, _Node):
        return node
    if isinstance(node, str):
        return (node.type, str(node), Span.from_meta(reader.file, node))
    if node.data in _EXPR_RULES:
        return reader.expr(node)
    return (node.data, Span.from_meta(reader.file, node.meta), [_normal(c, reader) for c in node.children])


def _lark_tree(text: str):
    from lark.exceptions import LarkError

    try:
        return _parser().parse(text)
    except (LarkError, RecursionError):
        return None


def _keyword_read_as_name(tree) -> bool:
    from lark import Token

    return any(t.type in ("NAME", "PNAME") and t.rstrip("'") in hytech_fast.KEYWORDS
               for t in tree.scan_values(lambda v: isinstance(v, Token)))


def test_grammar_texts_parse_the_same_both_ways():
    seen = {"both": 0, "lark only": 0, "neither": 0}

    @settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
    @given(_grammar_texts())
    # found by this property: the fast parser's rate-interval brackets had no span
    @example(" automaton  x  synclabs  :  ;  loc  x  :  wait  {  x  in  [  0  ,  0  ]  }  end ")
    def run(text):
        lark_tree = _lark_tree(text)
        fast_tree = hytech_fast.parse(text, "f.hy")
        if fast_tree is not None:
            assert lark_tree is not None, "the fast parser accepted a text lark refuses"
            assert _normal(fast_tree, _Reader("f.hy")) == _normal(lark_tree, _Reader("f.hy"))
            seen["both"] += 1
        elif lark_tree is not None:
            assert _keyword_read_as_name(lark_tree), "the fast parser refused a text lark accepts"
            seen["lark only"] += 1
        else:
            seen["neither"] += 1
        same_reading(text, "f.hy")

    run()
    assert seen["both"] > 10, seen  # the property compared trees, not only refusals


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 3000), st.integers(0, 40), st.sampled_from(["", " ", "(", ")", "x", "1", ";", "--", "'",
                                                                  "loc", "&", "|", "~", "-", "=", "\n", "$"]))
def test_mutated_models_read_the_same_both_ways(cut, length, insert):
    text = EVERY_CONSTRUCT
    same_reading(text[:cut] + insert + text[cut + length:], "m.hy")


def test_keywords_are_the_grammars():
    words = {t.pattern.value for t in _parser().terminals
             if t.pattern.type == "str" and re.fullmatch(r"[A-Za-z_]+", t.pattern.value)}
    words |= {"forward", "backward"}  # DIRECTION is a regex terminal
    assert words == hytech_fast.KEYWORDS


def test_deep_expressions_are_left_to_lark():
    deep = " + ".join(["x"] * (hytech_fast.MAX_FAST_DEPTH + 10))
    text = EVERY_CONSTRUCT.replace("print q & (loc[A] = L1);", f"r := x <= {deep};")
    assert hytech_fast.parse(text, "d.hy") is None
    assert _outcome(read_hytech, text) == _outcome(read_hytech_lalr, text)
    assert hytech_fast.MAX_FAST_DEPTH + 2 * hytech_fast.MAX_FAST_IFS + 10 < MAX_NESTING


def _outcome(read, text: str):
    try:
        return read(text, "d.hy")
    except GncError as exc:
        return exc.diagnostics


def test_a_valid_model_is_read_without_lark():
    code = ("import sys\nfrom gnc.parser.hytech import read_hytech_file\n"
            f"read_hytech_file({str(ROOT / 'examples' / 'hytech' / 'fig8.hy')!r})\n"
            "assert 'lark' not in sys.modules, 'lark imported'\n"
            "from gnc.parser.hytech import read_hytech\n"
            "try:\n    read_hytech('var x: analog; $', 'bad.hy')\nexcept Exception as e:\n    print(type(e).__name__)\n"
            "assert 'lark' in sys.modules\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "GncError"
