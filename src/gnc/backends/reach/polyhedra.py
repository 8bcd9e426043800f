"""The PPL adapter of the fixpoint engine: exact conversions and the polyhedral operators.

Everything here is a function of NNC polyhedra (``pplpy``) and IR constraints, independent of
the search: conversions between :class:`~gnc.ir.automaton.Constraint` and PPL constraints
(integer-scaled, exact), the time elapse ``P (+) cone(R)`` and its positive-dwell variant, the
simultaneous affine reset, intersection, and a float bounding box used as a sound negative
prefilter for containment.  The semantics these operators implement is described in
:mod:`gnc.backends.reach.fixpoint`.  ``ppl`` is imported inside the functions, so importing this
module costs nothing until a polyhedron is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import gcd, lcm
from typing import Any, Iterable, Mapping, Sequence

from gnc.ir.automaton import Constraint, LinExpr


def load_ppl() -> bool:
    """Import pplpy (``False`` when it is missing), keeping the Python-level SIGALRM and SIGINT
    handlers in charge.

    Importing pplpy initialises cysignals, which installs its own C-level handlers for both
    signals.  Inside a PPL operation they ``siglongjmp`` out of the C++ code: an alarm then
    raised cysignals' ``AlarmInterrupt`` (a :class:`KeyboardInterrupt`), so a ``gnc check
    --timeout`` whose deadline fell inside a polyhedral operation ended as *interrupted* (130)
    instead of at its time limit; and a Ctrl-C that arrived while PPL was inside ``malloc`` left
    the allocator's lock held, so the process deadlocked in the next ``malloc`` (seen: ``gnc check
    multi_fault.gn`` interrupted about 1 time in 12 never exited).  The interpreter still records
    the Python handlers that were installed (the deadline alarm of :mod:`.policy`, the SIGINT
    handler of :mod:`gnc.entry` or Python's default); installing them again puts the C-level
    handler back, so both signals are delivered as Python exceptions between two PPL operations
    (each takes milliseconds).
    """
    import signal
    import sys

    saved = {}
    if "ppl" not in sys.modules:
        for name in ("SIGALRM", "SIGINT"):
            number = getattr(signal, name, None)
            if number is not None:
                saved[number] = signal.getsignal(number)
    try:
        from gnc.backends.reach.ppl_import import import_ppl

        import_ppl()  # (gmpy2's version string without importing importlib.metadata: 25-35 ms)
    except ImportError:
        return False
    for number, handler in saved.items():
        if callable(handler):
            try:
                signal.signal(number, handler)
            except (ValueError, OSError):  # not the main thread: no handler is ours to keep
                pass
    return True


def scaled(coeffs: Mapping[int, Fraction], const: Fraction) -> tuple[dict[int, int], int]:
    """Multiply ``sum c_i z_i + c0`` by the lcm of its denominators: integer coefficients."""
    m = 1
    for c in list(coeffs.values()) + [const]:
        m = lcm(m, c.denominator)
    return {i: int(c * m) for i, c in coeffs.items() if c != 0}, int(const * m)


def ppl_expr(coeffs: Mapping[int, int], const: int):
    from ppl import Linear_Expression, Variable

    e = Linear_Expression(const)
    for i, c in coeffs.items():
        e += c * Variable(i)
    return e


def ppl_constraint(coeffs: Mapping[int, Fraction], const: Fraction, rel: str):
    ic, k = scaled(coeffs, const)
    e = ppl_expr(ic, k)
    if rel == "<=":
        return e <= 0
    if rel == "<":
        return e < 0
    if rel == ">=":
        return e >= 0
    if rel == ">":
        return e > 0
    return e == 0


@dataclass(frozen=True, slots=True)
class Space:
    """The dimensions: one per variable of the system, in declaration order."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.names)

    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}


def constraints_to_ppl(constraints: Iterable[Constraint], index: Mapping[str, int]) -> list:
    out = []
    for c in constraints:
        out.append(ppl_constraint({index[n]: q for n, q in c.expr.coeffs}, c.expr.const, c.rel))
    return out


def polyhedron(dim: int, ppl_constraints: Iterable[Any]):
    from ppl import NNC_Polyhedron

    p = NNC_Polyhedron(dim, "universe")
    for c in ppl_constraints:
        p.add_constraint(c)
    return p


