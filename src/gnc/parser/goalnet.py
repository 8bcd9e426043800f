"""Text to surface AST for ``.gn`` files (:mod:`gnc.ir.ast`), with every syntax error collected.

The grammar (``goalnet.lark``, shipped with the package) is LALR(1) with positions on.  After
a syntax error the offending declaration is blanked out (newlines kept, so positions stay
true) and the file is parsed again, so one run reports the first error of every broken
declaration instead of stopping at the first one.
"""

from __future__ import annotations

import re
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

from lark import Lark, Token, Transformer_NonRecursive, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from gnc.diagnostics import Diagnostic, DiagnosticBag, GncError, Span
from gnc.ir import ast
from gnc.parser.literals import MAX_DIGITS, MAX_EXPONENT, LiteralError, exact_number

MAX_SYNTAX_ERRORS = 50
DECL_KEYWORDS = ("use", "type", "const", "site", "sensor", "state", "goal", "timing", "verify", "inject")
_DECL_START = re.compile(r"^[ \t]*(?:%s)\b" % "|".join(DECL_KEYWORDS), re.MULTILINE)

_READABLE = {
    "NAME": "a name",
    "NUMBER": "a number",
    "COMPARE": "a comparison (==, !=, <, <=, >, >=)",
    "$END": "end of file",
}


@lru_cache(maxsize=1)
def grammar_text() -> str:
    return (Path(__file__).parent / "goalnet.lark").read_text(encoding="utf-8")  # not importlib.resources: 10 ms at start-up


@lru_cache(maxsize=1)
def _parser() -> Lark:
    from gnc.parser.tables import lalr

    return lalr("goalnet", grammar_text(), lexer="basic", strict=True, propagate_positions=True,
                maybe_placeholders=False)


def parse_text(text: str, file: str = "<input>") -> ast.Module:
    """Parse ``.gn`` source text; raise :class:`GncError` with every syntax error found."""
    bag = DiagnosticBag()
    tree = None
    current = text
    for _ in range(MAX_SYNTAX_ERRORS):
        try:
            tree = _parser().parse(current)
            break
        except UnexpectedInput as exc:
            bag.add(_syntax_diagnostic(exc, file, current))
            blanked = _blank_declaration(current, exc)
            if blanked == current:
                break
            current = blanked
    bag.raise_if_errors()
    _check_depth(tree, file)
    builder = _Builder(file, bag)
    try:
        decls = builder.transform(tree)
    except VisitError as exc:  # a bug in the builder, not bad input: let the CLI report it
        raise exc.orig_exc from exc
    bag.raise_if_errors()
    return ast.Module(file, tuple(decls), tuple(_comments(text)))


MAX_NESTING = 200


def _check_depth(tree: Tree, file: str) -> None:
    """Refuse pathologically nested input (later passes recurse over expressions) with a diagnostic.

    Flat repetitions (``a then b then c``, ``x and y and z``) are made flat by the builder and do
    not count; arithmetic stays binary, so a sum of more than about 200 terms is refused.
    """
    flat = {"elab_seq", "elab_par", "cond_or", "cond_and"}
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_NESTING:
            span = Span.from_meta(file, node.meta)
            raise GncError(Diagnostic("GN005", f"nesting deeper than {MAX_NESTING} levels", span,
                                      help="split the expression or the elaboration into named parts"))
        for child in node.children:
            if isinstance(child, Tree):
                stack.append((child, depth + (0 if child.data == node.data and child.data in flat else 1)))


def _comments(text: str) -> list[ast.Comment]:
    out = []
    for lineno, line in enumerate(text.split("\n"), start=1):
        index = _comment_start(line)
        if index is not None:
            out.append(ast.Comment(line[index:].rstrip(" \t\r"), lineno, not line[:index].strip()))
    return out


def _comment_start(line: str) -> int | None:
    # '#' never occurs inside another token of the language, so the first one starts a comment.
    index = line.find("#")
    return None if index < 0 else index


def _offset_of(text: str, line: int, col: int) -> int:
    lines = text.split("\n")
    return sum(len(l) + 1 for l in lines[: line - 1]) + col - 1


