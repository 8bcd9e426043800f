"""Linear expressions over exact rationals, their relations and their spelling: one vocabulary for
both IRs (the goal network's conditions and regions, :mod:`gnc.ir.goalnet`; the hybrid automata's
guards, invariants, rates and resets, :mod:`gnc.ir.automaton`).

* :class:`LinExpr` -- ``sum(coeff * var) + const``; ``coeffs`` is a tuple of ``(name, Fraction)``
  sorted by name with no zero coefficient.  Build with :meth:`LinExpr.var`, :meth:`LinExpr.constant`,
  :meth:`LinExpr.of`, and ``+ - *`` (by a number); evaluate with :meth:`LinExpr.evaluate`.
* :data:`RELATIONS` -- ``< <= = >= >``, the relations of a constraint ``expr REL 0`` (HyTech's);
  a goal network's condition may also be ``!=`` (:data:`CONDITION_RELATIONS`); :data:`CONVERSE`
  reads a relation the other way round; :func:`gn_spelling` is the ``.gn`` (and PHAVer) text of a
  relation (``==`` for ``=``).
* :func:`format_number` (``3``, ``-1/10``) and :func:`format_expr` (``2x + 1/10y - 3``): the text
  of exact numbers and expressions in every target.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Literal, Mapping, Union, get_args

from gnc.diagnostics import Span

Rel = Literal["<", "<=", "=", ">=", ">"]
RELATIONS: tuple[str, ...] = get_args(Rel)
#: a goal network's linear condition may also say ``!=`` (never a region, a guard or an invariant)
CONDITION_RELATIONS: tuple[str, ...] = RELATIONS + ("!=",)
#: ``a REL b`` is ``b CONVERSE[REL] a``
CONVERSE: dict[str, str] = {"<": ">", "<=": ">=", "=": "=", ">=": "<=", ">": "<", "!=": "!="}

Number = Union[int, Fraction]


def gn_spelling(rel: str) -> str:
    """A relation as the ``.gn`` language (and PHAVer) writes it: ``==`` for ``=``."""
    return "==" if rel == "=" else rel


def span_field():
    """The ``span`` field of an IR node: never part of equality, hashing or ``repr``."""
    return field(default=None, compare=False, hash=False, repr=False)


def as_fraction(value: Number | str | float) -> Fraction:
    """An exact rational from an int, Fraction or decimal/fraction string (floats via their decimal text)."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool):
        raise TypeError("a boolean is not a number")
    if isinstance(value, float):
        return Fraction(repr(value))
    return Fraction(value)


@dataclass(frozen=True, slots=True)
class LinExpr:
    """A linear expression ``sum_i c_i x_i + c0`` over variable names, exact coefficients."""

    coeffs: tuple[tuple[str, Fraction], ...] = ()
    const: Fraction = Fraction(0)
    span: Span | None = span_field()

    @staticmethod
    def of(coeffs: Mapping[str, Number] | Iterable[tuple[str, Number]] = (), const: Number = 0,
           span: Span | None = None) -> "LinExpr":
        """Normalise: merge repeated names, drop zero coefficients, sort by name."""
        if type(coeffs) is dict:
            items = coeffs.items()
        elif type(coeffs) is list or type(coeffs) is tuple:  # (isinstance on typing.Mapping is slow)
            items = coeffs
        else:
            items = coeffs.items() if isinstance(coeffs, Mapping) else coeffs
        acc: dict[str, Fraction] = {}
        for name, c in items:
            if type(c) is not Fraction:
                c = as_fraction(c)
            acc[name] = acc[name] + c if name in acc else c
        terms = [(n, c) for n, c in acc.items() if c]
        if len(terms) > 1:
            terms.sort()
        return LinExpr(tuple(terms), const if type(const) is Fraction else as_fraction(const), span)

    @staticmethod
    def var(name: str, coeff: Number = 1, span: Span | None = None) -> "LinExpr":
        return LinExpr.of({name: coeff}, 0, span)

    @staticmethod
    def constant(value: Number, span: Span | None = None) -> "LinExpr":
        return LinExpr((), as_fraction(value), span)

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.coeffs)

    def coeff(self, name: str) -> Fraction:
        for n, c in self.coeffs:
            if n == name:
                return c
        return Fraction(0)

    def as_dict(self) -> dict[str, Fraction]:
        return dict(self.coeffs)

    def is_constant(self) -> bool:
        return not self.coeffs

    def evaluate(self, values: Mapping[str, Number | float]) -> Fraction:
        """Exact value (a float value is read exactly, ``Fraction(x)``); raises ``KeyError`` naming a
        variable missing from ``values``."""
        return self.const + sum((c * (v if isinstance(v := values[n], Fraction) else Fraction(v))
                                 for n, c in self.coeffs), Fraction(0))

    def substitute(self, mapping: Mapping[str, "LinExpr"]) -> "LinExpr":
        """Replace variables by expressions (names not in ``mapping`` stay)."""
        acc: dict[str, Fraction] = {}
        const = self.const
        for n, c in self.coeffs:
            if n in mapping:
                sub = mapping[n]
                const += c * sub.const
                for m, d in sub.coeffs:
                    acc[m] = acc.get(m, Fraction(0)) + c * d
            else:
                acc[n] = acc.get(n, Fraction(0)) + c
        return LinExpr.of(acc, const, self.span)

    def __add__(self, other: "LinExpr | Number") -> "LinExpr":
        other = to_expr(other)
        return LinExpr.of(list(self.coeffs) + list(other.coeffs), self.const + other.const, self.span)

    def __radd__(self, other: Number) -> "LinExpr":
        return self + other

    def __neg__(self) -> "LinExpr":
        return self * -1

    def __sub__(self, other: "LinExpr | Number") -> "LinExpr":
        return self + (-to_expr(other))

    def __rsub__(self, other: Number) -> "LinExpr":
        return to_expr(other) - self

    def __mul__(self, k: Number) -> "LinExpr":
        k = as_fraction(k)
        return LinExpr.of([(n, c * k) for n, c in self.coeffs], self.const * k, self.span)

    __rmul__ = __mul__

    def __str__(self) -> str:
        return format_expr(self)


def to_expr(value: "LinExpr | Number | str") -> LinExpr:
    if isinstance(value, LinExpr):
        return value
    if isinstance(value, str):
        return LinExpr.var(value)
    return LinExpr.constant(value)


def format_number(q: Fraction) -> str:
    """``3``, ``-1/10``: HyTech's spelling of an exact rational."""
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


def format_expr(expr: LinExpr, prefix: str = "") -> str:
    """HyTech text of ``expr``: ``2x + 1/10y - 3``; ``prefix`` is put before names (``d`` for rates)."""
    parts: list[str] = []
    for name, c in expr.coeffs:
        mag = abs(c)
        term = f"{prefix}{name}" if mag == 1 else f"{format_number(mag)}*{prefix}{name}"
        if not parts:
            parts.append(("-" if c < 0 else "") + term)
        else:
            parts.append(("- " if c < 0 else "+ ") + term)
    if expr.const != 0 or not parts:
        if not parts:
            parts.append(format_number(expr.const))
        else:
            parts.append(("- " if expr.const < 0 else "+ ") + format_number(abs(expr.const)))
    return " ".join(parts)
