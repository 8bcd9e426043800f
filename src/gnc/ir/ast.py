"""The surface syntax tree of a ``.gn`` file: what the user wrote, with a span on every node.

The parser builds these frozen dataclasses straight from the grammar; ``gnc fmt`` prints
them back (:mod:`gnc.parser.printer`), and name resolution (:mod:`gnc.analysis.resolve`)
turns them into the goal-network IR (:mod:`gnc.ir.goalnet`).  Spans are excluded from
equality, so ``parse(fmt(x)) == parse(x)`` compares meaning, not layout.

Numbers are exact: a literal ``0.3`` is ``Fraction(3, 10)``; ``1/10`` is a division node
that resolution folds to ``Fraction(1, 10)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Union

from gnc.diagnostics import Span


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)


# ---- expressions -----------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Num:
    value: Fraction
    text: str = field(default="", compare=False)
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Name:
    parts: tuple[str, ...]
    span: Span | None = _span()

    @property
    def dotted(self) -> str:
        return ".".join(self.parts)


@dataclass(frozen=True, slots=True)
class Inf:
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Point:
    items: tuple["Expr", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class BinOp:
    op: str  # + - * /
    left: "Expr"
    right: "Expr"
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Neg:
    operand: "Expr"
    span: Span | None = _span()


Expr = Union[Num, Name, Inf, Point, BinOp, Neg]


@dataclass(frozen=True, slots=True)
class Interval:
    lo: Expr
    hi: Expr
    span: Span | None = _span()


# ---- conditions ------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Compare:
    left: Expr
    op: str  # == != <= >= < >
    right: Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Member:
    expr: Expr
    levels: tuple[str, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Active:
    goal: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class BoolOp:
    op: str  # and | or
    items: tuple["Cond", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Not:
    item: "Cond"
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class TrueCond:
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class SafingCond:
    span: Span | None = _span()


Cond = Union[Compare, Member, Active, BoolOp, Not, TrueCond, SafingCond]


# ---- types -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LevelsType:
    levels: tuple[str, ...]  # lowest first
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class VectorType:
    components: tuple[str, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class RealType:
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class NamedType:
    name: Name
    span: Span | None = _span()


TypeRef = Union[LevelsType, VectorType, RealType, NamedType]


# ---- declarations ----------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Use:
    module: Name
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class TypeDecl:
    name: str
    body: TypeRef
    span: Span | None = _span()
    name_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class ConstDecl:
    name: str
    value: Expr
    span: Span | None = _span()
    name_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class SiteDecl:
    name: str
    value: Expr
    span: Span | None = _span()
    name_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Arg:
    name: str
    value: Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class SensorDecl:
    name: str
    kind: str
    args: tuple[Arg, ...] = ()
    span: Span | None = _span()
    name_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Call:
    func: Name
    args: tuple[Expr | Arg, ...] = ()  # Arg: a keyword option, ``waypoint(position, slip = 1/50)``
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class InjectDecl:
    """``inject ladar_drift(1/50) at 10``: a fault the runtime injects (``call``: SENSOR_MODE(severity))."""

    call: Call
    at: Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class StateClause:
    """``speed in I`` | ``rate in I`` | ``estimated by F`` | ``controlled by F`` | ``initially E``."""

    kind: str  # speed | rate | estimated | controlled | initially
    value: Interval | Call | Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class RuleCase:
    level: str
    cond: Cond | None  # None: the 'otherwise' case
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class RuleTable:
    cases: tuple[RuleCase, ...]  # the last one is the default
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class StateDecl:
    names: tuple[str, ...]
    category: str  # controllable | uncontrollable | dependent
    type: TypeRef
    clauses: tuple[StateClause, ...] = ()
    rule: RuleTable | Expr | None = None
    span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = field(default=(), compare=False, repr=False)


# goal constraints


@dataclass(frozen=True, slots=True)
class AtConstraint:
    target: Expr
    within: Expr | None = None
    tolerance: Expr | None = None
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class OnRoute:
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class InLevels:
    levels: tuple[str, ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class LevelCmp:
    op: str
    level: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Where:
    cond: Cond
    span: Span | None = _span()


Constraint = Union[AtConstraint, OnRoute, InLevels, LevelCmp, Where]


# elaborations


@dataclass(frozen=True, slots=True)
class ERef:
    name: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class ESeq:
    items: tuple["Elab", ...]
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class EPar:
    items: tuple["Elab", ...]
    span: Span | None = _span()


Elab = Union[ERef, ESeq, EPar]


@dataclass(frozen=True, slots=True)
class Elaborates:
    body: Elab
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class TacticClause:
    body: Elab
    guard: Cond | None = None
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class During:
    cond: Cond
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Before:
    cond: Cond
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class Duration:
    interval: Interval
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class OnFail:
    action: str  # safe | ignore
    span: Span | None = _span()


GoalClause = Union[Elaborates, TacticClause, During, Before, Duration, OnFail]


@dataclass(frozen=True, slots=True)
class GoalDecl:
    name: str
    kind: str  # maintain | achieve
    state: str
    constraint: Constraint | None = None
    clauses: tuple[GoalClause, ...] = ()
    span: Span | None = _span()
    name_span: Span | None = _span()
    state_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class TimePointRef:
    kind: str  # start | end
    goal: str
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class TimingDecl:
    source: TimePointRef
    target: TimePointRef
    interval: Interval
    span: Span | None = _span()


# verification


@dataclass(frozen=True, slots=True)
class ParamItem:
    names: tuple[str, ...]
    range: Interval | None = None
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class DegradeStep:
    source: str
    target: str
    var: str
    op: str
    threshold: Expr
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class DegradeRate:
    name: str  # 'ds' for the clock 's'
    interval: Interval
    span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class DegradeInit:
    var: str
    value: Expr
    span: Span | None = _span()


DegradePart = Union[DegradeStep, DegradeRate, DegradeInit]


@dataclass(frozen=True, slots=True)
class DegradeItem:
    state: str
    parts: tuple[DegradePart, ...] | None  # None: 'anytime' (nondeterministic degradation)
    span: Span | None = _span()
    state_span: Span | None = _span()


@dataclass(frozen=True, slots=True)
class UnsafeItem:
    name: str | None
    cond: Cond
    span: Span | None = _span()


VerifyItem = Union[ParamItem, DegradeItem, UnsafeItem]


@dataclass(frozen=True, slots=True)
class VerifyDecl:
    items: tuple[VerifyItem, ...]
    span: Span | None = _span()


Decl = Union[Use, TypeDecl, ConstDecl, SiteDecl, SensorDecl, StateDecl, GoalDecl, TimingDecl, VerifyDecl, InjectDecl]


@dataclass(frozen=True, slots=True)
class Comment:
    text: str  # including the leading '#'
    line: int
    own_line: bool  # False: it trails code on the same line


@dataclass(frozen=True, slots=True)
class Module:
    file: str
    decls: tuple[Decl, ...]
    comments: tuple[Comment, ...] = field(default=(), compare=False)