def _blank_declaration(text: str, exc: UnexpectedInput) -> str:
    """Blank the declaration holding the error (keeping newlines), so parsing can resume.

    An unexpected declaration keyword means the declaration *before* it is unfinished.
    """
    token = getattr(exc, "token", None)
    line, col = getattr(exc, "line", None), getattr(exc, "column", None)
    if isinstance(exc, UnexpectedEOF) or (token is not None and token.type == "$END"):
        pos = len(text)
    elif isinstance(line, int) and line >= 1:
        pos = _offset_of(text, line, col if isinstance(col, int) and col > 0 else 1)
    else:
        return text
    starts = [m.start() for m in _DECL_START.finditer(text)]
    at_decl_start = any(text[s:pos].strip() == "" for s in starts if s <= pos) and bool(starts)
    if at_decl_start or pos >= len(text.rstrip()):
        begin = max([s for s in starts if s < pos and text[s:pos].strip()], default=0)
        end = pos
    else:
        begin = max([s for s in starts if s <= pos], default=0)
        end = min([s for s in starts if s > pos], default=len(text))
    if begin >= end or not text[begin:end].strip():
        return text
    middle = re.sub(r"[^\n]", " ", text[begin:end])
    return text[:begin] + middle + text[end:]


def _describe_expected(names) -> str:
    parser = _parser()
    readable = set()
    for name in names:
        if name in _READABLE:
            readable.add(_READABLE[name])
            continue
        try:
            pattern = parser.get_terminal(name).pattern
        except KeyError:
            readable.add(name)
            continue
        if pattern.type == "str":
            readable.add(f"'{pattern.value}'")
        else:
            readable.add(name.lower())
    items = sorted(readable, key=lambda s: (not s.startswith("'"), s))
    if len(items) > 10:
        items = items[:10] + ["..."]
    return ", ".join(items)


def _syntax_diagnostic(exc: UnexpectedInput, file: str, text: str) -> Diagnostic:
    if isinstance(exc, UnexpectedCharacters):
        char = text[exc.pos_in_stream] if exc.pos_in_stream < len(text) else ""
        span = Span.point(file, exc.line, exc.column)
        return Diagnostic("GN001", f"unexpected character {char!r}", span, label="not part of the language")
    if isinstance(exc, UnexpectedEOF) or (isinstance(exc, UnexpectedToken) and exc.token.type == "$END"):
        lines = text.rstrip().split("\n")
        line = len(lines)
        span = Span.point(file, line, len(lines[-1]) + 1)
        expected = _describe_expected(getattr(exc, "expected", ()) or ())
        return Diagnostic("GN003", "unexpected end of file", span, label=f"expected {expected}" if expected else None)
    assert isinstance(exc, UnexpectedToken)
    token: Token = exc.token
    expected = _describe_expected(exc.expected)
    if str(token) in DECL_KEYWORDS:
        # The declaration before this keyword is unfinished: point just after its last token.
        before = text[: token.start_pos].rstrip()
        line = before.count("\n") + 1
        col = len(before) - (before.rfind("\n") + 1) + 1
        span = Span.point(file, line, col)
        return Diagnostic("GN002", f"unfinished declaration before '{token}' (line {token.line})", span,
                          label=f"expected {expected}")
    span = Span(file, token.line, token.column, token.end_line or token.line,
                token.end_column or token.column + max(1, len(str(token))))
    hint = None
    if str(token) == "=" and "COMPARE" in exc.expected:
        hint = "to compare, write '=='"
    elif token.type == "NAME" and str(token) in {"elaborate", "tactics", "maintains", "achieves"}:
        hint = "keywords are: elaborates, tactic, maintain, achieve"
    return Diagnostic("GN002", f"unexpected {_token_text(token)}", span, label=f"expected {expected}", help=hint)


def _token_text(token: Token) -> str:
    text = str(token) if len(token) <= 40 else str(token)[:40] + "..."
    if token.type == "NAME":
        return f"name '{text}'"
    if token.type == "NUMBER":
        return f"number {text}"
    return f"'{text}'"


def number(text: str) -> Fraction:
    """An exact rational from a decimal literal ('0.3' is 3/10, '1e-2' is 1/100).

    Bounded (:mod:`gnc.parser.literals`): raises :class:`LiteralError` for an absurd literal."""
    return exact_number(text)


