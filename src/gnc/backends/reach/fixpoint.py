"""The second decision procedure: a polyhedral fixpoint of symbolic forward reachability.

This engine shares nothing with the path engine (:mod:`.paths`) but the IR: it computes the
reachable set of a :class:`~gnc.ir.automaton.System` as a union of symbolic states
``(location tuple, P)`` where ``P`` is a convex NNC polyhedron over all variables (parameters
included, as constant dimensions), with the exact rational polyhedra of the Parma Polyhedra
Library (``pplpy``).  It terminates wherever the union converges, on cyclic models too
(Fischer, the railroad crossing), by a passed/waiting list with inclusion checks against the
states already seen in the same location tuple.

Semantics (HyTech's, see ``docs/semantics.md``)
-----------------------------------------------
*Time.*  In a location tuple with conjoined invariant ``I`` and rate polyhedron
``R = {r : A r <= b}`` (the rate constraints of every automaton, clocks at ``dx = 1``,
discrete variables and parameters at ``dx = 0``, any other variable free where no automaton
constrains it), the time successors of ``P <= I`` are

.. math::  \\operatorname{post}_t(P) = \\bigl(P \\oplus \\operatorname{cone}(R)\\bigr) \\cap I,
           \\qquad \\operatorname{cone}(R) = \\{\\lambda r : \\lambda \\ge 0,\\ r \\in R\\},

exact for convex ``I`` because straight lines at a constant rate ``r in R`` suffice.  The cone is
built from ``R``'s generators (points and closure points become rays); it is exact for the
bounded, closed rate sets of HyTech models and may add closure points for unbounded or strict
rate sets -- harmless for *safe* (an over-approximation) and caught for *unsafe*, which is only
reported with an exact witness.  If ``R`` is empty, time cannot pass: ``post_t(P) = P``.

*Jumps.*  For a label ``l``, every automaton that declares ``l`` must take an ``l``-edge from its
location (one that does not offer it blocks ``l``); unlabelled edges interleave.  The successor
of ``P`` is ``post_t(f(P \\cap G) \\cap I')`` with ``G`` the conjoined guards, ``f`` the
simultaneous affine reset (variables not reset keep their value) and ``I'`` the target invariant.

*Answers.*  *unsafe* needs an exact witness: the symbolic path to the hit is concretised by an
exact rational LP (PPL's ``MIP_Problem``) over entry points, dwell times and displacements
``delta = dwell * rate`` (linear: ``A delta <= b dwell``), maximising the margin ``eps`` of the
strict constraints, and the run is replayed exactly before it is returned.  *safe* needs the
fixpoint: the waiting list emptied with no hit.  A bound (``max_states``, ``timeout``) that stops
the search gives *inconclusive*, never *safe*.  The unsafe parameter region is the union, over
all reached hits, of their projections on the parameters (complete only when the search ends).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product as cartesian
from math import lcm
from typing import Any, Iterable, Literal, Mapping, Sequence

from gnc.ir.automaton import Constraint, LinExpr, RegionDisjunct, System, Transition

FIXED_RATES: dict[str, Fraction] = {"clock": Fraction(1), "discrete": Fraction(0), "parameter": Fraction(0)}
"""Variable kinds whose rate HyTech fixes in every location."""

Verdict = Literal["safe", "unsafe", "inconclusive"]


def available() -> bool:
    """Whether ``pplpy`` (the exact polyhedra this engine needs) can be imported."""
    try:
        import ppl  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------------------------------------
# Results of this engine (converted to the shared result types by :func:`check`).


@dataclass(frozen=True, slots=True)
class WitnessStep:
    """One location tuple of a concrete run: entry state, dwell, exit state, and the jump out.

    ``jump_label`` is ``None`` for an unlabelled jump; ``jump_automata`` names the automata that
    move; both are ``None``/``()`` on the last step (the run ends in the unsafe region).
    """

    locations: tuple[tuple[str, str], ...]
    entry: tuple[tuple[str, Fraction], ...]
    dwell: Fraction
    exit: tuple[tuple[str, Fraction], ...]
    jump_label: str | None = None
    jump_automata: tuple[str, ...] = ()
    is_last: bool = False


@dataclass(frozen=True, slots=True)
class Witness:
    """A concrete run into the unsafe region, exact, replayed before it is returned."""

    parameters: tuple[tuple[str, Fraction], ...]
    steps: tuple[WitnessStep, ...]
    margin: Fraction


@dataclass(frozen=True, slots=True)
class FixpointStats:
    symbolic_states: int
    locations_reached: int
    iterations: int
    seconds: float
    jumps_tried: int


@dataclass(frozen=True, slots=True)
class FixpointOutcome:
    """The engine's answer.

    ``unsafe_parameters`` is a union of conjunctions over the parameters (each a tuple of
    :class:`Constraint`), ``None`` for a model without parameters; it is complete only when
    ``complete`` (the search reached its fixpoint).  ``reason`` says why a search is
    inconclusive.
    """

    verdict: Verdict
    witness: Witness | None
    unsafe_parameters: tuple[tuple[Constraint, ...], ...] | None
    stats: FixpointStats
    complete: bool
    reason: str | None = None
    reached_unsafe: tuple[int, ...] = ()
    reached_locations: tuple[tuple[str, ...], ...] = ()
    #: with ``keep_reach``: the reached set, ``(location tuple, constraints)`` per symbolic state
    reach: tuple[tuple[tuple[str, ...], tuple[Constraint, ...]], ...] = ()

    def reach_contains(self, locs: tuple[str, ...], values: Mapping[str, Fraction]) -> bool:
        """Whether the point ``values`` in location tuple ``locs`` lies in the kept reached set."""
        return any(l == locs and all(c.holds(values) for c in cons) for l, cons in self.reach)


# ---------------------------------------------------------------------------------------------
# Exact conversions between the IR and PPL.


def _scaled(coeffs: Mapping[int, Fraction], const: Fraction) -> tuple[dict[int, int], int]:
    """Multiply ``sum c_i z_i + c0`` by the lcm of its denominators: integer coefficients."""
    m = 1
    for c in list(coeffs.values()) + [const]:
        m = lcm(m, c.denominator)
    return {i: int(c * m) for i, c in coeffs.items() if c != 0}, int(const * m)


def _ppl_expr(coeffs: Mapping[int, int], const: int):
    from ppl import Linear_Expression, Variable

    e = Linear_Expression(const)
    for i, c in coeffs.items():
        e += c * Variable(i)
    return e


def _ppl_constraint(coeffs: Mapping[int, Fraction], const: Fraction, rel: str):
    ic, k = _scaled(coeffs, const)
    e = _ppl_expr(ic, k)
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
class _Space:
    """The dimensions: one per variable of the system, in declaration order."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.names)

    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}


