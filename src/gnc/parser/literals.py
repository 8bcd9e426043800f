"""Number literals to exact rationals, bounded: one routine for the ``.gn`` and HyTech readers.

A literal is ``DIGITS[.DIGITS][(e|E)[+-]DIGITS]`` (HyTech has no exponent).  ``Fraction(text)``
would do, but it converts digit strings with ``int()``, which refuses more than 4,300 digits
(Python's int-str limit) and evaluates ``1e999999999`` by building a billion-digit power of ten,
so a hostile literal either crashes or hangs every command.  :func:`exact_number` checks the
literal's size *before* any big-number arithmetic:

* at most :data:`MAX_DIGITS` digits before the exponent (leading zeros count), and
* an exponent between ``-MAX_EXPONENT`` and ``MAX_EXPONENT``.

So every accepted value has a numerator and denominator below ``10**(MAX_DIGITS + MAX_EXPONENT)``,
well inside the int-str limit, and the exact value is built from small integers only.
"""

from __future__ import annotations

import re
from fractions import Fraction

MAX_DIGITS = 1000
MAX_EXPONENT = 1000

_LITERAL = re.compile(r"([0-9]+)(?:\.([0-9]+))?(?:[eE]([+-]?)([0-9]+))?\Z")


class LiteralError(ValueError):
    """A number literal outside gnc's limits (the message says which)."""


def exact_number(text: str) -> Fraction:
    """The exact rational of a decimal literal (``'0.3'`` is 3/10, ``'1e-2'`` is 1/100).

    Raises :class:`LiteralError` for a literal with more than :data:`MAX_DIGITS` digits or an
    exponent beyond :data:`MAX_EXPONENT`, and for text that is not a literal at all.
    """
    match = _LITERAL.match(text)
    if match is None:
        raise LiteralError(f"'{text[:40]}' is not a number literal")
    whole, frac, sign, exp = match.groups()
    frac = frac or ""
    digits = len(whole) + len(frac)
    if digits > MAX_DIGITS:
        raise LiteralError(f"a number literal of {digits} digits (at most {MAX_DIGITS} are allowed)")
    exponent = 0
    if exp is not None:
        significant = exp.lstrip("0")
        if len(significant) > len(str(MAX_EXPONENT)) or int(significant or "0") > MAX_EXPONENT:
            shown = sign + (exp if len(exp) <= 12 else exp[:12] + "...")
            raise LiteralError(f"a number literal with exponent {shown} (at most {MAX_EXPONENT} in magnitude)")
        exponent = -int(exp) if sign == "-" else int(exp)
    mantissa = int(whole + frac)
    scale = exponent - len(frac)
    return Fraction(mantissa * 10**scale) if scale >= 0 else Fraction(mantissa, 10**-scale)


#: Computed numbers (constant folding: ``1e1000 * 1e1000 * ...``) stay below this many bits in
#: numerator and denominator; beyond it a value is refused (about 4,000 decimal digits).
MAX_COMPUTED_BITS = 13_000


def too_large(value) -> bool:
    """Whether a folded ``Fraction`` (or a point / linear expression's numbers) exceeds the bound."""
    if isinstance(value, Fraction):
        return value.numerator.bit_length() > MAX_COMPUTED_BITS or value.denominator.bit_length() > MAX_COMPUTED_BITS
    if isinstance(value, tuple):
        return any(too_large(v) for v in value)
    return False
