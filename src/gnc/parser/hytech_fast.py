"""The fast HyTech front end: a tokenizer and a recursive-descent parser for ``hytech.lark``.

:func:`parse` reads the same language as the LALR parser of ``hytech.lark`` and returns the tree
the reader (:class:`gnc.parser.hytech._Reader`) consumes: the statement structure as small
lark-shaped nodes (``data``, ``children``, ``meta``; tokens are strings with ``type``, ``line``,
``column``, ``end_line``, ``end_column``) and every expression already as the reader's expression
nodes (``_Num``, ``_Bin``, ``_Relation``, ...), with the spans lark's ``propagate_positions`` gives:
a node spans its first to its last token, and a parenthesised operand counts with its parentheses
in its parent's span but not in its own.

It accepts a subset of the grammar's language and, on that subset, builds the very tree of the
LALR path; anything else -- a syntax error, a keyword where a name stands (lark's contextual
lexer would read some as names), a number literal beyond gnc's limits, an expression nested deeper
than :data:`MAX_FAST_DEPTH` -- makes it return ``None``, and the caller reads the text with the
LALR path, whose diagnostics stay the reference.  ``tests/parser/test_hytech_fast.py`` checks
that both paths give equal IR (spans included) and accept the same inputs.

It needs neither lark nor its tables: a valid ``.hy`` file is read without importing lark.
"""

from __future__ import annotations

import re
from fractions import Fraction

from gnc.diagnostics import Span
from gnc.parser.hytech import (
    _And,
    _Bin,
    _Bool,
    _Empty,
    _Hide,
    _LocAtom,
    _Name,
    _Neg,
    _Not,
    _Num,
    _Or,
    _Primed,
    _Reach,
    _Relation,
)
from gnc.parser.literals import LiteralError, exact_number

#: Deepest expression tree the fast path builds (lark counts the same depth: a union of N regions
#: is N deep); deeper ones, which the LALR path reads or refuses (HY004 beyond ``MAX_NESTING``, which
#: this bound keeps clear of with the statements and ``if`` commands around an expression), go to
#: the LALR path.
MAX_FAST_DEPTH = 4000
#: Deepest nesting of ``if`` commands the fast path reads (each adds two levels to lark's tree).
MAX_FAST_IFS = 50

#: Every word the grammar spells as a keyword (its anonymous string terminals and the words of
#: ``DIRECTION``, ``LOCATIONS``, ``VARIABLES``, ``NON_PARAMETERS``).  Such a word is never a name
#: here: lark reads it as a keyword wherever the keyword may stand and as a name elsewhere, which
#: the fast path leaves to lark (a test checks this set against the grammar's terminals).
KEYWORDS = frozenset("""
    var automaton end synclabs initially loc while wait in when goto sync do if then else endif
    print omit all trace to using prints True true False false reach from endreach hide endhide
    empty locations variables non_parameters forward backward
""".split())

# One token per match, after the whitespace and comments before it (a comment runs to the end of
# its line, so `--` is never two minus signs, as in lark's lexer); possessive, so that a character
# no token starts with fails at once instead of backtracking through the whitespace before it.
_TOKEN = re.compile(r"""
    (?:[ \t\f\r\n]++|--[^\n]*+)*+
    (?:
      (?P<pname>[A-Za-z_][A-Za-z0-9_]*')
    | (?P<word>[A-Za-z_][A-Za-z0-9_]*)
    | (?P<number>[0-9]+(?:\.[0-9]+)?)
    | (?P<string>"[^"\n]*")
    | (?P<op>:=|<=|>=|==|[-+*/&|~(){}\[\],;:<>=])
    | (?P<end>\Z)
    )""", re.VERBOSE)

_REL = frozenset(("<=", ">=", "==", "<", ">", "="))
_BIN = {"+": "+", "-": "-", "*": "*", "/": "/"}


class Reject(Exception):
    """The fast path does not read this text (the LALR path will)."""