def _constraints_to_ppl(constraints: Iterable[Constraint], index: Mapping[str, int]) -> list:
    out = []
    for c in constraints:
        out.append(_ppl_constraint({index[n]: q for n, q in c.expr.coeffs}, c.expr.const, c.rel))
    return out


def _polyhedron(dim: int, ppl_constraints: Iterable[Any]):
    from ppl import NNC_Polyhedron

    p = NNC_Polyhedron(dim, "universe")
    for c in ppl_constraints:
        p.add_constraint(c)
    return p


def _from_ppl_constraint(c, names: Sequence[str]) -> Constraint:
    coeffs = {names[i]: Fraction(int(a)) for i, a in enumerate(c.coefficients()) if a != 0}
    expr = LinExpr.of(coeffs, Fraction(int(c.inhomogeneous_term())))
    if c.is_equality():
        rel = "="
    elif c.is_strict_inequality():
        rel = ">"
    else:
        rel = ">="
    return Constraint(expr, rel)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# The product automaton, built on the fly.


@dataclass(frozen=True, slots=True)
class _Jump:
    """A joint discrete step of the product: who moves, along which edges, to which tuple."""

    label: str | None
    moves: tuple[tuple[int, Transition], ...]
    target: tuple[str, ...]
    guard: tuple[Constraint, ...]
    resets: tuple[tuple[str, LinExpr], ...]
    consistent: bool


@dataclass
class _LocData:
    invariant: Any  # NNC_Polyhedron
    invariant_constraints: tuple[Constraint, ...]
    rates: tuple[Constraint, ...]  # over derivative names (variable names)
    rate_rays: Any | None  # list of PPL generators of cone(R), None when R is empty
    jumps: tuple[_Jump, ...]
    #: cone(R) from R's generators is exact (R bounded and closed); otherwise time successors are
    #: split into a zero-dwell and a positive-dwell piece (see :func:`_time_pieces`)
    closed_bounded: bool = True


