"""Time-lock freedom of the whole reachable set, from the over-approximation's hulls.

A *stuck state* is a reachable state ``(l, v)`` from which time cannot pass and no move is
enabled (a move back to the same state -- same tuple, nothing changed -- does not count: it leads
to the same stuck state).  The vacuity probe (:mod:`.probe`) judges time-locks per symbolic state
of a bounded path exploration: a state some of whose points are stuck while others can move (a
*partial* time-lock) is missed there, and beyond the probe's bound nothing is claimed.  This
module decides the question for every reachable state:

1. **Stuck points of a convex set** (:meth:`TupleData.stuck`).  For a tuple with invariant
   ``I = {a_i.x <= b_i}`` (strict ones ``<``, an equality as two) and rate set ``R``, time can
   pass from ``v in I`` iff some ``r in R`` has ``a_i.r <= 0`` for every constraint tight at
   ``v``.  So the points from which it cannot are the union, over the *blocking* sets ``S``
   (``{r in R : a_i.r <= 0, i in S}`` empty; minimal ones found by a depth-first walk over the
   non-empty faces), of the faces ``I & {a_i.x = b_i, i in S}``; the stuck ones are those where
   no move's *enabled set* (guard, agreeing double assignments, and the preimage of the target
   invariant under the reset) holds: the face minus the union of the enabled sets, as a list of
   disjoint convex pieces.
   *Strict invariants* allow a time-lock without a stuck point: under ``x < 6, dx = 1`` the dwell
   approaches a supremum it never reaches.  Then the supremum point ``v*`` lies on the closure of
   a face of a blocking set that contains a strict constraint, and no point of ``H & I`` near it
   enables a move; conservatively, such a closure point is a *limit candidate* unless it lies in
   the interior of some move's enabled set (relative to the constraints the whole set satisfies).
2. **Hulls** (:func:`check`).  Phase 1's buckets (:mod:`.overapprox`) contain every reachable
   state, so no stuck point and no limit candidate in any hull *proves* that no reachable state is
   stuck.  A hull's stuck points are only candidates.
3. **Confirmation.**  The exact fixpoint (:func:`.search.explore`), restricted to the candidate
   tuples and the tuples that reach them in the hulls' location graph (then it computes exactly
   the reachable states of those tuples), gives exact symbolic states; a stuck point of one of
   them is a reachable stuck state: a *time-lock* (``HY202``), reported with the tuple, a concrete
   valuation and the parameter region where it happens.  When the exact search completes without
   one, the candidate is refuted; when it stops at its bound, or only a limit candidate remains
   (a supremum that is not reached cannot be confirmed pointwise), the answer is a *possible
   time-lock* (``HY204``).

A goal network's *safe* is inconclusive under either (:func:`.guards.vacuity_guard`); a HyTech
model gets the warnings.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from gnc.backends.reach.polyhedra import difference
from gnc.ir.automaton import Constraint, LinExpr, System

#: faces visited per bucket before the walk gives up (then the bucket is a candidate as a whole)
MAX_FACES = 400
#: convex pieces of one face minus the enabled sets before the subtraction stops (over-approximating)
MAX_PIECES = 64
#: the exact confirmation's bound on symbolic states (also bounded by the caller's seconds)
CONFIRM_STATES = 20_000


@dataclass
class Piece:
    """A convex set of stuck points (``limit``: closure points on a strict invariant face).

    ``exact``: every point is stuck (the subtraction of the enabled sets was not cut short).
    """

    poly: Any
    limit: bool
    exact: bool = True


@dataclass
class Lock:
    """Stuck states found in one location tuple."""

    locs: tuple[str, ...]
    pieces: list[Piece]
    confirmed: bool
    point: dict[str, Fraction] | None = None
    #: the parameter valuations for which it happens (union of conjunctions); ``None``: no parameters
    parameters: tuple[tuple[Constraint, ...], ...] | None = None


@dataclass
class TimelockOutcome:
    """The answer of :func:`check`.

    ``proved``: no reachable state is stuck (and no limit candidate): a proof.  ``locks``: the
    confirmed time-locks; ``possible``: the candidates neither confirmed nor refuted; ``reason``
    says why nothing could be proved when the hulls were not available.
    """

    proved: bool
    locks: list[Lock] = field(default_factory=list)
    possible: list[Lock] = field(default_factory=list)
    reason: str = ""
    candidates: int = 0
    seconds: float = 0.0
    #: the parameter valuations where some hull has a candidate (outside them: no time-lock)
    candidate_parameters: tuple[tuple[Constraint, ...], ...] | None = None


class TupleData:
    """Per location tuple: the invariant's rows, the rate set, the moves' enabled sets."""

    def __init__(self, product, locs: tuple[str, ...], pre: dict | None = None) -> None:
        from ppl import Linear_Expression, Variable

        from gnc.backends.reach.polyhedra import polyhedron

        self.locs = locs
        data = product.data(locs)
        dim, index = product.space.dim, product.index
        self.dim = dim
        self.invariant = data.invariant
        self.rates = polyhedron(dim, product.ppl(data.rates))
        self.time_stopped = self.rates.is_empty()
        # rows a.x <= b (or <): (face a.x = b, direction a.r <= 0, strict)
        self.rows: list[tuple[Any, Any, bool]] = []
        for c in data.invariant_constraints:
            forms = [c.expr] if c.rel in ("<", "<=") else [-c.expr] if c.rel in (">", ">=") else [c.expr, -c.expr]
            for e in forms:
                linear = Linear_Expression(0)
                coeffs, const = _scaled(e)
                for n, q in coeffs.items():
                    linear += q * Variable(index[n])
                if not self.time_stopped:
                    got = self.rates.maximize(linear)
                    if got["bounded"] and got["sup_n"] <= 0:
                        continue  # no rate increases it: it never stops time
                self.rows.append((linear + const == 0, linear <= 0, c.strict))
        self._blocks: dict[tuple[int, ...], bool] = {}
        # the rows that stop time on their own first: the walk then finds them before the sets
        # that contain them (which are not minimal), and leaves those out
        alone = [self._blocking((i,)) for i in range(len(self.rows))]
        self.rows = [r for r, a in zip(self.rows, alone) if a] + [r for r, a in zip(self.rows, alone) if not a]
        self.singles = frozenset(range(sum(alone)))
        self._blocks = {}
        self._product, self._jumps = product, data.jumps
        self._pre = {} if pre is None else pre  # shared by the tuples of one check: see _preimage
        self._enabled: list[list] | None = None

    @property
    def enabled(self) -> list[list]:
        """Per move (but the identities): guard, agreement, and the target invariant's preimage
        under the reset, as PPL constraints (built when a face first needs them)."""
        if self._enabled is None:
            product = self._product
            self._enabled = []
            for jump in self._jumps:
                if not jump.consistent or _identity(jump, self.locs):
                    continue
                self._enabled.append(_guard(product, jump) + _preimage(product, jump, self._pre))
        return self._enabled

    def _blocking(self, S: tuple[int, ...]) -> bool:
        """``{r in R : a_i.r <= 0, i in S}`` is empty: where the rows ``S`` are tight, time cannot pass."""
        got = self._blocks.get(S)
        if got is None:
            from ppl import NNC_Polyhedron

            C = NNC_Polyhedron(self.rates)
            for i in S:
                C.add_constraint(self.rows[i][1])
            got = self._blocks[S] = C.is_empty()
        return got

    def stuck(self, H, limits: bool = True) -> list[Piece] | None:
        """The stuck points of ``H`` (a subset of this tuple's invariant or of its closure), as
        pieces; ``None``: the walk was too long.

        ``limits``: also the closure candidates of strict invariant faces.
        """
        from ppl import NNC_Polyhedron

        from gnc.backends.reach.polyhedra import closure

        # H lies in the invariant (a hull's buckets and the exact states do; a closed hull in its
        # closure, whose extra points only add candidates), and it is never modified here
        Z0 = H
        if self.time_stopped:
            return self._subtract(Z0, limit=False)
        out: list[Piece] = []
        strict_rows = any(s for _, _, s in self.rows)
        C0 = None
        if limits and strict_rows:
            C0 = NNC_Polyhedron(closure(H))
            C0.intersection_assign(NNC_Polyhedron(closure(self.invariant)))
        visited = 0
        stack: list[tuple[int, tuple[int, ...], Any, Any]] = [(0, (), Z0, C0)]
        rows = len(self.rows)
        found: list[frozenset] = []  # the blocking sets of more than one row found so far
        while stack:
            start, S, Z, C = stack.pop()
            # every set below extends S by later rows; one with a row that blocks alone is not minimal
            if not self._blocking(S + tuple(j for j in range(start, rows) if not S or j not in self.singles)):
                continue  # no extension of S by the later rows blocks time: nothing below
            for i in range(start, rows):
                if S and i in self.singles:
                    continue
                visited += 1
                if visited > MAX_FACES:
                    return None
                face, _, strict = self.rows[i]
                S2 = S + (i,)
                if found and any(B <= set(S2) for B in found):
                    continue  # its face lies in a face already done
                Z2 = None if Z is None or strict else _on_face(Z, face)
                C2 = None if C is None else _on_face(C, face)
                if Z2 is None and C2 is None:
                    continue
                if self._blocking(S2):
                    if len(S2) > 1:
                        found.append(frozenset(S2))
                    if Z2 is not None:
                        out.extend(self._subtract(Z2, limit=False))
                    if C2 is not None and any(self.rows[j][2] for j in S2):
                        out.extend(self._subtract_interiors(C2, Z0))
                    continue
                stack.append((i + 1, S2, Z2, C2))
        return out

    def _subtract(self, Z, limit: bool) -> list[Piece]:
        pieces, exact = _minus(Z, self.enabled)
        return [Piece(P, limit, exact) for P in pieces]

    def _subtract_interiors(self, C, Z0) -> list[Piece]:
        """Closure points of a strict face minus the enabled sets' interiors (relative to ``Z0``)."""
        from ppl import Poly_Con_Relation

        inside = Poly_Con_Relation.is_included()
        interiors = []
        for E in self.enabled:
            rest = [c for c in E if not Z0.relation_with(c).implies(inside)]
            if not any(c.is_equality() for c in rest):  # (an equality has no interior)
                interiors.append([_strict(c) for c in rest])
        pieces, _ = _minus(C, interiors)
        return [Piece(P, True, False) for P in pieces]  # a limit candidate is never sure


def _minus(Z, sets) -> tuple[list, bool]:
    """``Z`` minus the union of the convex ``sets``, as convex pieces; the flag is ``False`` when
    the pieces outgrew :data:`MAX_PIECES` and the rest of the sets was not subtracted."""
    pieces = [Z]
    for E in sets:
        new = []
        for P in pieces:
            new.extend(difference(P, E))
        pieces = new
        if not pieces:
            return [], True
        if len(pieces) > MAX_PIECES:
            return pieces, False
    return pieces, True


def _guard(product, jump) -> list:
    """The joint guard of ``jump`` in PPL: its edges' own guards (converted once per edge) and the
    agreement of double assignments (the constraints ``jump.guard`` has beyond the edges')."""
    out = []
    n = 0
    for _i, t in jump.moves:
        out.extend(product.edge_guard(t))
        n += len(t.guard)
    if len(jump.guard) > n:
        out.extend(product.ppl(jump.guard[n:]))
    return out


def _preimage(product, jump, cache: dict) -> list:
    """The target invariant of ``jump`` before its reset, as PPL constraints (``cache``: one
    check's, keyed by the target and the resets -- never by the guards' constraints, whose
    fractions cost more to hash than to convert).  A constraint that reads no reset variable is
    its own preimage."""
    from gnc.backends.reach.polyhedra import constraints_to_ppl

    assigned = tuple(v for v, _ in jump.resets)
    key = (jump.target, assigned)
    got = cache.get(key)
    if got is None:
        target = product.data(jump.target).invariant_constraints
        free = [c for c in target if not any(n in assigned for n, _ in c.expr.coeffs)]
        got = cache[key] = (constraints_to_ppl(free, product.index), len(free) == len(target))
    kept, whole = got
    if whole:
        return kept
    key = (jump.target, jump.resets)  # a few resets: cheap to hash
    got = cache.get(key)
    if got is None:
        mapping = dict(jump.resets)
        target = product.data(jump.target).invariant_constraints
        moved = [Constraint(c.expr.substitute(mapping), c.rel) for c in target
                 if any(n in assigned for n, _ in c.expr.coeffs)]
        got = cache[key] = kept + constraints_to_ppl(moved, product.index)
    return got


def _on_face(Z, face):
    """``Z & face`` (an equality), ``None`` when empty; ``Z`` itself when it lies in the face."""
    from ppl import NNC_Polyhedron, Poly_Con_Relation

    rel = Z.relation_with(face)
    if rel.implies(Poly_Con_Relation.is_disjoint()):
        return None
    if rel.implies(Poly_Con_Relation.is_included()):
        return Z
    Z2 = NNC_Polyhedron(Z)
    Z2.add_constraint(face)
    return None if Z2.is_empty() else Z2


def _identity(jump, locs) -> bool:
    """A jump back to the same tuple that changes nothing (it cannot rescue a stuck state)."""
    if jump.target != tuple(locs):
        return False
    return all(e.coeffs == ((v, Fraction(1)),) and e.const == 0 for v, e in jump.resets)


def _scaled(e: LinExpr) -> tuple[dict[str, int], int]:
    from math import lcm

    m = 1
    for _, c in e.coeffs:
        m = lcm(m, c.denominator)
    m = lcm(m, e.const.denominator)
    return {n: int(c * m) for n, c in e.coeffs}, int(e.const * m)


def _strict(c):
    """``e > 0`` for an inequality ``e >= 0`` or ``e > 0`` (its interior)."""
    from gnc.backends.reach.polyhedra import constraint_expr

    return constraint_expr(c) > 0


def _as_nnc(P):
    from ppl import NNC_Polyhedron

    return NNC_Polyhedron(P)


def hull_candidates(product, hull) -> tuple[dict[tuple, list[Piece]], bool]:
    """The stuck pieces of every bucket of a complete ``hull`` (an :class:`.overapprox.HullOutcome`),
    per location tuple; the flag is ``False`` when some bucket's walk was too long (then that
    bucket counts as a candidate as a whole)."""
    out: dict[tuple, list[Piece]] = {}
    datas: dict[tuple, TupleData] = {}
    pre: dict = {}
    whole = True
    for (locs, _key), H in hull.polyhedra.items():
        td = datas.get(locs)
        if td is None:
            td = datas[locs] = TupleData(product, locs, pre)
        got = td.stuck(_as_nnc(H))
        if got is None:
            whole = False
            got = [Piece(_as_nnc(H), False, False)]
        if got:
            out.setdefault(locs, []).extend(got)
    return out, whole


def check(system: System, product, hull, seconds: float | None = None,
          max_states: int = CONFIRM_STATES) -> TimelockOutcome:
    """Prove time-lock freedom from ``hull`` or find the time-locks (see the module docstring).

    ``hull``: a complete phase-1 outcome for ``system`` (``None``, or an incomplete one: nothing
    can be proved).  ``seconds`` bounds the exact confirmation.
    """
    t0 = time.perf_counter()
    if hull is None or not hull.complete:
        return TimelockOutcome(False, reason="the over-approximation of the reachable set did not complete",
                               seconds=time.perf_counter() - t0)
    cands, _ = hull_candidates(product, hull)
    params = tuple(v.name for v in system.variables if v.kind == "parameter")
    if not cands:
        return TimelockOutcome(True, seconds=time.perf_counter() - t0)
    cand_params = _project([p.poly for ps in cands.values() for p in ps], product, params) if params else None
    locks, possible = _confirm(system, product, hull, cands, params, seconds, max_states)
    # every candidate refuted by a complete exact search: proved as well
    return TimelockOutcome(not locks and not possible, locks, possible, candidates=len(cands),
                           seconds=time.perf_counter() - t0, candidate_parameters=cand_params)


def _confirm(system, product, hull, cands, params, seconds, max_states):
    """Exact states of the candidate tuples (the restricted exact search) against their stuck points."""
    from gnc.backends.reach.overapprox import backward_closure
    from gnc.backends.reach.polyhedra import constraints_to_ppl, polyhedron
    from gnc.backends.reach.search import explore

    relevant = backward_closure(hull.edges, set(cands))
    out = explore(system, max_states=max_states, timeout=seconds, keep_reach=True, relevant=frozenset(relevant),
                  product=product)
    complete = out.complete
    exact: dict[tuple, list[Piece]] = {}
    datas: dict[tuple, TupleData] = {}
    pre: dict = {}
    for locs, cons in out.reach:
        if locs not in cands:
            continue
        td = datas.get(locs)
        if td is None:
            td = datas[locs] = TupleData(product, locs, pre)
        P = polyhedron(product.space.dim, constraints_to_ppl(cons, product.index))
        got = td.stuck(P)
        if got is None:
            got = [Piece(P, False, False)]
        exact.setdefault(locs, []).extend(got)
    return _judge(exact, product, params, {} if complete else cands)


def _judge(exact: dict, product, params, unsettled: dict | None = None) -> tuple[list[Lock], list[Lock]]:
    """Per tuple: the stuck pieces of exact states are a time-lock when some piece is sure, else a
    possible one (limit candidates, cut-short subtractions); ``unsettled``: the hull candidates an
    incomplete exact search left open (possible time-locks where it found none)."""
    locks, possible = [], []
    for locs in sorted(set(exact) | set(unsettled or {})):
        pieces = exact.get(locs) or []
        sure = [p for p in pieces if p.exact and not p.limit]
        if sure:
            locks.append(Lock(locs, sure, True, _point(sure[0].poly, product),
                              _project([p.poly for p in sure], product, params) if params else None))
            continue
        if not pieces:
            if not unsettled or locs not in unsettled:
                continue  # refuted
            pieces = unsettled[locs]
        possible.append(Lock(locs, pieces, False, _point(pieces[0].poly, product, closure=True),
                             _project([p.poly for p in pieces], product, params) if params else None))
    return locks, possible


def _point(P, product, closure: bool = False) -> dict[str, Fraction] | None:
    """A valuation in ``P`` (the average of its vertices; ``closure``: closure points count too)."""
    gs = [g for g in P.minimized_generators() if g.is_point() or (closure and g.is_closure_point())]
    if not gs:
        return None
    dim = product.space.dim
    acc = [Fraction(0)] * dim
    for g in gs:
        d = int(g.divisor())
        for i, c in enumerate(g.coefficients()):
            if i < dim:
                acc[i] += Fraction(int(c), d)
    return {n: acc[i] / len(gs) for i, n in enumerate(product.space.names)}


def _project(polys, product, params) -> tuple[tuple[Constraint, ...], ...]:
    """The union of the projections of ``polys`` on the parameters (pieces inside others dropped)."""
    from gnc.backends.reach.polyhedra import add_to_union, projected, union_constraints

    names = product.space.names
    keep = frozenset(i for i, n in enumerate(names) if n in params)
    pieces: list[Any] = []
    for P in polys:
        R = projected(P, keep, product.space.dim)
        if not R.is_empty():
            add_to_union(pieces, R)
    return union_constraints(pieces, names)


def after_safe(system: System, max_states: int, seconds: float | None) -> TimelockOutcome:
    """The check after a *safe* answer: the hulls of the phase that proved it when there are some
    (:func:`.overapprox.last_complete`), else a phase-1 run of its own within ``max_states``
    bucket updates and half of ``seconds``; the exact confirmation gets what is left."""
    from gnc.backends.reach.overapprox import last_complete, overapproximate
    from gnc.backends.reach.polyhedra import load_ppl
    from gnc.backends.reach.search import Product, Search, Targets

    t0 = time.perf_counter()
    if not load_ppl():
        return TimelockOutcome(False, reason="pplpy, which the check needs, is not installed")
    product = Product.shared(system)
    hull = last_complete(system)
    if hull is None:
        states = _exact_reach(system)
        if states is not None:
            return on_exact_states(system, product, states, t0)
    if hull is None:
        search = Search(product, discrete_dims=tuple(i for i, k in enumerate(product.space.kinds) if k == "discrete"))
        deadline = None if seconds is None else t0 + seconds / 2
        hull = overapproximate(system, product, search, Targets(product, system), max_states, deadline)
    left = None if seconds is None else max(seconds - (time.perf_counter() - t0), 1e-3)
    return check(system, product, hull, left, min(max_states, CONFIRM_STATES))


def _exact_reach(system: System) -> list | None:
    """The symbolic states of the fixpoint engine's last exact search when it explored ``system``
    to its end unrestricted (it answered before phase 1 ended): then they are exactly the reachable
    set, ``(location tuple, polyhedron)`` each; else ``None``."""
    from gnc.backends.reach import fixpoint

    run = getattr(fixpoint, "_last_search", None)
    if run is None or run.system is not system or run.relevant is not None or not run.finished \
            or not run.complete or run.hits:
        return None
    return [(st.locs, st.poly) for st in run.search.states]


def on_exact_states(system: System, product, states, t0: float | None = None) -> TimelockOutcome:
    """The check on the exact reachable set (``(location tuple, polyhedron)`` per symbolic state):
    a stuck point of one of them is a time-lock, a limit candidate a possible one, and none is a
    proof -- no hulls and no confirmation needed."""
    t0 = time.perf_counter() if t0 is None else t0
    params = tuple(v.name for v in system.variables if v.kind == "parameter")
    datas: dict[tuple, TupleData] = {}
    pre: dict = {}
    found: dict[tuple, list[Piece]] = {}
    for locs, P in states:
        td = datas.get(locs)
        if td is None:
            td = datas[locs] = TupleData(product, locs, pre)
        got = td.stuck(P)
        if got is None:
            got = [Piece(P, False, False)]
        if got:
            found.setdefault(locs, []).extend(got)
    locks, possible = _judge(found, product, params)
    return TimelockOutcome(not locks and not possible, locks, possible, candidates=len(found),
                           seconds=time.perf_counter() - t0,
                           candidate_parameters=_project([p.poly for ps in found.values() for p in ps], product,
                                                         params) if params and found else None)
