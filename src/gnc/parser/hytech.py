"""The HyTech reader: ``.hy`` text to the hybrid-automaton IR (:mod:`gnc.ir.automaton`).

The grammar (``hytech.lark``, LALR, positions propagated) has one expression language; this
module turns its trees into IR elements and checks what each context allows.  Errors are
collected in a :class:`~gnc.diagnostics.DiagnosticBag` and raised together as one
:class:`~gnc.diagnostics.GncError`:

* ``HY001`` unexpected token, ``HY002`` unexpected character, ``HY003`` unexpected end of input,
  ``HY004`` input nested too deeply, ``HY005`` a number literal beyond gnc's limits
  (:mod:`gnc.parser.literals`), ``HY010`` ``==`` where HyTech writes ``=``;
* ``HY101`` undeclared variable, ``HY102`` unknown location, ``HY103`` label not in synclabs,
  ``HY104`` nonlinear term, ``HY105`` duplicate declaration, ``HY106`` rate not allowed for the
  variable's kind, ``HY107`` assignment to a parameter, ``HY108`` unknown automaton,
  ``HY109`` misplaced derivative/primed name/region form, ``HY110`` unknown or unassigned region
  variable, ``HY111`` no reachability question, ``HY112`` unsupported construct, ``HY113`` division
  by zero, ``HY114`` missing initial location, ``HY115`` variable assigned twice on one jump,
  ``HY116`` unsupported update form, ``HY117`` conflicting reachability questions, ``HY118`` unknown
  variable kind, ``HY119`` non-convex condition where a convex one is required.

The analysis section defines the initial region (the ``from`` of ``reach forward``) and the unsafe
region: every region intersected with a reach set that the commands test with ``empty(...)`` or
print (``print ... hide non_parameters in reached & bad endhide``; printing the whole reach set,
``print omit all locations reached;``, asks nothing).  Several such regions for the
same initial region are united.  Without an analysis section there is no question to answer
(``HY111``).
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from itertools import product as cartesian
from pathlib import Path
from typing import Any

from gnc.diagnostics import DiagnosticBag, GncError, Span, did_you_mean
from gnc.ir.automaton import (
    VARIABLE_KINDS,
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
from gnc.parser.literals import MAX_DIGITS, LiteralError, exact_number

MAX_DISJUNCTS = 4096
#: Deepest expression tree the reader accepts (a sum of N terms is N deep; parentheses alone add
#: nothing); docs/cli.md, "Limits".
MAX_NESTING = 5000


@lru_cache(maxsize=1)
def _parser():
    from gnc.parser.tables import lalr

    grammar = (Path(__file__).parent / "hytech.lark").read_text(encoding="utf-8")  # not importlib.resources: 10 ms
    # building the LALR tables costs ~0.5 s: they are cached per user, keyed on grammar and versions
    return lalr("hytech", grammar, propagate_positions=True, maybe_placeholders=True)


# ---- expression nodes (the grammar's one expression language, before typing) -------------------


class _Node:
    """An expression node.  Plain classes with slots, compared like frozen dataclasses (by type
    and fields, spans included): fourteen dataclass definitions cost about 10 ms of every start."""

    __slots__ = ("span",)
    _fields: tuple[str, ...] = ("span",)

    def __init__(self, span: Span | None) -> None:
        self.span = span

    def _values(self) -> tuple:
        return tuple(getattr(self, f) for f in self._fields)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return self._values() == other._values()  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash(self._values())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{f}={getattr(self, f)!r}' for f in self._fields)})"


class _Num(_Node):
    __slots__ = ("value",)
    _fields = ("span", "value")

    def __init__(self, span: Span | None, value: Fraction) -> None:
        self.span, self.value = span, value


class _Name(_Node):
    __slots__ = ("name",)
    _fields = ("span", "name")

    def __init__(self, span: Span | None, name: str) -> None:
        self.span, self.name = span, name


class _Primed(_Node):
    __slots__ = ("name",)
    _fields = ("span", "name")

    def __init__(self, span: Span | None, name: str) -> None:
        self.span, self.name = span, name


class _Bin(_Node):
    __slots__ = ("op", "left", "right")
    _fields = ("span", "op", "left", "right")

    def __init__(self, span: Span | None, op: str, left: _Node, right: _Node) -> None:
        self.span, self.op, self.left, self.right = span, op, left, right


class _Neg(_Node):
    __slots__ = ("operand",)
    _fields = ("span", "operand")

    def __init__(self, span: Span | None, operand: _Node) -> None:
        self.span, self.operand = span, operand


class _Relation(_Node):
    __slots__ = ("operands", "rels")
    _fields = ("span", "operands", "rels")

    def __init__(self, span: Span | None, operands: tuple[_Node, ...],
                 rels: tuple[tuple[str, Span | None], ...]) -> None:
        self.span, self.operands, self.rels = span, operands, rels


class _Bool(_Node):
    __slots__ = ("value",)
    _fields = ("span", "value")

    def __init__(self, span: Span | None, value: bool) -> None:
        self.span, self.value = span, value


class _And(_Node):
    __slots__ = ("left", "right")
    _fields = ("span", "left", "right")

    def __init__(self, span: Span | None, left: _Node, right: _Node) -> None:
        self.span, self.left, self.right = span, left, right


class _Or(_Node):
    __slots__ = ("left", "right")
    _fields = ("span", "left", "right")

    def __init__(self, span: Span | None, left: _Node, right: _Node) -> None:
        self.span, self.left, self.right = span, left, right


class _Not(_Node):
    __slots__ = ("operand",)
    _fields = ("span", "operand")

    def __init__(self, span: Span | None, operand: _Node) -> None:
        self.span, self.operand = span, operand


class _LocAtom(_Node):
    __slots__ = ("automaton", "automaton_span", "location", "location_span")
    _fields = ("span", "automaton", "automaton_span", "location", "location_span")

    def __init__(self, span: Span | None, automaton: str, automaton_span: Span | None, location: str,
                 location_span: Span | None) -> None:
        self.span, self.automaton, self.automaton_span = span, automaton, automaton_span
        self.location, self.location_span = location, location_span


class _Reach(_Node):
    __slots__ = ("direction", "operand")
    _fields = ("span", "direction", "operand")

    def __init__(self, span: Span | None, direction: str, operand: _Node) -> None:
        self.span, self.direction, self.operand = span, direction, operand


class _Hide(_Node):
    __slots__ = ("variables", "operand")
    _fields = ("span", "variables", "operand")

    def __init__(self, span: Span | None, variables: tuple[str, ...] | None, operand: _Node) -> None:
        self.span, self.variables, self.operand = span, variables, operand  # variables None: non_parameters


class _Empty(_Node):
    __slots__ = ("operand",)
    _fields = ("span", "operand")

    def __init__(self, span: Span | None, operand: _Node) -> None:
        self.span, self.operand = span, operand


# ---- region values ---------------------------------------------------------------------------

# A disjunct in reader form: automaton -> allowed locations (absent: any), and constraints.
_Disj = tuple[dict[str, frozenset[str]], tuple[Constraint, ...], "Span | None"]


class _ReachValue:
    """``(reach forward from init endreach) & restrict`` -- the shape of a safety question."""

    __slots__ = ("init", "restrict", "span")

    def __init__(self, init: list[_Disj], restrict: list[_Disj], span: Span | None) -> None:
        self.init, self.restrict, self.span = init, restrict, span


class _Analysis:
    __slots__ = ("questions", "printed")

    def __init__(self) -> None:
        self.questions: list[tuple[_ReachValue, Span | None]] = []
        self.printed: list[Span | None] = []  #: where a whole reach set is printed (no question)


# ---- the reader ------------------------------------------------------------------------------


#: the recursion limit while a model is read (as ``gnc check`` sets it: ``gnc.cli``)
READ_RECURSION_LIMIT = 10000


def read_hytech(text: str, file: str = "<input>") -> System:
    """Parse HyTech ``text`` into a :class:`~gnc.ir.automaton.System`.

    The fast front end (:mod:`gnc.parser.hytech_fast`) reads the text when it can; any text it
    does not read, and any text with an error, is read again by the LALR path
    (:func:`read_hytech_lalr`), so the diagnostics are always the LALR path's.

    Raises
    ------
    GncError
        With every syntax (``HY0xx``) or semantic (``HY1xx``) diagnostic found.
    """
    with _deep_reading():
        system = read_hytech_fast(text, file)
        return system if system is not None else read_hytech_lalr(text, file)


class _deep_reading:
    """Long disjunctions nest as deep as they are long (``a | b | ...``) and the readers recurse:
    a library caller's default recursion limit (1000) must not turn a valid model into HY004, so
    reading raises it to :data:`READ_RECURSION_LIMIT` (``gnc check`` sets the same for the whole
    command) and restores it after."""

    def __enter__(self) -> None:
        import sys

        self.limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(self.limit, READ_RECURSION_LIMIT))

    def __exit__(self, *exc) -> None:
        import sys

        sys.setrecursionlimit(self.limit)


def read_hytech_fast(text: str, file: str = "<input>") -> System | None:
    """The system of ``text`` read by the fast front end, or ``None`` when it does not read the
    text or the text has an error (then :func:`read_hytech_lalr` gives the diagnostics)."""
    from gnc.parser.hytech_fast import parse

    tree = parse(text, file)
    if tree is None:
        return None
    try:
        return _Reader(file).build(tree)
    except Exception:  # an error (GncError), deep recursion, or a bug of the fast path: LALR decides
        return None


def read_hytech_lalr(text: str, file: str = "<input>") -> System:
    """The reference reader: lark's LALR parser of ``hytech.lark``, then the same reader."""
    with _deep_reading():
        return _Reader(file).read(text)