def from_ppl_constraint(c, names: Sequence[str]) -> Constraint:
    """``c`` over ``names``, divided by the gcd of its integers (PPL keeps a strict inequality of an
    NNC polyhedron unreduced: ``2*d > 2`` reads ``d > 1``; a positive factor changes nothing)."""
    ints = [int(a) for a in c.coefficients()]
    const = int(c.inhomogeneous_term())
    g = gcd(const, *ints) or 1
    coeffs = {names[i]: Fraction(a // g) for i, a in enumerate(ints) if a != 0}
    expr = LinExpr.of(coeffs, Fraction(const // g))
    if c.is_equality():
        rel = "="
    elif c.is_strict_inequality():
        rel = ">"
    else:
        rel = ">="
    return Constraint(expr, rel)  # type: ignore[arg-type]


def moving_invariant(inv: Sequence[Constraint], rays, index: Mapping[str, int], dim: int):
    """The invariant constraints that moving along some generator of ``cone(R)`` can violate.

    With ``P <= I`` and a constraint ``a.x REL b`` whose value no ray increases (``a.r <= 0``
    for ``<``/``<=``, ``a.r >= 0`` for ``>``/``>=``, ``a.r = 0`` for ``=`` and for every line),
    ``p + sum lambda_i r_i`` satisfies it for every ``p in P``, so ``(P (+) cone(R)) & I`` equals
    ``(P (+) cone(R)) & I_moving`` exactly.  ``None`` when no constraint can be violated.
    """
    if not rays:
        return None
    dirs = [([int(c) for c in g.coefficients()] + [0] * dim)[:dim] for g in rays]
    lines = [g.is_line() for g in rays]
    keep = []
    for c in inv:
        a = [Fraction(0)] * dim
        for n, q in c.expr.coeffs:
            a[index[n]] = q
        for d, is_line in zip(dirs, lines):
            v = sum(ai * di for ai, di in zip(a, d) if di)
            if (v != 0 and (is_line or c.rel == "=")) or (v > 0 and c.rel in ("<", "<=")) \
                    or (v < 0 and c.rel in (">", ">=")):
                keep.append(c)
                break
    return polyhedron(dim, constraints_to_ppl(keep, index)) if keep else None


def from_generators(gs, dim: int, cls=None):
    """A polyhedron (NNC, or of class ``cls``) of exactly ``dim`` dimensions from generators.

    ``NNC_Polyhedron(gs)`` would infer the dimension from the highest non-zero coefficient, and
    embedding the missing ones would leave them unconstrained instead of at their zero value.
    """
    if cls is None:
        from ppl import NNC_Polyhedron as cls

    P = cls(dim, "empty")
    P.add_generators(gs)
    return P


def elapse(P, rays):
    """``P (+) cone(R)`` from generators; ``rays is None``: time cannot pass."""
    from ppl import Generator_System

    if rays is None or not rays or P.is_empty():
        return type(P)(P)
    # Adding the rays to P's own generators inside PPL: no round trip of P's generators through
    # Python objects (which costs more than the elapse itself on 10-dimensional states).
    E = type(P)(P)
    got = _RAY_SYSTEMS.get(id(rays))
    if got is None or got[0] is not rays:
        gs = Generator_System()
        for r in rays:
            gs.insert(r)
        got = _RAY_SYSTEMS[id(rays)] = (rays, gs)  # (the list kept alive for its id)
    E.add_generators(got[1])
    return E


#: the generator system of each ray list :func:`elapse` was given (a product's cones are few)
_RAY_SYSTEMS: dict[int, tuple] = {}


def positive_elapse(P, rates: Sequence[Constraint], index: Mapping[str, int], dim: int):
    """``{p + t r : p in P, t > 0, r in R}`` exactly, by projecting a lifted polyhedron.

    Dimensions ``y`` (0..n-1, kept), ``delta`` (n..2n-1), ``t`` (2n): ``P`` embedded, then the
    invertible map ``y := y + delta`` (so ``y - delta in P``), the homogenised rate constraints
    ``A delta REL b t`` (strictness kept, exact for ``t > 0``) and ``t > 0``; PPL's removal of the
    higher dimensions is the exact existential projection.  Every step is a PPL operation on
    constraints (no generators through Python).
    """
    from ppl import NNC_Polyhedron, Variable

    n = dim
    Z = NNC_Polyhedron(P)
    Z.add_space_dimensions_and_embed(n + 1)
    for i in range(n):
        Z.affine_image(Variable(i), Variable(i) + Variable(n + i))
    for c in rates:
        coeffs = {n + index[v]: q for v, q in c.expr.coeffs}
        if c.expr.const != 0:
            coeffs[2 * n] = c.expr.const
        Z.add_constraint(ppl_constraint(coeffs, Fraction(0), c.rel))
    Z.add_constraint(Variable(2 * n) > 0)
    Z.remove_higher_space_dimensions(n)
    return Z


def affine_image(P, resets: Sequence[tuple[str, LinExpr]], index: Mapping[str, int], dim: int,
                  fixed: Mapping[str, Fraction] | None = None, in_place: bool = False):
    """The image of ``P`` under the simultaneous reset ``x_v := e_v(x)`` (others unchanged).

    ``fixed``: variables known to take one value throughout ``P`` (the discrete values of the
    state's key), which makes a constant reset of them an invertible translation.  ``in_place``:
    ``P`` is the caller's own copy and may be mutated into the image (one copy fewer).
    """
    if not resets:
        return P if in_place else type(P)(P)
    fast = native_affine_image(P, resets, index, fixed or {}, in_place)
    if fast is not None:
        return fast
    return generator_affine_image(P, resets, index, dim)


def generator_affine_image(P, resets: Sequence[tuple[str, LinExpr]], index: Mapping[str, int], dim: int):
    """The reset image of ``P`` computed generator by generator (any rational affine reset)."""
    from ppl import Generator_System, closure_point, line, point, ray

    if not resets or P.is_empty():
        return type(P)(P)
    assigned = {index[v]: e for v, e in resets}
    gs = Generator_System()
    for g in P.minimized_generators():
        coef = [Fraction(int(c)) for c in g.coefficients()]
        coef += [Fraction(0)] * (dim - len(coef))
        is_vertex = g.is_point() or g.is_closure_point()
        div = Fraction(int(g.divisor())) if is_vertex else Fraction(0)
        new = list(coef)
        for i, e in assigned.items():
            # A vertex p/div maps to (A p + c div)/div; a direction maps by the linear part only.
            new[i] = sum((q * coef[index[n]] for n, q in e.coeffs), Fraction(0)) + e.const * div
        m = 1
        for q in new:
            m = lcm(m, q.denominator)
        ints = {i: int(q * m) for i, q in enumerate(new) if q != 0}
        expr = ppl_expr(ints, 0)
        if g.is_point():
            gs.insert(point(expr, int(div * m)))
        elif g.is_closure_point():
            gs.insert(closure_point(expr, int(div * m)))
        elif g.is_ray():
            if not expr.is_zero():
                gs.insert(ray(expr))
        elif not expr.is_zero():
            gs.insert(line(expr))
    return from_generators(gs, dim, type(P))  # a closed P has no closure points: its image neither


def native_affine_image(P, resets: Sequence[tuple[str, LinExpr]], index: Mapping[str, int],
                         fixed: Mapping[str, Fraction], in_place: bool = False):
    """The reset image by PPL's own exact operations, or ``None`` when they cannot express it.

    A simultaneous reset equals a sequence of single-variable maps when no reset expression reads
    a variable that another (non-constant) reset assigns: the non-constant maps ``x_v := e_v(x)``
    (integer coefficients; PPL's ``affine_image``, which may read ``x_v`` itself) go first, on
    the old values, then every constant reset ``x_v := c`` is ``exists x_v`` followed by
    ``q x_v = p`` for ``c = p/q`` -- or, when ``x_v = c0`` throughout ``P`` (``fixed``), the
    invertible translation ``x_v := x_v + (c - c0)``, which PPL applies to the constraints without
    a conversion to generators (the discrete-level resets of a lowered goal network).  Anything else (rational coefficients, chained reads) returns
    ``None`` and is mapped generator by generator by :func:`affine_image`.
    """
    from ppl import Variable

    constant = [(v, e.const) for v, e in resets if e.is_constant()]
    moving = [(v, e) for v, e in resets if not e.is_constant()]
    assigned = {v for v, _ in moving}
    for v, e in moving:
        if any(c.denominator != 1 for _, c in e.coeffs) or e.const.denominator != 1:
            return None
        if any(n in assigned and n != v for n, _ in e.coeffs):
            return None
    Q = P if in_place else type(P)(P)
    for v, e in moving:
        Q.affine_image(Variable(index[v]), ppl_expr({index[n]: int(q) for n, q in e.coeffs}, int(e.const)))
    for v, c in constant:
        x = Variable(index[v])
        c0 = fixed.get(v)
        if c0 is not None and v not in assigned:
            shift = c - c0
            if shift.denominator == 1:
                if shift:
                    Q.affine_image(x, x + int(shift))
                continue
        Q.unconstrain(x)
        Q.add_constraint(c.denominator * x == c.numerator)
    return Q


def intersect(P, Q):
    R = type(P)(P)
    R.intersection_assign(Q)
    return R


def constraint_expr(c):
    """The linear expression ``e`` of a PPL constraint ``e REL 0``."""
    from ppl import Linear_Expression, Variable

    e = Linear_Expression(c.inhomogeneous_term())
    for i, a in enumerate(c.coefficients()):
        if a != 0:
            e += a * Variable(i)
    return e


def closed_constraint(c):
    """The topological closure of a PPL constraint (``e > 0`` becomes ``e >= 0``)."""
    e = constraint_expr(c)
    return e == 0 if c.is_equality() else e >= 0


def negated_constraints(c) -> list:
    """The complement of a PPL constraint as constraints whose union it is (``e >= 0``: ``e < 0``;
    ``e > 0``: ``e <= 0``; ``e == 0``: ``e < 0`` and ``e > 0``)."""
    e = constraint_expr(c)
    if c.is_equality():
        return [e < 0, e > 0]
    return [e <= 0] if c.is_strict_inequality() else [e < 0]


def projected(P, keep_dims: frozenset[int] | set[int], dim: int):
    """``P`` projected on the dimensions ``keep_dims`` (the others unconstrained), a new polyhedron."""
    from ppl import NNC_Polyhedron, Variable

    R = NNC_Polyhedron(P)
    for i in range(dim):
        if i not in keep_dims:
            R.unconstrain(Variable(i))
    return R


def add_to_union(pieces: list, R) -> bool:
    """Add ``R`` to the union ``pieces`` unless a piece contains it (dropping the pieces it
    contains); whether the union grew."""
    if any(p.contains(R) for p in pieces):
        return False
    pieces[:] = [p for p in pieces if not R.contains(p)] + [R]
    return True


def union_constraints(pieces, names: Sequence[str]) -> tuple[tuple[Constraint, ...], ...]:
    """A union of polyhedra as IR constraints, one conjunction per piece."""
    return tuple(tuple(from_ppl_constraint(c, names) for c in R.minimized_constraints()) for R in pieces)


def covered_by(target, pieces: Sequence[Any]) -> bool:
    """Is the NNC polyhedron ``target`` inside the union of ``pieces``?  Exact: ``target`` minus
    each piece in turn (:func:`subtract`)."""
    remaining = [] if target.is_empty() else [target]
    for piece in pieces:
        if not remaining:
            break
        remaining = subtract(remaining, piece)
    return not remaining


def subtract(fragments: Sequence[Any], piece) -> list:
    """The union of the disjoint NNC polyhedra ``fragments`` minus ``piece``, as disjoint
    polyhedra (one per violated constraint of the piece)."""
    left = []
    for R in fragments:
        if piece.contains(R):
            continue
        if R.is_disjoint_from(piece):
            left.append(R)
            continue
        left.extend(difference(R, piece.minimized_constraints()))
    return left


def difference(P, constraints) -> list:
    """``P`` minus the convex set ``constraints`` (PPL constraints), as disjoint convex pieces:
    for each constraint ``P`` does not satisfy, the part of ``P`` (within the constraints before
    it) that violates it."""
    from ppl import NNC_Polyhedron, Poly_Con_Relation

    disjoint, inside = Poly_Con_Relation.is_disjoint(), Poly_Con_Relation.is_included()
    rest = []
    for c in constraints:
        rel = P.relation_with(c)
        if rel.implies(disjoint):
            return [P]
        if not rel.implies(inside):
            rest.append(c)
    out = []
    acc = P
    for c in rest:
        for neg in negated_constraints(c):
            Q = NNC_Polyhedron(acc)
            Q.add_constraint(neg)
            if not Q.is_empty():
                out.append(Q)
        acc = NNC_Polyhedron(acc)
        acc.add_constraint(c)
        if acc.is_empty():
            break
    return out


def closure(P):
    """The topological closure of an NNC polyhedron, as a closed (``C_Polyhedron``) polyhedron."""
    from ppl import C_Polyhedron

    C = C_Polyhedron(P.space_dimension(), "universe")
    if P.is_empty():
        return C_Polyhedron(P.space_dimension(), "empty")
    for c in P.minimized_constraints():
        C.add_constraint(closed_constraint(c))
    return C


_INF = float("inf")


def bounding_box(P) -> tuple:
    """The bounding box of the closure of ``P`` in floats, as ``(lows, highs)``: a containment prefilter.

    Each bound is PPL's exact infimum or supremum of one coordinate (a linear program PPL solves
    on its generators, in C++: cheaper than reading the generators into Python), divided into a
    float.  Correctly rounded division is monotone, so for rationals ``a <= b`` the floats satisfy
    ``fl(a) <= fl(b)``: ``P <= Q`` implies ``box_within(bounding_box(P), bounding_box(Q))``, and a
    box that is not within the other proves non-containment without asking PPL.  Only a negative
    answer is used.  An empty ``P`` has the empty box (every low above every high).
    """
    from ppl import Linear_Expression, Variable

    d = P.space_dimension()
    if P.is_empty():
        return (_INF,) * d, (-_INF,) * d
    lo = []
    hi = []
    for i in range(d):
        e = Linear_Expression(Variable(i))
        m = P.minimize(e)
        lo.append(_ratio(int(m["inf_n"]), int(m["inf_d"])) if m["bounded"] else -_INF)
        m = P.maximize(e)
        hi.append(_ratio(int(m["sup_n"]), int(m["sup_d"])) if m["bounded"] else _INF)
    return tuple(lo), tuple(hi)


def _ratio(n: int, d: int) -> float:
    """``n / d`` correctly rounded, and beyond the floats' range the infinity of its sign (still
    monotone: a cyclic model's exact states can have bounds of hundreds of digits)."""
    try:
        return n / d
    except OverflowError:
        return _INF if (n > 0) == (d > 0) else -_INF


def box_within(inner: tuple, outer: tuple) -> bool:
    """Whether box ``inner`` lies within box ``outer`` (necessary for containment)."""
    ilo, ihi = inner
    olo, ohi = outer
    for a, b in zip(olo, ilo):
        if a > b:
            return False
    for a, b in zip(ihi, ohi):
        if a > b:
            return False
    return True


_INCLUDED: list = []


def within(P, constraints: list) -> bool:
    """Whether ``P`` satisfies every constraint of ``constraints`` (``P <= Q`` for ``Q``'s minimised constraints).

    One PPL ``relation_with`` per constraint, on ``P``'s generators (kept by PPL once computed),
    stopping at the first constraint ``P`` does not satisfy; that constraint is moved to the front
    of the list (the list is the caller's own), where the next test of the same ``Q`` starts:
    the states of one location tuple mostly share their constraints and differ in a few, so a
    non-containment is usually settled by the first test.  Exact, for closed and NNC polyhedra
    alike (a strict constraint is satisfied only if ``P`` lies in its open half-space).
    """
    if not _INCLUDED:
        from ppl import Poly_Con_Relation

        _INCLUDED.append(Poly_Con_Relation.is_included())
    inc = _INCLUDED[0]
    for i, c in enumerate(constraints):
        if not P.relation_with(c).implies(inc):
            if i:
                constraints.insert(0, constraints.pop(i))
            return False
    return True