class _Meta:
    """A position the reader turns into a span (``Span.from_meta``)."""

    __slots__ = ("line", "column", "end_line", "end_column")

    def __init__(self, line: int, column: int, end_line: int, end_column: int) -> None:
        self.line, self.column, self.end_line, self.end_column = line, column, end_line, end_column


class _Tok(str):
    """A token: its text, with the position attributes of a lark ``Token``."""

    type: str
    line: int
    column: int
    end_line: int
    end_column: int


class _T:
    """A statement node shaped like a lark ``Tree``."""

    __slots__ = ("data", "children", "meta")

    def __init__(self, data: str, children: list, meta: _Meta | None = None) -> None:
        self.data, self.children, self.meta = data, children, meta


def tokenize(text: str) -> tuple[list[str], list[str], list[int], list[int]]:
    """Kinds, texts, lines and columns of the tokens of ``text`` (a word that is a keyword has the
    keyword as its kind, other words ``NAME``); the last token is ``$END``.  Raises :class:`Reject`
    at a character no token starts with."""
    kinds: list[str] = []
    texts: list[str] = []
    lines: list[int] = []
    cols: list[int] = []
    line, line_start, pos = 1, 0, 0
    match = _TOKEN.match
    keywords = KEYWORDS
    while True:
        m = match(text, pos)
        if m is None:
            raise Reject(f"unexpected character after offset {pos}")
        group = m.lastgroup
        start = m.start(group)
        if start > pos:  # whitespace and comments: count their lines
            newlines = text.count("\n", pos, start)
            if newlines:
                line += newlines
                line_start = text.rindex("\n", pos, start) + 1
        value = m.group(group)
        if group == "word":
            kinds.append(value if value in keywords else "NAME")
        elif group == "op":
            kinds.append(value)
        elif group == "end":
            kinds.append("$END")
        else:
            kinds.append(group.upper())
        texts.append(value)
        lines.append(line)
        cols.append(start - line_start + 1)
        if group == "end":
            return kinds, texts, lines, cols
        pos = m.end()


def parse(text: str, file: str):
    """The reader's tree of ``text``, or ``None`` when the fast path does not read it."""
    try:
        return _Parser(text, file).program()
    except (Reject, RecursionError):
        return None
    except Exception:  # a bug of the fast path must not be the user's: the LALR path reads the text
        return None