def read_hytech_file(path: str) -> System:
    """Read a HyTech model from a file (``-``: standard input), by the loader's rules: a regular
    UTF-8 file, a byte-order mark and CRLF line endings accepted."""
    from gnc.parser.loader import read_source, source_name

    return read_hytech(read_source(path), source_name(path))


class _Reader:
    def __init__(self, file: str) -> None:
        self.file = file
        self.bag = DiagnosticBag()
        self.kinds: dict[str, str] = {}
        self.var_spans: dict[str, Span | None] = {}
        self.region_vars: dict[str, Span | None] = {}
        self.region_values: dict[str, Any] = {}
        self.automata: dict[str, Automaton] = {}
        self.analysis = _Analysis()
        self._locations: dict[str, tuple[tuple[str, ...], frozenset[str]]] = {}

    # -- entry --------------------------------------------------------------------------------
    def read(self, text: str) -> System:
        tree = self._parse(text)
        self.bag.raise_if_errors()
        self._check_depth(tree)
        return self.build(tree)

    def build(self, tree) -> System:
        """The system of a parse tree (lark's, or the fast front end's of the same shape)."""
        try:
            self._program(tree)
        except RecursionError:  # a backstop: _check_depth keeps the reader's recursion bounded
            self.bag.error("HY004", "input nested too deeply", None)
            self.bag.raise_if_errors()
        variables = tuple(Variable(n, k, self.var_spans[n]) for n, k in self.kinds.items())  # type: ignore[arg-type]
        automata = tuple(self.automata.values())
        initial, unsafe = self._question(automata)
        system = System(variables, automata, initial, unsafe, Span(self.file, 1, 1, 1, 1))
        # IR-level checks too, so that one run reports every error of the file
        self.bag.extend(system.validate())
        self.bag.raise_if_errors()
        return system

    def span(self, meta) -> Span | None:
        return Span.from_meta(self.file, meta)

    def _check_depth(self, tree) -> None:
        """Refuse expressions nested deeper than :data:`MAX_NESTING` (HY004, with a span), by an
        iterative walk, before the recursive reader sees them."""
        from lark import Tree

        stack = [(tree, 0)]
        while stack:
            node, depth = stack.pop()
            if depth > MAX_NESTING:
                self.bag.error("HY004", f"expression nested deeper than {MAX_NESTING} levels",
                               self.span(node.meta), help="split it with region variables (r := ...;)")
                self.bag.raise_if_errors()
            stack.extend((child, depth + 1) for child in node.children if isinstance(child, Tree))

    def _parse(self, text: str):
        from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

        try:
            return _parser().parse(text)
        except UnexpectedToken as exc:
            tok = exc.token
            if tok.type == "$END":
                self.bag.error("HY003", "unexpected end of input", self._eof_span(text),
                               help=_expected(exc.expected))
            else:
                span = Span(self.file, tok.line, tok.column, tok.end_line or tok.line,
                            tok.end_column or tok.column + 1)
                self.bag.error("HY001", f"unexpected {_describe(tok)}", span,
                               help=_unsupported_hint(text, tok) or _expected(exc.expected))
        except UnexpectedCharacters as exc:
            self.bag.error("HY002", f"unexpected character {text[exc.pos_in_stream]!r}",
                           Span.point(self.file, exc.line, exc.column))
        except UnexpectedEOF as exc:
            self.bag.error("HY003", "unexpected end of input", self._eof_span(text), help=_expected(exc.expected))
        except UnexpectedInput as exc:  # any other lark input error still gets a position
            self.bag.error("HY001", "syntax error", Span.point(self.file, exc.line or 1, exc.column or 1))
        except RecursionError:
            self.bag.error("HY004", "input nested too deeply", None)
        return None

    def _eof_span(self, text: str) -> Span:
        lines = text.split("\n")
        return Span.point(self.file, len(lines), len(lines[-1]) + 1)

    # -- program ------------------------------------------------------------------------------
    def _program(self, tree) -> None:
        pending_auts = []
        commands = []
        for item in tree.children:
            kind = item.data
            if kind == "var_kw":
                continue
            if kind == "var_group":
                self._var_group(item)
            elif kind == "automaton":
                pending_auts.append(item)
            else:
                commands.append(item)
        # Automata may use variables declared after them; declarations are global in HyTech.
        for aut in pending_auts:
            self._automaton(aut)
        before = len(self.bag.errors)
        for cmd in commands:
            self._command(cmd)
        # a broken analysis section already explains why there is no question
        self.analysis_errors = len(self.bag.errors) > before

    def _var_group(self, tree) -> None:
        names_tree, kind_tok = tree.children
        kind = str(kind_tok)
        if kind != "region" and kind not in VARIABLE_KINDS:
            self.bag.error("HY118", f"unknown variable kind '{kind}'", self.span(kind_tok),
                           help=did_you_mean(kind, VARIABLE_KINDS + ("region",))
                           or f"expected one of {', '.join(VARIABLE_KINDS)}, region")
            return
        for tok in names_tree.children:
            name = str(tok)
            if name in self.kinds or name in self.region_vars:
                self.bag.error("HY105", f"'{name}' is declared twice", self.span(tok))
                continue
            if kind == "region":
                self.region_vars[name] = self.span(tok)
            else:
                self.kinds[name] = kind
                self.var_spans[name] = self.span(tok)

    # -- automata -----------------------------------------------------------------------------
    def _automaton(self, tree) -> None:
        name_tok, *rest = tree.children
        name = str(name_tok)
        synclabs: list[str] = []
        initial_loc: str | None = None
        initial_cons: tuple[Constraint, ...] = ()
        locations: list[Location] = []
        seen_initially = False
        for child in rest:
            if child.data == "synclabs":
                names = child.children[0]
                synclabs.extend(str(t) for t in (names.children if names is not None else []))
            elif child.data == "initially":
                if seen_initially:
                    self.bag.error("HY105", f"automaton '{name}' has two 'initially' clauses", self.span(child.meta))
                seen_initially = True
                loc_tok, cond = child.children
                initial_loc = str(loc_tok)
                if cond is not None:
                    initial_cons = tuple(self.convex(self.expr(cond), "an initial condition"))
            elif child.data == "location":
                locations.append(self._location(child, name))
        if name in self.automata:
            self.bag.error("HY105", f"automaton '{name}' is declared twice", self.span(name_tok))
            return
        if initial_loc is None:
            self.bag.error("HY114", f"automaton '{name}' has no 'initially' clause", self.span(name_tok),
                           help="add `initially LOCATION;` (optionally `& constraints`)")
        self.automata[name] = Automaton(name, tuple(synclabs), tuple(locations), initial_loc, initial_cons,
                                        self.span(tree.meta))

    def _location(self, tree, automaton: str) -> Location:
        name_tok, inv, wait, *transitions = tree.children
        invariant: tuple[Constraint, ...] = ()
        if inv is not None:
            invariant = tuple(self.convex(self.expr(inv.children[0]), "an invariant"))
        rates: list[Constraint] = []
        if wait is not None:
            for rate in wait.children:
                if rate is not None:
                    rates.extend(self._rate(rate))
        trans = tuple(self._transition(t) for t in transitions)
        return Location(str(name_tok), invariant, tuple(rates), trans, self.span(tree.meta))

    def _rate(self, tree) -> list[Constraint]:
        span = self.span(tree.meta)
        if tree.data == "rate_interval":
            name_tok, lo_br, lo, hi, hi_br = tree.children
            var = self._derivative(str(name_tok), self.span(name_tok))
            lo_e = self.linear(self.expr(lo))
            hi_e = self.linear(self.expr(hi))
            if var is None or lo_e is None or hi_e is None:
                return []
            if not lo_e.is_constant() or not hi_e.is_constant():
                self.bag.error("HY112", "interval bounds of a rate must be constants", span)
                return []
            x = LinExpr.var(var)
            return [
                Constraint(x - lo_e, ">" if lo_br.data == "open" else ">=", span),
                Constraint(x - hi_e, "<" if hi_br.data == "open" else "<=", span),
            ]
        node = self.expr(tree.children[0])
        out = []
        for c in self.convex(node, "rates", derivative=True):
            out.append(c)
        return out

    def _derivative(self, name: str, span: Span | None) -> str | None:
        if name.startswith("d") and name[1:] in self.kinds:
            return name[1:]
        if name in self.kinds:
            self.bag.error("HY109", f"'{name}' is a variable, not a rate; rates are written 'd{name}'", span)
        else:
            self.bag.error("HY101", f"undeclared variable '{name[1:] if name.startswith('d') else name}' "
                           f"in a rate", span,
                           help=did_you_mean(name[1:], self.kinds) if name.startswith("d") else None)
        return None

    def _transition(self, tree) -> Transition:
        guard_tree, *parts, target_tok = tree.children
        span = self.span(tree.meta)
        guard = tuple(self.convex(self.expr(guard_tree), "a guard"))
        label: str | None = None
        label_span: Span | None = None
        resets: list[Reset] = []
        for part in parts:
            if part.data == "sync":
                if label is not None:
                    self.bag.error("HY105", "a transition has at most one 'sync' label", self.span(part.meta))
                label = str(part.children[0])
                label_span = self.span(part.children[0])
            else:
                for upd in part.children:
                    if upd is not None:
                        r = self._reset(self.expr(upd))
                        if r is not None:
                            resets.append(r)
        return Transition(str(target_tok), guard, label, tuple(resets), span, self.span(target_tok), label_span)

    def _reset(self, node: _Node) -> Reset | None:
        if (isinstance(node, _Relation) and len(node.operands) == 2 and node.rels[0][0] in ("=", "==")
                and isinstance(node.operands[0], _Primed)):
            if node.rels[0][0] == "==":
                self.bag.error("HY010", "HyTech writes '=' not '=='", node.rels[0][1])
            var = node.operands[0].name
            if var not in self.kinds:
                self.bag.error("HY101", f"undeclared variable '{var}' in an update", node.operands[0].span,
                               help=did_you_mean(var, self.kinds))
                return None
            expr = self.linear(node.operands[1])
            if expr is None:
                return None
            return Reset(var, LinExpr(expr.coeffs, expr.const, node.span), node.span)
        self.bag.error("HY116", "unsupported update: gnc reads updates of the form x' = linear expression",
                       node.span)
        return None

    # -- expressions --------------------------------------------------------------------------
    def _number(self, token) -> Fraction:
        """The exact value of a NUMBER token, bounded like the .gn reader's (HY005 beyond)."""
        try:
            return exact_number(str(token))
        except LiteralError as exc:
            self.bag.error("HY005", str(exc), self.span(token), help="gnc's numbers have at most "
                           f"{MAX_DIGITS} digits")
            return Fraction(0)

    def expr(self, tree) -> _Node:
        """A lark subtree (or token) to an untyped expression node (the fast front end's trees hold
        the nodes already)."""
        if isinstance(tree, _Node):
            return tree
        from lark import Token

        if isinstance(tree, Token):  # a bare NAME or NUMBER can reach here through `?` rules
            if tree.type == "NUMBER":
                return _Num(self.span(tree), self._number(tree))
            return _Name(self.span(tree), str(tree))
        span = self.span(tree.meta)
        kind = tree.data
        ch = tree.children
        if kind == "number":
            return _Num(span, self._number(ch[0]))
        if kind == "name":
            return _Name(span, str(ch[0]))
        if kind == "primed":
            return _Primed(span, str(ch[0])[:-1])
        if kind in ("add", "sub", "mul", "div"):
            return _Bin(span, {"add": "+", "sub": "-", "mul": "*", "div": "/"}[kind], self.expr(ch[0]),
                        self.expr(ch[1]))
        if kind == "mul_name":
            tok = ch[1]
            right: _Node = (_Primed(self.span(tok), str(tok)[:-1]) if tok.type == "PNAME"
                            else _Name(self.span(tok), str(tok)))
            return _Bin(span, "*", self.expr(ch[0]), right)
        if kind == "neg_":
            return _Neg(span, self.expr(ch[0]))
        if kind == "relation":
            operands = tuple(self.expr(c) for i, c in enumerate(ch) if i % 2 == 0)
            rels = tuple((str(c), self.span(c)) for i, c in enumerate(ch) if i % 2 == 1)
            return _Relation(span, operands, rels)
        if kind == "true":
            return _Bool(span, True)
        if kind == "false":
            return _Bool(span, False)
        if kind == "and_":
            return _And(span, self.expr(ch[0]), self.expr(ch[1]))
        if kind == "or_":
            return _Or(span, self.expr(ch[0]), self.expr(ch[1]))
        if kind == "not_":
            return _Not(span, self.expr(ch[0]))
        if kind == "loc_atom":
            return _LocAtom(span, str(ch[0]), self.span(ch[0]), str(ch[1]), self.span(ch[1]))
        if kind == "reach":
            return _Reach(span, str(ch[0]), self.expr(ch[1]))
        if kind == "hide":
            hv = ch[0].children[0]
            names = None if getattr(hv, "type", None) == "NON_PARAMETERS" else tuple(str(t) for t in hv.children)
            return _Hide(span, names, self.expr(ch[1]))
        if kind == "empty":
            return _Empty(span, self.expr(ch[0]))
        raise AssertionError(f"unhandled grammar rule {kind!r}")  # a grammar/reader mismatch is a bug

    def linear(self, node: _Node, derivative: bool = False, allow_primed: bool = False) -> LinExpr | None:
        """An arithmetic node as a linear expression; ``None`` after reporting an error."""
        if isinstance(node, _Num):
            return LinExpr.constant(node.value, node.span)
        if isinstance(node, _Name):
            if derivative:
                var = self._derivative(node.name, node.span)
                return None if var is None else LinExpr.var(var, span=node.span)
            if node.name in self.kinds:
                return LinExpr.var(node.name, span=node.span)
            if node.name in self.region_vars:
                self.bag.error("HY109", f"region variable '{node.name}' used as a number", node.span)
            else:
                self.bag.error("HY101", f"undeclared variable '{node.name}'", node.span,
                               help=did_you_mean(node.name, self.kinds))
            return None
        if isinstance(node, _Primed):
            self.bag.error("HY109", f"primed name '{node.name}'' outside an update", node.span)
            return None
        if isinstance(node, _Neg):
            inner = self.linear(node.operand, derivative)
            return None if inner is None else -inner
        if isinstance(node, _Bin):
            left = self.linear(node.left, derivative)
            right = self.linear(node.right, derivative)
            if left is None or right is None:
                return None
            if node.op == "+":
                return left + right
            if node.op == "-":
                return left - right
            if node.op == "*":
                if left.is_constant():
                    return right * left.const
                if right.is_constant():
                    return left * right.const
                self.bag.error("HY104", "nonlinear term: a product of two variables", node.span,
                               help="linear hybrid automata allow only constant coefficients")
                return None
            if not right.is_constant():
                self.bag.error("HY104", "nonlinear term: division by a variable", node.span)
                return None
            if right.const == 0:
                self.bag.error("HY113", "division by zero", node.right.span)
                return None
            return left * (1 / right.const)
        self.bag.error("HY109", f"expected an arithmetic expression, found {_kind(node)}", node.span)
        return None

    def relation(self, node: _Relation, derivative: bool = False) -> list[Constraint]:
        out: list[Constraint] = []
        exprs = [self.linear(o, derivative) for o in node.operands]
        for i, (rel, rel_span) in enumerate(node.rels):
            if rel == "==":
                self.bag.error("HY010", "HyTech writes '=' not '=='", rel_span)
                rel = "="
            a, b = exprs[i], exprs[i + 1]
            if a is None or b is None:
                continue
            diff = a - b
            out.append(Constraint(LinExpr(diff.coeffs, diff.const), rel, node.span))  # type: ignore[arg-type]
        return out

    def convex(self, node: _Node, what: str, derivative: bool = False) -> list[Constraint]:
        """A conjunction of linear constraints (guards, invariants, rates, initial conditions)."""
        if isinstance(node, _Bool):
            return [] if node.value else [Constraint(LinExpr.constant(1), "<=", node.span)]
        if isinstance(node, _Relation):
            return self.relation(node, derivative)
        if isinstance(node, _And):
            return self.convex(node.left, what, derivative) + self.convex(node.right, what, derivative)
        if isinstance(node, (_Or, _Not)):
            self.bag.error("HY119", f"{what} must be a conjunction of linear constraints "
                           f"('{'|' if isinstance(node, _Or) else '~'}' is not allowed here)", node.span)
            return []
        if isinstance(node, _Name) and node.name == "asap":
            self.bag.error("HY112", "urgent transitions ('asap') are not supported", node.span,
                           help="model the urgency with a clock and an invariant")
            return []
        self.bag.error("HY109", f"expected a linear constraint in {what}, found {_kind(node)}", node.span)
        return []

    # -- regions ------------------------------------------------------------------------------
    def region(self, node: _Node) -> list[_Disj] | _ReachValue | None:
        if isinstance(node, _Bool):
            return [({}, (), node.span)] if node.value else []
        if isinstance(node, _Relation):
            cons = self.relation(node)
            return [({}, tuple(cons), node.span)]
        if isinstance(node, _LocAtom):
            aut = self.automata.get(node.automaton)
            if aut is None:
                self.bag.error("HY108", f"unknown automaton '{node.automaton}'", node.automaton_span,
                               help=did_you_mean(node.automaton, self.automata))
                return None
            if node.location not in self._location_set(aut.name):
                self.bag.error("HY102", f"unknown location '{node.location}' of automaton '{aut.name}'",
                               node.location_span, help=did_you_mean(node.location, aut.location_names))
                return None
            return [({aut.name: frozenset([node.location])}, (), node.span)]
        if isinstance(node, _Name):
            if node.name in self.region_values:
                return self.region_values[node.name]
            if node.name in self.region_vars:
                self.bag.error("HY110", f"region variable '{node.name}' is used before it is assigned", node.span)
            elif node.name in self.kinds:
                self.bag.error("HY109", f"variable '{node.name}' used as a region", node.span)
            else:
                self.bag.error("HY110", f"unknown region variable '{node.name}'", node.span,
                               help=did_you_mean(node.name, self.region_vars))
            return None
        if isinstance(node, _And):
            left, right = self.region(node.left), self.region(node.right)
            if left is None or right is None:
                return None
            if isinstance(left, _ReachValue) and isinstance(right, _ReachValue):
                self.bag.error("HY112", "the intersection of two reach sets is not supported", node.span)
                return None
            if isinstance(left, _ReachValue) or isinstance(right, _ReachValue):
                reach, other = (left, right) if isinstance(left, _ReachValue) else (right, left)
                return _ReachValue(reach.init, self._and(reach.restrict, other, node.span), node.span)  # type: ignore[arg-type]
            return self._and(left, right, node.span)
        if isinstance(node, _Or):
            left, right = self.region(node.left), self.region(node.right)
            if left is None or right is None:
                return None
            if isinstance(left, _ReachValue) or isinstance(right, _ReachValue):
                self.bag.error("HY112", "the union of a reach set with a region is not supported", node.span)
                return None
            return left + right
        if isinstance(node, _Not):
            inner = self.region(node.operand)
            if inner is None:
                return None
            if isinstance(inner, _ReachValue):
                self.bag.error("HY112", "the complement of a reach set is not supported", node.span)
                return None
            return self._not(inner, node.span)
        if isinstance(node, _Reach):
            if node.direction != "forward":
                self.bag.error("HY112", "only 'reach forward' is supported", node.span)
                return None
            init = self.region(node.operand)
            if init is None:
                return None
            if isinstance(init, _ReachValue):
                self.bag.error("HY112", "reach from a reach set is not supported", node.operand.span)
                return None
            return _ReachValue(init, [({}, (), None)], node.span)
        if isinstance(node, _Hide):
            inner = self.region(node.operand)
            if node.variables is not None:
                for v in node.variables:
                    if v not in self.kinds:
                        self.bag.error("HY101", f"undeclared variable '{v}'", node.span)
            return inner
        self.bag.error("HY109", f"expected a region, found {_kind(node)}", node.span)
        return None

    def _location_names(self, automaton: str) -> tuple[str, ...]:
        """``self.automata[automaton].location_names``, computed once."""
        return self._location_entry(automaton)[0]

    def _location_set(self, automaton: str) -> frozenset[str]:
        return self._location_entry(automaton)[1]

    def _location_entry(self, automaton: str) -> tuple[tuple[str, ...], frozenset[str]]:
        entry = self._locations.get(automaton)
        if entry is None:
            names = self.automata[automaton].location_names
            entry = self._locations[automaton] = (names, frozenset(names))
        return entry

    def _and(self, left: list[_Disj], right: list[_Disj], span: Span | None) -> list[_Disj]:
        out: list[_Disj] = []
        for (la, lc, ls), (ra, rc, rs) in cartesian(left, right):
            locs = dict(la)
            empty = False
            for aut, allowed in ra.items():
                locs[aut] = locs.get(aut, allowed) & allowed
                if not locs[aut]:
                    empty = True
            if not empty:
                out.append((locs, lc + rc, _cover_spans(ls, rs)))
        if len(out) > MAX_DISJUNCTS:
            self.bag.error("HY112", f"region has more than {MAX_DISJUNCTS} disjuncts", span)
            return out[:MAX_DISJUNCTS]
        return out

    def _not(self, region: list[_Disj], span: Span | None) -> list[_Disj]:
        result: list[_Disj] = [({}, (), span)]
        for locs, cons, dspan in region:
            # the complement of one disjunct: some location atom or some constraint fails
            alternatives: list[_Disj] = []
            for aut, allowed in locs.items():
                rest = self._location_set(aut) - allowed
                if rest:
                    alternatives.append(({aut: rest}, (), span))
            for c in cons:
                for nc in c.negated():
                    alternatives.append(({}, (nc,), span))
            result = self._and(result, alternatives, span)
        return result

    # -- commands -----------------------------------------------------------------------------
    def _command(self, tree) -> None:
        kind = tree.data
        if kind == "assign":
            name_tok, value = tree.children
            name = str(name_tok)
            val = self.region(self.expr(value))
            if name not in self.region_vars:
                if name in self.kinds:
                    self.bag.error("HY109", f"'{name}' is a {self.kinds[name]} variable, not a region variable",
                                   self.span(name_tok))
                else:
                    self.bag.error("HY110", f"region variable '{name}' is not declared", self.span(name_tok),
                                   help=f"declare it: `var {name}: region;`")
            if val is not None:
                self.region_values[name] = val
        elif kind == "if_cmd":
            cond, then_block, else_block = tree.children[:3]
            node = self.expr(cond)
            if isinstance(node, _Empty):
                self._question_from(node.operand)
            else:
                self.bag.error("HY112", "gnc reads 'if' conditions of the form empty(...)", node.span)
            for block in (then_block, else_block):
                for sub in (block.children if block is not None else []):
                    self._command(sub)
        elif kind == "print_cmd":
            node = self.expr(tree.children[-1])
            value = self.region(node)
            # printing a reach set intersected with a region asks whether (and where) it is hit;
            # printing the whole reach set (`print omit all locations reached;`) asks nothing
            if isinstance(value, _ReachValue):
                if _unrestricted(value):
                    self.analysis.printed.append(node.span)
                else:
                    self._record(value, node.span)
        elif kind == "trace_cmd":
            for c in tree.children:
                self.region(self.expr(c))
        elif kind == "prints_cmd":
            pass  # a message HyTech prints; nothing to check
        else:
            raise AssertionError(f"unhandled command {kind!r}")

    def _question_from(self, node: _Node) -> None:
        value = self.region(node)
        if value is None:
            return
        if not isinstance(value, _ReachValue):
            self.bag.error("HY112", "gnc reads empty(...) of a reach set intersected with a region", node.span)
            return
        self._record(value, node.span)

    def _record(self, value: _ReachValue, span: Span | None) -> None:
        self.analysis.questions.append((value, span))

    def _question(self, automata: tuple[Automaton, ...]) -> tuple[Region, Region]:
        questions = self.analysis.questions
        if not questions:
            if getattr(self, "analysis_errors", False):
                return Region(), Region()
            printed = self.analysis.printed
            self.bag.error("HY111", "no reachability question: the analysis section must test a reach set "
                           "against a region" + (" (printing the whole reach set asks nothing)" if printed else ""),
                           printed[0] if printed else None,
                           help="e.g. `reached := reach forward from init_reg endreach; "
                           "if empty(reached & unsafe_reg) then prints \"safe\"; endif;`")
            return Region(), Region()
        init = questions[0][0].init
        unsafe: list[_Disj] = list(questions[0][0].restrict)
        known = {_disjunct_key(u) for u in unsafe}
        for value, span in questions[1:]:
            if _canon(value.init) != _canon(init):
                self.bag.error("HY117", "reachability questions from different initial regions; gnc checks one "
                               "initial region per file", span)
                continue
            # the same question asked twice (`if empty(...)` and `print ... hide`) is asked once
            for d in value.restrict:
                key = _disjunct_key(d)
                if key not in known:  # (a set: a list scan made 400 disjuncts asked twice cost 0.4 s)
                    known.add(key)
                    unsafe.append(d)
        return (self._to_region(init, automata, questions[0][0].span),
                self._to_region(unsafe, automata, questions[0][1]))

    def _to_region(self, disjuncts: list[_Disj], automata: tuple[Automaton, ...], span: Span | None) -> Region:
        out: list[RegionDisjunct] = []
        order = [a.name for a in automata]
        for locs, cons, dspan in disjuncts:
            choices = []
            for aut in order:
                allowed = locs.get(aut)
                every = self._location_set(aut)
                # `loc[a] = L` of a one-location automaton stays (it was written); a complement that
                # allows every location constrains nothing
                if allowed is None or (allowed == every and len(every) > 1):
                    continue
                names = [n for n in self._location_names(aut) if n in allowed]
                choices.append([(aut, n) for n in names])
            for combo in cartesian(*choices):
                out.append(RegionDisjunct(tuple(combo), tuple(cons), dspan or span))
        return Region(tuple(out), span)