class _Builder(Transformer_NonRecursive):
    """Lark tree -> :mod:`gnc.ir.ast`.  Positions come from ``meta`` (rules) and tokens."""

    def __init__(self, file: str, bag: DiagnosticBag):
        super().__init__()
        self.file = file
        self.bag = bag

    def _span(self, meta) -> Span | None:
        return Span.from_meta(self.file, meta)

    def _tok(self, token: Token) -> Span:
        return Span(self.file, token.line, token.column, token.end_line, token.end_column)

    # ---- top level -------------------------------------------------------------
    def start(self, children):
        return list(children)

    def _keyword(self, children):
        return children[0]

    category = goal_kind = fail_action = tp_kind = _keyword

    @v_args(meta=True)
    def use_decl(self, meta, children):
        return ast.Use(children[0], span=self._span(meta))

    @v_args(meta=True)
    def dotted_name(self, meta, children):
        return ast.Name(tuple(str(c) for c in children), span=self._span(meta))

    @v_args(meta=True)
    def type_decl(self, meta, children):
        name, body = children
        return ast.TypeDecl(str(name), body, span=self._span(meta), name_span=self._tok(name))

    @v_args(meta=True)
    def levels_type(self, meta, children):
        levels = [children[0]]
        for op, name in zip(children[1::2], children[2::2]):
            if str(op) != "<":
                self.bag.error("GN004", f"levels are listed lowest first, separated by '<' (found '{op}')",
                               self._tok(op))
            levels.append(name)
        return ast.LevelsType(tuple(str(n) for n in levels), span=self._span(meta))

    @v_args(meta=True)
    def vector_type(self, meta, children):
        return ast.VectorType(tuple(str(c) for c in children), span=self._span(meta))

    @v_args(meta=True)
    def real_type(self, meta, children):
        return ast.RealType(span=self._span(meta))

    @v_args(meta=True)
    def named_type(self, meta, children):
        return ast.NamedType(children[0], span=self._span(meta))

    @v_args(meta=True)
    def const_decl(self, meta, children):
        name, value = children
        return ast.ConstDecl(str(name), value, span=self._span(meta), name_span=self._tok(name))

    @v_args(meta=True)
    def site_decl(self, meta, children):
        name, value = children
        return ast.SiteDecl(str(name), value, span=self._span(meta), name_span=self._tok(name))

    @v_args(meta=True)
    def sensor_decl(self, meta, children):
        name, kind, *rest = children
        args = rest[0] if rest else ()
        return ast.SensorDecl(str(name), str(kind), tuple(args), span=self._span(meta), name_span=self._tok(name))

    def arg_list(self, children):
        return [c for c in children if c is not None]

    @v_args(meta=True)
    def arg(self, meta, children):
        name, value = children
        return ast.Arg(str(name), value, span=self._span(meta))

    # ---- states ----------------------------------------------------------------
    @v_args(meta=True)
    def state_decl(self, meta, children):
        names: list[Token] = []
        index = 0
        while isinstance(children[index], Token) and children[index].type == "NAME":
            names.append(children[index])
            index += 1
        category = str(children[index])
        type_ref = children[index + 1]
        clauses, rule = [], None
        for item in children[index + 2:]:
            if isinstance(item, ast.StateClause):
                clauses.append(item)
            else:
                rule = item
        return ast.StateDecl(tuple(str(n) for n in names), category, type_ref, tuple(clauses), rule,
                             span=self._span(meta), name_spans=tuple(self._tok(n) for n in names))

    def _clause(kind):  # noqa: N805 - a small factory used in the class body
        @v_args(meta=True)
        def build(self, meta, children):
            return ast.StateClause(kind, children[0], span=self._span(meta))

        return build

    speed_clause = _clause("speed")
    rate_clause = _clause("rate")
    estimated_clause = _clause("estimated")
    controlled_clause = _clause("controlled")
    initially_clause = _clause("initially")
    del _clause

    @v_args(meta=True)
    def call(self, meta, children):
        func, *rest = children
        return ast.Call(func, tuple(rest[0]) if rest else (), span=self._span(meta))

    def call_args(self, children):
        return [c for c in children if c is not None]

    @v_args(meta=True)
    def dependent_rule(self, meta, children):
        if len(children) == 1 and not isinstance(children[0], ast.RuleCase):
            return children[0]
        return ast.RuleTable(tuple(children), span=self._span(meta))

    @v_args(meta=True)
    def rule_case(self, meta, children):
        level, cond = children
        return ast.RuleCase(str(level), cond, span=self._span(meta))

    @v_args(meta=True)
    def default_case(self, meta, children):
        return ast.RuleCase(str(children[0]), None, span=self._span(meta))

    # ---- goals -----------------------------------------------------------------
    @v_args(meta=True)
    def goal_decl(self, meta, children):
        name, kind, state, *rest = children
        constraint = None
        clauses = []
        for item in rest:
            if isinstance(item, (ast.AtConstraint, ast.OnRoute, ast.InLevels, ast.LevelCmp, ast.Where)):
                constraint = item
            else:
                clauses.append(item)
        return ast.GoalDecl(str(name), str(kind), str(state), constraint, tuple(clauses),
                            span=self._span(meta), name_span=self._tok(name), state_span=self._tok(state))

    @v_args(meta=True)
    def at_constraint(self, meta, children):
        target, within, tolerance = children[0], None, None
        for item in children[1:]:
            if item[0] == "within":
                within = item[1]
            else:
                tolerance = item[1]
        return ast.AtConstraint(target, within, tolerance, span=self._span(meta))

    def within(self, children):
        return ("within", children[0])

    def tolerance(self, children):
        return ("tolerance", children[0])

    @v_args(meta=True)
    def on_route(self, meta, children):
        return ast.OnRoute(span=self._span(meta))

    @v_args(meta=True)
    def in_levels(self, meta, children):
        return ast.InLevels(tuple(str(c) for c in children), span=self._span(meta))

    @v_args(meta=True)
    def level_cmp(self, meta, children):
        op, level = children
        return ast.LevelCmp(str(op), str(level), span=self._span(meta))

    @v_args(meta=True)
    def where_constraint(self, meta, children):
        return ast.Where(children[0], span=self._span(meta))

    @v_args(meta=True)
    def elaborates_clause(self, meta, children):
        return ast.Elaborates(children[0], span=self._span(meta))

    @v_args(meta=True)
    def tactic_clause(self, meta, children):
        body = children[0]
        guard = children[1] if len(children) > 1 else None
        return ast.TacticClause(body, guard, span=self._span(meta))

    def guard(self, children):
        return children[0]

    @v_args(meta=True)
    def during_clause(self, meta, children):
        return ast.During(children[0], span=self._span(meta))

    @v_args(meta=True)
    def before_clause(self, meta, children):
        return ast.Before(children[0], span=self._span(meta))

    @v_args(meta=True)
    def duration_clause(self, meta, children):
        return ast.Duration(children[0], span=self._span(meta))

    @v_args(meta=True)
    def on_fail_clause(self, meta, children):
        return ast.OnFail(str(children[0]), span=self._span(meta))

    @v_args(meta=True)
    def elab_seq(self, meta, children):
        left, right = children
        items = (left.items if isinstance(left, ast.ESeq) else (left,)) + (right,)
        return ast.ESeq(items, span=self._span(meta))

    @v_args(meta=True)
    def elab_par(self, meta, children):
        left, right = children
        items = (left.items if isinstance(left, ast.EPar) else (left,)) + (right,)
        return ast.EPar(items, span=self._span(meta))

    @v_args(meta=True)
    def elab_ref(self, meta, children):
        return ast.ERef(str(children[0]), span=self._span(meta))

    @v_args(meta=True)
    def inject_decl(self, meta, children):
        call, at = children
        return ast.InjectDecl(call, at, span=self._span(meta))

    # ---- timing ----------------------------------------------------------------
    @v_args(meta=True)
    def timing_decl(self, meta, children):
        source, target, interval = children
        return ast.TimingDecl(source, target, interval, span=self._span(meta))

    @v_args(meta=True)
    def time_point(self, meta, children):
        kind, goal = children
        return ast.TimePointRef(str(kind), str(goal), span=self._span(meta))

    # ---- verify ----------------------------------------------------------------
    @v_args(meta=True)
    def verify_decl(self, meta, children):
        return ast.VerifyDecl(tuple(children), span=self._span(meta))

    @v_args(meta=True)
    def param_item(self, meta, children):
        names = [str(c) for c in children if isinstance(c, Token)]
        ranges = [c for c in children if isinstance(c, ast.Interval)]
        return ast.ParamItem(tuple(names), ranges[0] if ranges else None, span=self._span(meta))

    def param_range(self, children):
        return children[0]

    @v_args(meta=True)
    def degrade_item(self, meta, children):
        state, body = children
        parts = None if body == "anytime" else tuple(body)
        return ast.DegradeItem(str(state), parts, span=self._span(meta), state_span=self._tok(state))

    def anytime_model(self, children):
        return "anytime"

    def threshold_model(self, children):
        return list(children)

    @v_args(meta=True)
    def degrade_step(self, meta, children):
        source, target, var, op, threshold = children
        return ast.DegradeStep(str(source), str(target), str(var), str(op), threshold, span=self._span(meta))

    @v_args(meta=True)
    def degrade_rate(self, meta, children):
        name, interval = children
        return ast.DegradeRate(str(name), interval, span=self._span(meta))

    @v_args(meta=True)
    def degrade_init(self, meta, children):
        var, value = children
        return ast.DegradeInit(str(var), value, span=self._span(meta))

    @v_args(meta=True)
    def unsafe_item(self, meta, children):
        if len(children) == 2:
            return ast.UnsafeItem(str(children[0]), children[1], span=self._span(meta))
        return ast.UnsafeItem(None, children[0], span=self._span(meta))

    # ---- conditions ------------------------------------------------------------
    @v_args(meta=True)
    def cond_or(self, meta, children):
        return self._boolop("or", meta, children)

    @v_args(meta=True)
    def cond_and(self, meta, children):
        return self._boolop("and", meta, children)

    def _boolop(self, op, meta, children):
        left, right = children
        items = (left.items if isinstance(left, ast.BoolOp) and left.op == op else (left,)) + (right,)
        return ast.BoolOp(op, items, span=self._span(meta))

    @v_args(meta=True)
    def cond_neg(self, meta, children):
        return ast.Not(children[0], span=self._span(meta))

    @v_args(meta=True)
    def compare(self, meta, children):
        left, op, right = children
        return ast.Compare(left, str(op), right, span=self._span(meta))

    @v_args(meta=True)
    def member(self, meta, children):
        expr, *levels = children
        return ast.Member(expr, tuple(str(l) for l in levels), span=self._span(meta))

    @v_args(meta=True)
    def active(self, meta, children):
        return ast.Active(str(children[0]), span=self._span(meta))

    @v_args(meta=True)
    def cond_true(self, meta, children):
        return ast.TrueCond(span=self._span(meta))

    @v_args(meta=True)
    def cond_safing(self, meta, children):
        return ast.SafingCond(span=self._span(meta))

    @v_args(meta=True)
    def interval(self, meta, children):
        lo, hi = children
        return ast.Interval(lo, hi, span=self._span(meta))

    # ---- expressions -----------------------------------------------------------
    @v_args(meta=True)
    def number(self, meta, children):
        token = children[0]
        try:
            value = number(str(token))
        except LiteralError as exc:
            self.bag.error("GN006", str(exc), self._tok(token), label="number out of range",
                           help=f"gnc's numbers have at most {MAX_DIGITS} digits and an exponent of at most "
                                f"{MAX_EXPONENT}")
            value = Fraction(0)
        return ast.Num(value, str(token), span=self._span(meta))

    @v_args(meta=True)
    def name_ref(self, meta, children):
        return children[0]

    @v_args(meta=True)
    def infinity(self, meta, children):
        return ast.Inf(span=self._span(meta))

    @v_args(meta=True)
    def point(self, meta, children):
        return ast.Point(tuple(children), span=self._span(meta))

    @v_args(meta=True)
    def neg(self, meta, children):
        return ast.Neg(children[0], span=self._span(meta))

    def _binop(op):  # noqa: N805
        @v_args(meta=True)
        def build(self, meta, children):
            left, right = children
            return ast.BinOp(op, left, right, span=self._span(meta))

        return build

    add = _binop("+")
    sub = _binop("-")
    mul = _binop("*")
    div = _binop("/")
    del _binop