class _Parser:
    def __init__(self, text: str, file: str) -> None:
        self.kinds, self.texts, self.lines, self.cols = tokenize(text)
        self.file = file
        self.i = 0
        self.numbers: dict[str, Fraction] = {}
        self.nesting = 0

    # -- tokens -------------------------------------------------------------------------------
    def expect(self, kind: str) -> int:
        i = self.i
        if self.kinds[i] != kind:
            raise Reject(f"expected {kind} at token {i}")
        self.i = i + 1
        return i

    def tok(self, i: int, kind: str | None = None) -> _Tok:
        t = _Tok(self.texts[i])
        t.type = kind or self.kinds[i]
        t.line = t.end_line = self.lines[i]
        t.column = self.cols[i]
        t.end_column = self.cols[i] + len(self.texts[i])
        return t

    def name(self) -> _Tok:
        return self.tok(self.expect("NAME"))

    def span(self, a: int, b: int) -> Span:
        """The span from the start of token ``a`` to the end of token ``b``."""
        return Span(self.file, self.lines[a], self.cols[a], self.lines[b], self.cols[b] + len(self.texts[b]))

    def meta(self, a: int, b: int) -> _Meta:
        return _Meta(self.lines[a], self.cols[a], self.lines[b], self.cols[b] + len(self.texts[b]))

    # -- program ------------------------------------------------------------------------------
    def program(self) -> _T:
        items = []
        kinds = self.kinds
        while kinds[self.i] != "$END":
            kind = kinds[self.i]
            if kind == "var":
                items.append(_T("var_kw", [], self.meta(self.i, self.i)))
                self.i += 1
            elif kind == "NAME" and kinds[self.i + 1] in (",", ":"):
                items.append(self.var_group())
            elif kind == "automaton":
                items.append(self.automaton())
            else:
                items.append(self.command())
        return _T("start", items, self.meta(0, self.i - 1) if items else None)

    def var_group(self) -> _T:
        first = self.i
        names = self.name_list()
        self.expect(":")
        kind = self.name()
        return _T("var_group", [names, kind], self.meta(first, self.expect(";")))

    def name_list(self) -> _T:
        first = self.i
        names = [self.name()]
        while self.kinds[self.i] == ",":
            self.i += 1
            names.append(self.name())
        return _T("name_list", names, self.meta(first, self.i - 1))

    def automaton(self) -> _T:
        start = self.expect("automaton")
        children: list = [self.name()]
        kinds = self.kinds
        while kinds[self.i] in ("synclabs", "initially"):
            first = self.i
            self.i += 1
            if kinds[first] == "synclabs":
                self.expect(":")
                names = self.name_list() if kinds[self.i] == "NAME" else None
                children.append(_T("synclabs", [names], self.meta(first, self.expect(";"))))
            else:
                loc = self.name()
                cond = None
                if kinds[self.i] == "&":
                    self.i += 1
                    cond = self.expr()
                children.append(_T("initially", [loc, cond], self.meta(first, self.expect(";"))))
        while kinds[self.i] == "loc":
            children.append(self.location())
        return _T("automaton", children, self.meta(start, self.expect("end")))

    def location(self) -> _T:
        start = self.expect("loc")
        name = self.name()
        last = self.expect(":")
        kinds = self.kinds
        invariant = wait = None
        if kinds[self.i] == "while":
            first = self.i
            self.i += 1
            invariant = _T("invariant", [self.expr()], self.meta(first, self.i - 1))
            last = self.i - 1
        if kinds[self.i] == "wait":
            first = self.i
            self.i += 1
            self.expect("{")
            rates: list = [None]
            if kinds[self.i] != "}":
                rates = [self.rate()]
                while kinds[self.i] == ",":
                    self.i += 1
                    rates.append(self.rate())
            last = self.expect("}")
            wait = _T("wait", rates, self.meta(first, last))
        children = [name, invariant, wait]
        while kinds[self.i] == "when":
            children.append(self.transition())
            last = self.i - 1
        return _T("location", children, self.meta(start, last))

    def rate(self) -> _T:
        kinds = self.kinds
        first = self.i
        if kinds[first] == "NAME" and kinds[first + 1] == "in":
            name = self.name()
            self.i += 1
            lower, at_lower = kinds[self.i], self.i
            if lower not in ("[", "("):
                raise Reject("rate interval")
            self.i += 1
            lo = self.expr()
            self.expect(",")
            hi = self.expr()
            upper, at_upper = kinds[self.i], self.i
            if upper not in ("]", ")"):
                raise Reject("rate interval")
            self.i += 1
            # the brackets are nodes with their token's span, as in lark's tree
            return _T("rate_interval", [name, _T("closed" if lower == "[" else "open", [], self.meta(at_lower, at_lower)),
                                        lo, hi,
                                        _T("closed" if upper == "]" else "open", [], self.meta(at_upper, at_upper))],
                      self.meta(first, self.i - 1))
        return _T("rate_constraint", [self.expr()], self.meta(first, self.i - 1))

    def transition(self) -> _T:
        start = self.expect("when")
        children: list = [self.expr()]
        kinds = self.kinds
        while True:
            kind = kinds[self.i]
            first = self.i
            if kind == "sync":
                self.i += 1
                label = self.name()
                children.append(_T("sync", [label], self.meta(first, self.i - 1)))
            elif kind == "do":
                self.i += 1
                self.expect("{")
                updates: list = [None]
                if kinds[self.i] != "}":
                    updates = [self.expr()]
                    while kinds[self.i] == ",":
                        self.i += 1
                        updates.append(self.expr())
                children.append(_T("do", updates, self.meta(first, self.expect("}"))))
            else:
                break
        self.expect("goto")
        children.append(self.name())
        return _T("transition", children, self.meta(start, self.expect(";")))

    # -- commands -----------------------------------------------------------------------------
    def command(self) -> _T:
        kinds = self.kinds
        kind = kinds[self.i]
        first = self.i
        if kind == "NAME" and kinds[self.i + 1] == ":=":
            name = self.name()
            self.i += 1
            value = self.expr()
            return _T("assign", [name, value], self.meta(first, self.expect(";")))
        if kind == "if":
            self.i += 1
            cond = self.expr()
            self.expect("then")
            self.nesting += 1
            if self.nesting > MAX_FAST_IFS:
                raise Reject("deeply nested if")
            then_first = self.i
            then_block = self.commands()
            then_block = _T("then_block", then_block, self.meta(then_first, self.i - 1) if then_block else None)
            else_block = None
            if kinds[self.i] == "else":
                else_first = self.i
                self.i += 1
                else_block = _T("else_block", self.commands(), self.meta(else_first, self.i - 1))
            self.nesting -= 1
            self.expect("endif")
            if kinds[self.i] == ";":
                self.i += 1
            return _T("if_cmd", [cond, then_block, else_block], self.meta(first, self.i - 1))
        if kind == "print":
            self.i += 1
            if kinds[self.i] == "trace":
                self.i += 1
                self.expect("to")
                target = self.expr()
                self.expect("using")
                using = self.expr()
                return _T("trace_cmd", [target, using], self.meta(first, self.expect(";")))
            options: list = []
            while kinds[self.i] == "omit":
                omit = self.i
                self.i += 1
                if kinds[self.i] == "all":
                    self.i += 1
                what = self.i
                if kinds[what] not in ("locations", "variables"):
                    raise Reject("print option")
                self.i += 1
                options.append(_T("print_opt", [self.tok(what, kinds[what].upper())], self.meta(omit, what)))
            value = self.expr()
            return _T("print_cmd", options + [value], self.meta(first, self.expect(";")))
        if kind == "prints":
            self.i += 1
            message = self.tok(self.expect("STRING"))
            return _T("prints_cmd", [message], self.meta(first, self.expect(";")))
        raise Reject(f"unexpected {kind}")

    def commands(self) -> list:
        out = []
        while self.kinds[self.i] in ("if", "print", "prints") or (
                self.kinds[self.i] == "NAME" and self.kinds[self.i + 1] == ":="):
            out.append(self.command())
        return out

    # -- expressions --------------------------------------------------------------------------
    # Each returns (node, first token, last token, depth): the tokens of the operand as its parent
    # sees it (a parenthesised operand with its parentheses), the depth as lark's tree has it.
    def expr(self):
        node, _a, _b, depth = self.disj()
        if depth > MAX_FAST_DEPTH:
            raise Reject("deep expression")
        return node

    def disj(self):
        return self.chain("|", self.conj, _Or)

    def conj(self):
        return self.chain("&", self.neg, _And)

    def chain(self, op: str, operand, node):
        """``operand (op operand)*``, grouped to the left (lark's ``disj "|" conj``)."""
        left, a, b, d = operand()
        kinds = self.kinds
        while kinds[self.i] == op:
            self.i += 1
            right, _ra, b, rd = operand()
            left = node(self.span(a, b), left, right)
            d = (d if d > rd else rd) + 1
        return left, a, b, d

    def neg(self):
        if self.kinds[self.i] == "~":
            a = self.i
            self.i += 1
            operand, _oa, b, d = self.neg()
            return _Not(self.span(a, b), operand), a, b, d + 1
        return self.rel()

    def rel(self):
        first, a, b, d = self.sum()
        kinds = self.kinds
        if kinds[self.i] not in _REL:
            return first, a, b, d
        operands = [first]
        rels = []
        while kinds[self.i] in _REL:
            r = self.i
            self.i += 1
            rels.append((self.texts[r], self.span(r, r)))
            operand, _oa, b, od = self.sum()
            operands.append(operand)
            if od > d:
                d = od
        return _Relation(self.span(a, b), tuple(operands), tuple(rels)), a, b, d + 1

    def sum(self):
        left, a, b, d = self.product()
        kinds = self.kinds
        while kinds[self.i] in ("+", "-"):
            op = kinds[self.i]
            self.i += 1
            right, _ra, b, rd = self.product()
            left = _Bin(self.span(a, b), op, left, right)
            d = (d if d > rd else rd) + 1
        return left, a, b, d

    def product(self):
        left, a, b, d = self.unary()
        kinds = self.kinds
        while True:
            kind = kinds[self.i]
            if kind == "*" or kind == "/":
                self.i += 1
                right, _ra, b, rd = self.unary()
                left = _Bin(self.span(a, b), kind, left, right)
                d = (d if d > rd else rd) + 1
            elif kind == "NAME" or kind == "PNAME":  # HyTech's juxtaposition: `2x`, `1/10y`
                b = self.i
                self.i += 1
                text = self.texts[b]
                right = _Name(self.span(b, b), text) if kind == "NAME" else _Primed(self.span(b, b), text[:-1])
                left = _Bin(self.span(a, b), "*", left, right)
                d += 1
            else:
                return left, a, b, d

    def unary(self):
        if self.kinds[self.i] == "-":
            a = self.i
            self.i += 1
            operand, _oa, b, d = self.unary()
            return _Neg(self.span(a, b), operand), a, b, d + 1
        return self.atom()

    def atom(self):
        i = self.i
        kind = self.kinds[i]
        self.i = i + 1
        if kind == "NUMBER":
            text = self.texts[i]
            value = self.numbers.get(text)
            if value is None:
                try:
                    value = self.numbers[text] = exact_number(text)
                except LiteralError:
                    raise Reject("number literal") from None
            return _Num(self.span(i, i), value), i, i, 1
        if kind == "NAME":
            return _Name(self.span(i, i), self.texts[i]), i, i, 1
        if kind == "PNAME":
            return _Primed(self.span(i, i), self.texts[i][:-1]), i, i, 1
        if kind == "(":
            node, _a, _b, d = self.disj()
            return node, i, self.expect(")"), d
        if kind in ("True", "true", "False", "false"):
            return _Bool(self.span(i, i), kind in ("True", "true")), i, i, 1
        if kind == "loc":
            self.expect("[")
            aut = self.expect("NAME")
            self.expect("]")
            self.expect("=")
            loc = self.expect("NAME")
            return _LocAtom(self.span(i, loc), self.texts[aut], self.span(aut, aut), self.texts[loc],
                            self.span(loc, loc)), i, loc, 1
        if kind == "reach":
            direction = self.kinds[self.i]
            if direction not in ("forward", "backward"):
                raise Reject("reach direction")
            self.i += 1
            self.expect("from")
            operand, _a, _b, d = self.disj()
            end = self.expect("endreach")
            return _Reach(self.span(i, end), direction, operand), i, end, d + 1
        if kind == "hide":
            if self.kinds[self.i] == "non_parameters":
                self.i += 1
                names = None
                d = 1
            else:
                names = tuple(str(t) for t in self.name_list().children)
                d = 2
            self.expect("in")
            operand, _a, _b, od = self.disj()
            end = self.expect("endhide")
            return _Hide(self.span(i, end), names, operand), i, end, (d if d > od else od) + 1
        if kind == "empty":
            self.expect("(")
            operand, _a, _b, d = self.disj()
            end = self.expect(")")
            return _Empty(self.span(i, end), operand), i, end, d + 1
        raise Reject(f"unexpected {kind} in an expression")