def _unrestricted(value: _ReachValue) -> bool:
    """The reach set itself, not intersected with any region."""
    return all(not locs and not cons for locs, cons, _span in value.restrict)


def _cover_spans(a: Span | None, b: Span | None) -> Span | None:
    if a is None:
        return b
    return a.cover(b)


def _canon(disjuncts: list[_Disj]) -> list:
    return sorted(
        (sorted((a, sorted(ls)) for a, ls in locs.items()), sorted(repr(c) for c in cons))
        for locs, cons, _span in disjuncts
    )


def _disjunct_key(disjunct: _Disj) -> tuple:
    """``_canon([disjunct])`` as a hashable value, with the same equality."""
    locs, cons, _span = disjunct
    return (tuple(sorted((a, tuple(sorted(ls))) for a, ls in locs.items())), tuple(sorted(repr(c) for c in cons)))


def _kind(node: _Node) -> str:
    return {
        _Num: "a number", _Name: "a name", _Primed: "a primed name", _Bin: "an arithmetic expression",
        _Neg: "an arithmetic expression", _Relation: "a constraint", _Bool: "a truth value", _And: "a conjunction",
        _Or: "a disjunction", _Not: "a negation", _LocAtom: "a location atom", _Reach: "a reach set",
        _Hide: "a 'hide' expression", _Empty: "an 'empty' test",
    }.get(type(node), "an expression")