class _Product:
    """Location-tuple data of the parallel composition, computed once per tuple."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.automata = system.automata
        self.space = _Space(tuple(v.name for v in system.variables), tuple(v.kind for v in system.variables))
        self.index = self.space.index()
        self.label_owners: dict[str, tuple[int, ...]] = {}
        for i, a in enumerate(self.automata):
            for lab in a.synclabs:
                self.label_owners.setdefault(lab, ())
                self.label_owners[lab] += (i,)
        self._cache: dict[tuple[str, ...], _LocData] = {}

    def data(self, locs: tuple[str, ...]) -> _LocData:
        d = self._cache.get(locs)
        if d is None:
            d = self._build(locs)
            self._cache[locs] = d
        return d

    def _build(self, locs: tuple[str, ...]) -> _LocData:
        inv: list[Constraint] = []
        rates: list[Constraint] = []
        for a, name in zip(self.automata, locs):
            loc = a.location(name)
            inv.extend(loc.invariant)
            rates.extend(loc.rates)
        for name, kind in zip(self.space.names, self.space.kinds):
            if kind in FIXED_RATES:
                rates.append(Constraint(LinExpr.of({name: 1}, -FIXED_RATES[kind]), "="))
        invariant = _polyhedron(self.space.dim, _constraints_to_ppl(inv, self.index))
        R = _polyhedron(self.space.dim, _constraints_to_ppl(rates, self.index))
        closed_bounded = R.is_empty() or (R.is_bounded() and R.is_topologically_closed())
        return _LocData(invariant, tuple(inv), tuple(rates), self._cone(rates), tuple(self._jumps(locs)),
                        closed_bounded)

    def _cone(self, rates: Sequence[Constraint]):
        """Generators of cone(R) as rays/lines, or ``None`` when R is empty (time cannot pass)."""
        from ppl import line, ray

        R = _polyhedron(self.space.dim, _constraints_to_ppl(rates, self.index))
        if R.is_empty():
            return None
        out = []
        for g in R.minimized_generators():
            e = _ppl_expr({i: int(c) for i, c in enumerate(g.coefficients()) if c != 0}, 0)
            if g.is_line():
                out.append(line(e))
            elif not e.is_zero():
                out.append(ray(e))  # points, closure points and rays all give directions
        return out

    def _jumps(self, locs: tuple[str, ...]) -> Iterable[_Jump]:
        for i, (a, name) in enumerate(zip(self.automata, locs)):
            for t in a.location(name).transitions:
                if t.label is None:
                    yield self._joint(None, ((i, t),), locs)
        for lab, owners in self.label_owners.items():
            choices = []
            for i in owners:
                edges = [t for t in self.automata[i].location(locs[i]).transitions if t.label == lab]
                if not edges:
                    break  # an owner that does not offer the label blocks it (HyTech)
                choices.append([(i, t) for t in edges])
            else:
                for combo in cartesian(*choices):
                    yield self._joint(lab, tuple(combo), locs)

    def _joint(self, label: str | None, moves: tuple[tuple[int, Transition], ...], locs) -> _Jump:
        target = list(locs)
        guard: list[Constraint] = []
        resets: dict[str, LinExpr] = {}
        consistent = True
        for i, t in moves:
            target[i] = t.target
            guard.extend(t.guard)
            for r in t.resets:
                if r.var in resets:
                    # Two automata assign the same variable on a joint jump: both hold, so the
                    # assigned values must agree (a constraint on the pre-state).
                    diff = resets[r.var] - r.expr
                    if diff.is_constant():
                        consistent = consistent and diff.const == 0
                    else:
                        guard.append(Constraint(LinExpr.of(diff.coeffs, diff.const), "="))
                else:
                    resets[r.var] = r.expr
        return _Jump(label, moves, tuple(target), tuple(guard), tuple(sorted(resets.items())), consistent)

    def all_tuples(self, disjunct: RegionDisjunct) -> Iterable[tuple[str, ...]]:
        """Location tuples matching a region disjunct (unnamed automata: any location)."""
        fixed = dict(disjunct.locations)
        per = []
        for a in self.automata:
            if a.name in fixed:
                per.append([fixed[a.name]])
            else:
                per.append(list(a.location_names))
        return cartesian(*per)


# ---------------------------------------------------------------------------------------------
# Polyhedral operations.


def _from_generators(gs, dim: int):
    """An NNC polyhedron of exactly ``dim`` dimensions from generators.

    ``NNC_Polyhedron(gs)`` would infer the dimension from the highest non-zero coefficient, and
    embedding the missing ones would leave them unconstrained instead of at their zero value.
    """
    from ppl import NNC_Polyhedron

    P = NNC_Polyhedron(dim, "empty")
    P.add_generators(gs)
    return P


def _elapse(P, rays):
    """``P (+) cone(R)`` from generators; ``rays is None``: time cannot pass."""
    from ppl import Generator_System, NNC_Polyhedron

    if rays is None or not rays or P.is_empty():
        return NNC_Polyhedron(P)
    gs = Generator_System()
    for g in P.minimized_generators():
        gs.insert(g)
    for r in rays:
        gs.insert(r)
    return _from_generators(gs, P.space_dimension())


def _positive_elapse(P, rates: Sequence[Constraint], index: Mapping[str, int], dim: int):
    """``{p + t r : p in P, t > 0, r in R}`` exactly, by projecting a lifted polyhedron.

    Dimensions ``y`` (0..n-1, kept), ``x`` (n..2n-1), ``delta`` (2n..3n-1), ``t`` (3n):
    ``x in P``, ``A delta REL b t`` (the homogenised rate constraints, strictness kept, exact for
    ``t > 0``), ``t > 0``, ``y = x + delta``; PPL's removal of the higher dimensions is the exact
    existential projection.
    """
    from ppl import Linear_Expression, Variable

    n = dim
    Z = _polyhedron(3 * n + 1, ())
    for c in P.minimized_constraints():
        e = Linear_Expression(c.inhomogeneous_term())
        for i, a in enumerate(c.coefficients()):
            if a != 0:
                e += a * Variable(n + i)
        Z.add_constraint(e == 0 if c.is_equality() else (e > 0 if c.is_strict_inequality() else e >= 0))
    for c in rates:
        coeffs = {2 * n + index[v]: q for v, q in c.expr.coeffs}
        if c.expr.const != 0:
            coeffs[3 * n] = c.expr.const
        Z.add_constraint(_ppl_constraint(coeffs, Fraction(0), c.rel))
    Z.add_constraint(Variable(3 * n) > 0)
    for i in range(n):
        Z.add_constraint(Variable(i) - Variable(n + i) - Variable(2 * n + i) == 0)
    Z.remove_higher_space_dimensions(n)
    return Z


def _time_pieces(P, data: "_LocData", index: Mapping[str, int], dim: int) -> list[tuple[str, Any]]:
    """The time successors of ``P`` (inside the invariant) as ``(dwell mode, polyhedron)`` pieces.

    ``"any"``: one exact piece ``P (+) cone(R)`` (``R`` bounded and closed); ``"zero"`` and
    ``"positive"``: ``P`` itself and the positive-time successors, when ``cone(R)`` from
    generators would add closure points (``R`` unbounded or with strict constraints).
    """
    if data.rate_rays is None:
        return [("zero", P)]
    if data.closed_bounded:
        return [("any", _intersect(_elapse(P, data.rate_rays), data.invariant))]
    pos = _intersect(_positive_elapse(P, data.rates, index, dim), data.invariant)
    pieces = [("zero", P)]
    if not pos.is_empty():
        pieces.append(("positive", pos))
    return pieces


def _affine_image(P, resets: Sequence[tuple[str, LinExpr]], index: Mapping[str, int], dim: int):
    """The image of ``P`` under the simultaneous reset ``x_v := e_v(x)`` (others unchanged)."""
    from ppl import Generator_System, NNC_Polyhedron, closure_point, line, point, ray

    if not resets or P.is_empty():
        return NNC_Polyhedron(P)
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
        expr = _ppl_expr(ints, 0)
        if g.is_point():
            gs.insert(point(expr, int(div * m)))
        elif g.is_closure_point():
            gs.insert(closure_point(expr, int(div * m)))
        elif g.is_ray():
            if not expr.is_zero():
                gs.insert(ray(expr))
        elif not expr.is_zero():
            gs.insert(line(expr))
    return _from_generators(gs, dim)


def _intersect(P, Q):
    from ppl import NNC_Polyhedron

    R = NNC_Polyhedron(P)
    R.intersection_assign(Q)
    return R


# ---------------------------------------------------------------------------------------------
# The search.


@dataclass
class _State:
    locs: tuple[str, ...]
    poly: Any
    parent: int | None
    jump: _Jump | None
    init: RegionDisjunct | None
    depth: int
    mode: str = "any"  #: the dwell of this state's time piece: "any", "zero" or "positive"
    dead: bool = False


@dataclass
class _Search:
    """The passed list: per location tuple, the stored states, indexed by their discrete values.

    ``P <= Q`` requires every discrete variable that ``P`` fixes to lie in ``Q``'s range, and a
    discrete variable that ``P`` leaves free to be free in ``Q`` too; states are filed under the
    tuple of their fixed discrete values (``None`` where not fixed), and a new state is compared
    only with the states filed under its key with some entries widened to ``None`` (an index,
    not an approximation).  Counters, modes and ids kept in discrete variables then cost one
    bucket each instead of a scan of all states of the location tuple.
    """

    product: _Product
    states: list[_State] = field(default_factory=list)
    passed: dict[tuple[str, ...], dict[tuple, list[int]]] = field(default_factory=dict)
    jumps_tried: int = 0
    discrete_dims: tuple[int, ...] = ()

    def key(self, poly) -> tuple:
        from ppl import Linear_Expression, Variable

        out = []
        for i in self.discrete_dims:
            e = Linear_Expression(Variable(i))
            lo, hi = poly.minimize(e), poly.maximize(e)
            if lo["bounded"] and hi["bounded"] and lo["inf_n"] * hi["sup_d"] == hi["sup_n"] * lo["inf_d"]:
                out.append(Fraction(int(lo["inf_n"]), int(lo["inf_d"])))
            else:
                out.append(None)
        return tuple(out)

    def add(self, st: _State) -> bool:
        """Store ``st`` unless an earlier state of its tuple contains it; retire the ones it contains."""
        buckets = self.passed.setdefault(st.locs, {})
        key = self.key(st.poly) if self.discrete_dims else ()
        fixed = [i for i, v in enumerate(key) if v is not None]
        if len(fixed) <= 8:
            candidates = []
            for mask in range(1 << len(fixed)):
                k = list(key)
                for b, i in enumerate(fixed):
                    if mask >> b & 1:
                        k[i] = None
                candidates.append(tuple(k))
        else:  # too many patterns: compare with every state of the tuple
            candidates = list(buckets)
        for k in candidates:
            for j in buckets.get(k, ()):
                if self.states[j].poly.contains(st.poly):
                    return False
        same = buckets.setdefault(key, [])
        keep = []
        for j in same:
            if st.poly.contains(self.states[j].poly):
                self.states[j].dead = True  # its successors are among st's
            else:
                keep.append(j)
        keep.append(len(self.states))
        buckets[key] = keep
        self.states.append(st)
        return True


def _unsafe_targets(product: _Product, system: System):
    """Per unsafe disjunct: its location pattern and its polyhedron."""
    out = []
    for n, d in enumerate(system.unsafe.disjuncts):
        pattern = {}
        ok = True
        for aut, loc in d.locations:
            idx = next((i for i, a in enumerate(product.automata) if a.name == aut), None)
            if idx is None:
                ok = False
                break
            if idx in pattern and pattern[idx] != loc:
                ok = False  # two different locations of one automaton: the disjunct is empty
                break
            pattern[idx] = loc
        if ok:
            out.append((n, d, pattern, _polyhedron(product.space.dim, _constraints_to_ppl(d.constraints, product.index))))
    return out


def explore(system: System, max_states: int = 100_000, timeout: float | None = None,
            keep_reach: bool = False) -> FixpointOutcome:
    """Run the fixpoint on ``system`` and return this engine's :class:`FixpointOutcome`.

    Parameters
    ----------
    system
        A validated system (``system.validate()`` returned no error).
    max_states
        Bound on the stored symbolic states; reaching it makes the answer *inconclusive*
        unless an exact counterexample was already found.
    timeout
        Wall-clock seconds before giving up (then *inconclusive*, or *unsafe* with a witness).
    keep_reach
        Return the reached set too (as IR constraints; for tests and tools).
    """
    from ppl import NNC_Polyhedron

    t0 = time.perf_counter()
    product = _Product(system)
    space = product.space
    guards: dict[int, list] = {}  # PPL constraints of each joint jump's guard (jumps are cached per tuple)
    search = _Search(product, discrete_dims=tuple(
        i for i, k in enumerate(space.kinds) if k == "discrete"))
    targets = _unsafe_targets(product, system)
    params = system.parameters
    waiting: deque[int] = deque()
    hits: list[tuple[int, Any, RegionDisjunct]] = []
    reached_unsafe: set[int] = set()
    reason: str | None = None

    for d in system.initial.disjuncts:
        init_poly = _polyhedron(space.dim, _constraints_to_ppl(d.constraints, product.index))
        for locs in product.all_tuples(d):
            data = product.data(tuple(locs))
            P = _intersect(init_poly, data.invariant)
            if P.is_empty():
                continue
            for mode, piece in _time_pieces(P, data, product.index, space.dim):
                st = _State(tuple(locs), piece, None, None, d, 0, mode)
                if search.add(st):
                    waiting.append(len(search.states) - 1)

    iterations = 0
    complete = True
    early: Witness | None = None
    while waiting:
        if len(search.states) >= max_states:
            complete, reason = False, f"the bound of {max_states} symbolic states was reached"
            break
        if timeout is not None and time.perf_counter() - t0 > timeout:
            complete, reason = False, f"the time limit of {timeout} s was reached"
            break
        k = waiting.popleft()
        st = search.states[k]
        iterations = max(iterations, st.depth + 1)
        for n, d, pattern, U in targets:
            if all(st.locs[i] == loc for i, loc in pattern.items()):
                Q = _intersect(st.poly, U)
                if not Q.is_empty():
                    hits.append((k, Q, d))
                    reached_unsafe.add(n)
                    if not params and early is None:
                        # no parameter region to complete: the first exact witness settles it
                        early = concretise(system, product, search, k, d)
        if early is not None:
            complete = False
            break
        if st.dead:
            continue
        data = product.data(st.locs)
        for jump in data.jumps:
            if not jump.consistent:
                continue
            search.jumps_tried += 1
            G = NNC_Polyhedron(st.poly)
            if jump.guard:
                guard = guards.get(id(jump))
                if guard is None:
                    guard = guards[id(jump)] = _constraints_to_ppl(jump.guard, product.index)
                for c in guard:
                    G.add_constraint(c)
                if G.is_empty():
                    continue
            P = _affine_image(G, jump.resets, product.index, space.dim)
            tdata = product.data(jump.target)
            P.intersection_assign(tdata.invariant)
            if P.is_empty():
                continue
            for mode, piece in _time_pieces(P, tdata, product.index, space.dim):
                nst = _State(jump.target, piece, k, jump, None, st.depth + 1, mode)
                if search.add(nst):
                    waiting.append(len(search.states) - 1)

    stats = lambda: FixpointStats(  # noqa: E731 -- computed at the very end, after concretisation
        len(search.states), len(search.passed), iterations, time.perf_counter() - t0, search.jumps_tried)

    unsafe_params = _parameter_region(hits, space, params) if params else None
    witness = early
    for k, Q, d in hits if witness is None else ():
        witness = concretise(system, product, search, k, d)
        if witness is not None:
            break
    extra: dict[str, Any] = dict(reached_unsafe=tuple(sorted(reached_unsafe)), reached_locations=tuple(search.passed))
    if keep_reach:
        extra["reach"] = tuple(
            (st.locs, tuple(_from_ppl_constraint(c, space.names) for c in st.poly.minimized_constraints()))
            for st in search.states)
    if witness is not None:
        return FixpointOutcome("unsafe", witness, unsafe_params, stats(), complete, reason, **extra)
    if hits:
        return FixpointOutcome("inconclusive", None, unsafe_params, stats(), complete,
                               "the unsafe region is reached only in the closure of the computed states; "
                               "no exact witness exists along the symbolic paths found", **extra)
    if not complete:
        return FixpointOutcome("inconclusive", None, unsafe_params, stats(), False, reason, **extra)
    return FixpointOutcome("safe", None, unsafe_params, stats(), True, None, **extra)


def _parameter_region(hits, space: _Space, params: Sequence[str]) -> tuple[tuple[Constraint, ...], ...]:
    """Project every hit on the parameters; drop pieces contained in others."""
    from ppl import NNC_Polyhedron, Variable

    keep_dims = {i for i, n in enumerate(space.names) if n in params}
    pieces: list[Any] = []
    for _, Q, _ in hits:
        R = NNC_Polyhedron(Q)
        for i in range(space.dim):
            if i not in keep_dims:
                R.unconstrain(Variable(i))
        if any(p.contains(R) for p in pieces):
            continue
        pieces = [p for p in pieces if not R.contains(p)] + [R]
    out = []
    for R in pieces:
        out.append(tuple(_from_ppl_constraint(c, space.names) for c in R.minimized_constraints()))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# Concretisation: an exact run along a symbolic path.


def _path(search: _Search, k: int) -> list[_State]:
    out = []
    j: int | None = k
    while j is not None:
        out.append(search.states[j])
        j = search.states[j].parent
    return out[::-1]


def concretise(system: System, product: _Product, search: _Search, k: int, target: RegionDisjunct) -> Witness | None:
    """An exact rational run along the symbolic path to state ``k`` that ends in ``target``.

    Unknowns per step ``j``: entry ``e_j`` (n), displacement ``delta_j`` (n), dwell ``d_j``; one
    margin ``eps`` shared by all strict constraints, maximised in ``[0, 1]``.  Linear:
    ``e_j, e_j + delta_j in I_j``; ``A delta_j <= b d_j`` for the rate set ``R_j = {A r <= b}``;
    ``G_j(e_j + delta_j)``; ``e_{j+1} = f_j(e_j + delta_j)``; ``e_0`` in the initial disjunct;
    the last exit in ``target``.  Solved exactly (PPL's MIP solver over the rationals).
    """
    path = _path(search, k)
    names = product.space.names
    n = len(names)
    steps = len(path)
    width = 2 * n + 1
    eps = steps * width

    def e(j: int, v: str) -> int:
        return j * width + product.index[v]

    def dl(j: int, v: str) -> int:
        return j * width + n + product.index[v]

    def dw(j: int) -> int:
        return j * width + 2 * n

    rows: list[tuple[dict[int, Fraction], Fraction, str]] = []

    def add(coeffs: dict[int, Fraction], const: Fraction, rel: str) -> None:
        rows.append((coeffs, const, rel))

    def at(c: Constraint, base: Mapping[str, list[tuple[int, Fraction]]]) -> None:
        coeffs: dict[int, Fraction] = {}
        for name, q in c.expr.coeffs:
            for dim, w in base[name]:
                coeffs[dim] = coeffs.get(dim, Fraction(0)) + q * w
        add(coeffs, c.expr.const, c.rel)

    def entry_of(j: int) -> dict[str, list[tuple[int, Fraction]]]:
        return {v: [(e(j, v), Fraction(1))] for v in names}

    def exit_of(j: int) -> dict[str, list[tuple[int, Fraction]]]:
        return {v: [(e(j, v), Fraction(1)), (dl(j, v), Fraction(1))] for v in names}

    init = path[0].init
    assert init is not None
    for c in init.constraints:
        at(c, entry_of(0))
    forced_dwell: set[int] = set()
    for j, st in enumerate(path):
        data = product.data(st.locs)
        for c in data.invariant_constraints:
            at(c, entry_of(j))
            at(c, exit_of(j))
        add({dw(j): Fraction(1)}, Fraction(0), ">=")
        if st.mode == "positive":
            forced_dwell.add(j)
        if data.rate_rays is None or st.mode == "zero":
            add({dw(j): Fraction(1)}, Fraction(0), "=")
            for v in names:
                add({dl(j, v): Fraction(1)}, Fraction(0), "=")
        else:
            for c in data.rates:
                coeffs = {dl(j, v): q for v, q in c.expr.coeffs}
                if c.expr.const != 0:
                    coeffs[dw(j)] = c.expr.const
                # Homogenised: exact for a positive dwell, strictness kept (the margin applies).
                add(coeffs, Fraction(0), c.rel if st.mode == "positive" else
                    {"<": "<=", ">": ">="}.get(c.rel, c.rel))
        if j + 1 < steps:
            jump = path[j + 1].jump
            assert jump is not None
            for c in jump.guard:
                at(c, exit_of(j))
            assigned = dict(jump.resets)
            for v in names:
                if v in assigned:
                    expr = assigned[v]
                    coeffs = {e(j + 1, v): Fraction(1)}
                    for name, q in expr.coeffs:
                        for dim, w in exit_of(j)[name]:
                            coeffs[dim] = coeffs.get(dim, Fraction(0)) - q * w
                    add(coeffs, -expr.const, "=")
                else:
                    add({e(j + 1, v): Fraction(1), e(j, v): Fraction(-1), dl(j, v): Fraction(-1)}, Fraction(0), "=")
    for c in target.constraints:
        at(c, exit_of(steps - 1))

    for _attempt in range(steps + 1):
        sol = _solve_margin(rows, forced_dwell, dw, eps)
        if sol is None:
            return None
        values, margin = sol
        bad = [j for j in range(steps) if values[dw(j)] == 0
               and any(values[dl(j, v)] != 0 for v in names)]
        if not bad:
            break
        forced_dwell.update(bad)  # a zero dwell with a displacement: insist on time passing
    else:
        return None

    out_steps = []
    for j, st in enumerate(path):
        entry = tuple((v, values[e(j, v)]) for v in names)
        ex = tuple((v, values[e(j, v)] + values[dl(j, v)]) for v in names)
        label, movers = None, ()
        last = j + 1 == steps
        if not last:
            jump = path[j + 1].jump
            label = jump.label
            movers = tuple(product.automata[i].name for i, _ in jump.moves)
        locs = tuple((a.name, l) for a, l in zip(product.automata, st.locs))
        out_steps.append(WitnessStep(locs, entry, values[dw(j)], ex, label, movers, last))
    params = tuple((p, values[e(0, p)]) for p in system.parameters)
    w = Witness(params, tuple(out_steps), margin)
    problems = replay(system, w, target)
    if problems:
        return None
    return w


def _solve_margin(rows, forced_dwell: set[int], dw, eps: int):
    """Maximise ``eps`` over ``rows`` (strict rows get ``+ eps`` slack); exact. ``None``: infeasible."""
    from ppl import MIP_Problem, Variable

    dim = eps + 1
    mip = MIP_Problem(dim)
    has_strict = False
    for coeffs, const, rel in rows:
        c = dict(coeffs)
        if rel in ("<", ">"):
            has_strict = True
            # e < 0  ->  e + eps <= 0 ;  e > 0  ->  e - eps >= 0
            c[eps] = c.get(eps, Fraction(0)) + (1 if rel == "<" else -1)
            rel = "<=" if rel == "<" else ">="
        mip.add_constraint(_ppl_constraint(c, const, rel))
    for j in forced_dwell:
        mip.add_constraint(_ppl_constraint({dw(j): Fraction(1), eps: Fraction(-1)}, Fraction(0), ">="))
        has_strict = True
    mip.add_constraint(Variable(eps) >= 0)
    mip.add_constraint(Variable(eps) <= 1)
    mip.set_objective_function(Variable(eps))
    mip.set_optimization_mode("maximization")
    status = mip.solve()["status"]
    if status != "optimized":
        return None
    pt = mip.optimizing_point()
    div = Fraction(int(pt.divisor()))
    coef = [Fraction(int(c)) for c in pt.coefficients()] + [Fraction(0)] * dim
    values = [coef[i] / div for i in range(dim)]
    margin = values[eps]
    if has_strict and margin <= 0:
        return None
    return values, margin


# ---------------------------------------------------------------------------------------------
# Exact replay (used on every witness before it is returned, and by the tests).


def replay(system: System, witness: Witness, target: RegionDisjunct | None = None) -> list[str]:
    """Check a run exactly against ``system``'s semantics; the list of violations (empty: valid).

    Checks: the first entry in an initial disjunct; per step, entry and exit in the invariant,
    ``dwell >= 0`` and a constant rate ``(exit - entry)/dwell`` in the rate set (no displacement
    when ``dwell = 0``, none at all where time cannot pass); each jump a legal joint move (every
    owner of its label moves, the guards hold at the exit, the next entry is the reset image);
    parameters constant; the last exit in ``target`` (or in some unsafe disjunct).
    """
    product = _Product(system)
    names = product.space.names
    problems: list[str] = []
    if not witness.steps:
        return ["the run has no step"]
    order = [a.name for a in product.automata]

    def tup(step: WitnessStep) -> tuple[str, ...]:
        d = dict(step.locations)
        return tuple(d.get(a, "?") for a in order)

    def holds(cs: Iterable[Constraint], vals: Mapping[str, Fraction]) -> bool:
        return all(c.holds(vals) for c in cs)

    first = witness.steps[0]
    entry0 = dict(first.entry)
    if not any(all(dict(first.locations).get(a) == l for a, l in d.locations) and holds(d.constraints, entry0)
               for d in system.initial.disjuncts):
        problems.append("step 0: the entry is not in the initial region")
    for p, v in witness.parameters:
        if entry0.get(p) != v:
            problems.append(f"parameter {p}: the valuation differs from the run's")
    for j, step in enumerate(witness.steps):
        locs = tup(step)
        try:
            data = product.data(locs)
        except KeyError as exc:
            problems.append(f"step {j}: {exc}")
            break
        entry, ex = dict(step.entry), dict(step.exit)
        if not holds(data.invariant_constraints, entry):
            problems.append(f"step {j}: the entry violates the invariant")
        if not holds(data.invariant_constraints, ex):
            problems.append(f"step {j}: the exit violates the invariant")
        if step.dwell < 0:
            problems.append(f"step {j}: negative dwell")
        disp = {v: ex[v] - entry[v] for v in names}
        if step.dwell == 0 or data.rate_rays is None:
            if any(disp[v] != 0 for v in names) or (data.rate_rays is None and step.dwell != 0):
                problems.append(f"step {j}: the state changes without time passing")
        else:
            rate = {v: disp[v] / step.dwell for v in names}
            if not holds(data.rates, rate):
                problems.append(f"step {j}: the rate {rate} is not allowed")
        if j + 1 < len(witness.steps):
            nxt = witness.steps[j + 1]
            target_locs = tup(nxt)
            movers = set(step.jump_automata)
            idx = {a: i for i, a in enumerate(order)}
            moved = [i for i in range(len(order)) if locs[i] != target_locs[i]]
            if not set(order[i] for i in moved) <= movers:
                problems.append(f"step {j}: an automaton changes location without moving")
            found = False
            for jump in data.jumps:
                if jump.label != step.jump_label or jump.target != target_locs or not jump.consistent:
                    continue
                if set(product.automata[i].name for i, _ in jump.moves) != movers:
                    continue
                if not holds(jump.guard, ex):
                    continue
                image = dict(ex)
                for v, expr in jump.resets:
                    image[v] = expr.evaluate(ex)
                if all(image[v] == dict(nxt.entry)[v] for v in names):
                    found = True
                    break
            if not found:
                problems.append(f"step {j}: no joint transition leads from the exit to the next entry")
            del idx
    last = witness.steps[-1]
    regions = [target] if target is not None else list(system.unsafe.disjuncts)
    lex = dict(last.exit)
    if not any(all(dict(last.locations).get(a) == l for a, l in d.locations) and holds(d.constraints, lex)
               for d in regions):
        problems.append("the last exit is not in the unsafe region")
    return problems


# ---------------------------------------------------------------------------------------------
# The shared answer type.


def check(system: System, max_states: int = 100_000, timeout: float | None = None):
    """Decide ``system``'s safety question with the polyhedral fixpoint.

    Returns a :class:`~gnc.backends.reach.result.CheckResult` (``stats.engine == "fixpoint"``),
    the same type as the path engine's, so the two can be compared verdict by verdict.  Raises
    :class:`ImportError` when ``pplpy`` is not installed (see :func:`available`).
    """
    from gnc.backends.reach.result import CheckResult, Counterexample, Jump, Stats, Step

    out = explore(system, max_states=max_states, timeout=timeout)
    cex = None
    if out.witness is not None:
        steps = tuple(
            Step(s.locations, s.entry, s.dwell, s.exit,
                 None if s.is_last else Jump(s.jump_label, s.jump_automata))
            for s in out.witness.steps)
        cex = Counterexample(out.witness.parameters, steps, _disjunct_index(system, out.witness))
    st = out.stats
    total = 1
    for a in system.automata:
        total *= max(1, len(a.locations))
    stats = Stats(symbolic_states=st.symbolic_states, locations_reached=st.locations_reached,
                  locations_total=total, iterations=st.iterations, seconds=st.seconds, engine="fixpoint",
                  extra=(("jumps_tried", st.jumps_tried),))
    return CheckResult(
        verdict=out.verdict,
        counterexample=cex,
        unsafe_parameters=out.unsafe_parameters,
        unsafe_parameters_complete=out.complete,
        stats=stats,
        reason=out.reason or "",
        reached_unsafe=frozenset(out.reached_unsafe),
        reached_locations=frozenset(out.reached_locations),
    )


def _disjunct_index(system: System, witness: Witness) -> int:
    last = witness.steps[-1]
    locs, values = dict(last.locations), dict(last.exit)
    for i, d in enumerate(system.unsafe.disjuncts):
        if all(locs.get(a) == l for a, l in d.locations) and all(c.holds(values) for c in d.constraints):
            return i
    return -1