_TOKEN_NAMES = {
    "SEMICOLON": "';'", "COLON": "':'", "COMMA": "','", "LPAR": "'('", "RPAR": "')'", "LBRACE": "'{'",
    "RBRACE": "'}'", "LSQB": "'['", "RSQB": "']'", "NAME": "a name", "NUMBER": "a number", "REL": "a relation",
    "PNAME": "a primed name", "STRING": "a string", "AMPERSAND": "'&'", "VBAR": "'|'", "PLUS": "'+'",
    "MINUS": "'-'", "STAR": "'*'", "SLASH": "'/'", "TILDE": "'~'", "EQUAL": "'='", "LBRACK": "'['",
    "RBRACK": "']'", "$END": "end of input",
}


# HyTech constructs outside the subset gnc reads: a syntax error next to them says so
_UNSUPPORTED = {
    "asap": "urgent transitions ('asap')", "hull": "convex hulls", "post": "'post'", "pre": "'pre'",
    "diff": "region differences", "iterate": "'iterate' loops", "define": "'define' constants",
    "weakdiff": "region differences", "convexhull": "convex hulls", "endwhile": "'while' loops",
}


def _unsupported_hint(text: str, tok) -> str | None:
    import re

    lines = text.split("\n")
    if not 1 <= tok.line <= len(lines):
        return None
    before = lines[tok.line - 1][: tok.column - 1]
    words = re.findall(r"[A-Za-z_][A-Za-z0-9_]*", before + " " + str(tok))
    for word in reversed(words[-2:]):
        if word in _UNSUPPORTED:
            if word == "define":  # m4 macros of HyTech's preprocessor
                return "HyTech's 'define' constants (m4 macros) are not read by gnc: write their values in place"
            return f"{_UNSUPPORTED[word]} are HyTech features that gnc does not read" if word not in (
                "post", "pre", "iterate") else f"HyTech's {_UNSUPPORTED[word]} is not read by gnc"
    return None


def _describe(tok) -> str:
    if tok.type in ("NAME", "NUMBER", "PNAME", "STRING"):
        return f"{_TOKEN_NAMES[tok.type]} '{tok}'"
    return f"'{tok}'"


def _expected(expected) -> str | None:
    if not expected:
        return None
    names = sorted({_TOKEN_NAMES.get(e, _keyword(e)) for e in expected})
    if len(names) > 8:
        return None
    return "expected " + ", ".join(names)


def _keyword(term: str) -> str:
    # lark names keyword terminals after their text (e.g. GOTO for "goto")
    return f"'{term.lower()}'"
