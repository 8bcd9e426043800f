"""The exact forward search of the fixpoint engine: the product, the passed list, :func:`explore`.

* :class:`Product` -- the parallel composition built on the fly: per location tuple its
  invariant, rate cone, moving invariant and joint jumps, computed once;
* :func:`time_pieces` and :func:`jump_image` -- the exact time and jump successors, the latter
  shared with the over-approximation (:mod:`.overapprox`);
* :class:`Search` -- the passed list, indexed by location tuple and discrete valuation, with
  subsumption against only the relevant stored states;
* :func:`explore` -- the passed/waiting-list fixpoint, whose hits are concretised by
  :mod:`.concretise`.

The semantics is described in :mod:`gnc.backends.reach.fixpoint`.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product as cartesian
from typing import Any, Iterable, Literal, Mapping, Sequence

from gnc.backends.reach.concretise import Witness, concretise
from gnc.backends.reach.polyhedra import (
    Space, add_to_union, affine_image, bounding_box, box_within, constraints_to_ppl, elapse, from_ppl_constraint,
    intersect, moving_invariant, polyhedron, positive_elapse, ppl_expr, projected, subtract, union_constraints,
    within)
from gnc.ir.automaton import Constraint, LinExpr, RegionDisjunct, System, Transition


FIXED_RATES: dict[str, Fraction] = {"clock": Fraction(1), "discrete": Fraction(0), "parameter": Fraction(0)}
"""Variable kinds whose rate HyTech fixes in every location."""


Verdict = Literal["safe", "unsafe", "inconclusive"]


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
    :class:`Constraint`), ``None`` for a model without parameters; it is complete when
    ``region_complete`` (the search reached its fixpoint, or every parameter valuation the initial
    states admit is already unsafe).  ``complete`` says whether the search reached its fixpoint
    (the reached set is all of it).  ``reason`` says why a search stopped.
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
    #: the unsafe parameter region is complete (``None``: as ``complete``)
    region_complete: bool | None = None

    def reach_contains(self, locs: tuple[str, ...], values: Mapping[str, Fraction]) -> bool:
        """Whether the point ``values`` in location tuple ``locs`` lies in the kept reached set."""
        return any(l == locs and all(c.holds(values) for c in cons) for l, cons in self.reach)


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
class LocData:
    invariant: Any  # NNC_Polyhedron
    invariant_constraints: tuple[Constraint, ...]
    rates: tuple[Constraint, ...]  # over derivative names (variable names)
    rate_rays: Any | None  # list of PPL generators of cone(R), None when R is empty
    jumps: tuple[_Jump, ...]
    #: cone(R) from R's generators is exact (R bounded and closed); otherwise time successors are
    #: split into a zero-dwell and a positive-dwell piece (see :func:`time_pieces`)
    closed_bounded: bool = True
    #: the invariant constraints some direction of cone(R) can violate (``None``: none can), the
    #: only ones the "any" time piece must be intersected with (see :func:`moving_invariant`)
    moving_invariant: Any | None = None
    #: the edges (by ``id``) that take part in more than one joint jump: the only ones whose own
    #: guard is worth testing before the images (see :func:`moves_possible`)
    shared_edges: frozenset = frozenset()


class Product:
    """Location-tuple data of the parallel composition, computed once per tuple."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.automata = system.automata
        self.space = Space(tuple(v.name for v in system.variables), tuple(v.kind for v in system.variables))
        self.index = self.space.index()
        self.label_owners: dict[str, tuple[int, ...]] = {}
        for i, a in enumerate(self.automata):
            for lab in a.synclabs:
                self.label_owners.setdefault(lab, ())
                self.label_owners[lab] += (i,)
        self._cache: dict[tuple[str, ...], LocData] = {}
        self._ppl_cache: dict[Constraint, Any] = {}
        self._rate_cache: dict[tuple, tuple] = {}
        self._moving_cache: dict[tuple, Any] = {}
        self._edge_cache: dict[int, tuple] = {}  # id(edge) -> (edge, kept alive for its id; constraints)

    _last: "tuple[System, Product] | None" = None

    @classmethod
    def shared(cls, system: System) -> "Product":
        """The product of ``system``, the same object for consecutive calls with the same system.

        The fixpoint engine and the vacuity probe that follows it (:mod:`.probe`) then build each
        location tuple's data once (a product is a cache of pure functions of the system).
        """
        last = cls._last
        if last is not None and last[0] is system:
            return last[1]
        product = cls(system)
        cls._last = (system, product)
        return product

    def data(self, locs: tuple[str, ...]) -> LocData:
        d = self._cache.get(locs)
        if d is None:
            d = self._build(locs)
            self._cache[locs] = d
        return d

    def _build(self, locs: tuple[str, ...]) -> LocData:
        inv: list[Constraint] = []
        rates: list[Constraint] = []
        for a, name in zip(self.automata, locs):
            loc = a.location(name)
            inv.extend(loc.invariant)
            rates.extend(loc.rates)
        for name, kind in zip(self.space.names, self.space.kinds):
            if kind in FIXED_RATES:
                rates.append(Constraint(LinExpr.of({name: 1}, -FIXED_RATES[kind]), "="))
        invariant = polyhedron(self.space.dim, self.ppl(inv))
        # many tuples share one rate set (the automata that move are few): its cone once
        key = tuple(rates)
        got = self._rate_cache.get(key)
        if got is None:
            R = polyhedron(self.space.dim, self.ppl(rates))
            closed_bounded = R.is_empty() or (R.is_bounded() and R.is_topologically_closed())
            got = self._rate_cache[key] = (closed_bounded, self._cone(rates))
        closed_bounded, cone = got
        mkey = (tuple(inv), key)
        moving = self._moving_cache.get(mkey, False)
        if moving is False:
            moving = self._moving_cache[mkey] = moving_invariant(inv, cone, self.index, self.space.dim)
        jumps = tuple(self._jumps(locs))
        uses: dict[int, int] = {}
        for j in jumps:
            for _, t in j.moves:
                uses[id(t)] = uses.get(id(t), 0) + 1
        shared = frozenset(e for e, n in uses.items() if n > 1)
        return LocData(invariant, tuple(inv), tuple(rates), cone, jumps, closed_bounded, moving, shared)

    def invariant_of(self, locs: tuple[str, ...]):
        """The invariant polyhedron of ``locs`` (the view :func:`jump_image` asks; see :mod:`.overapprox`)."""
        return self.data(locs).invariant

    def ppl(self, constraints: Iterable[Constraint]) -> list:
        """PPL constraints of IR constraints, each converted once per product."""
        out = []
        for c in constraints:
            got = self._ppl_cache.get(c)
            if got is None:
                got = self._ppl_cache[c] = constraints_to_ppl((c,), self.index)[0]
            out.append(got)
        return out

    def edge_guard(self, t: Transition) -> list:
        """The PPL constraints of one edge's own guard (cached per edge)."""
        got = self._edge_cache.get(id(t))
        if got is None:
            got = self._edge_cache[id(t)] = (t, self.ppl(t.guard))
        return got[1]

    def _cone(self, rates: Sequence[Constraint]):
        """Generators of cone(R) as rays/lines, or ``None`` when R is empty (time cannot pass)."""
        from ppl import line, ray

        R = polyhedron(self.space.dim, self.ppl(rates))
        if R.is_empty():
            return None
        out = []
        for g in R.minimized_generators():
            e = ppl_expr({i: int(c) for i, c in enumerate(g.coefficients()) if c != 0}, 0)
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


def time_pieces(P, data: "LocData", index: Mapping[str, int], dim: int) -> list[tuple[str, Any]]:
    """The time successors of ``P`` (inside the invariant) as ``(dwell mode, polyhedron)`` pieces.

    ``"any"``: one exact piece ``P (+) cone(R)`` (``R`` bounded and closed); ``"zero"`` and
    ``"positive"``: ``P`` itself and the positive-time successors, when ``cone(R)`` from
    generators would add closure points (``R`` unbounded or with strict constraints).
    """
    if data.rate_rays is None:
        return [("zero", P)]
    if not data.rate_rays:
        return [("any", type(P)(P))]  # R = {0}: time passes and nothing moves; P <= I
    if data.closed_bounded:
        E = elapse(P, data.rate_rays)
        if data.moving_invariant is not None:
            E.intersection_assign(data.moving_invariant)
        return [("any", E)]
    pos = intersect(positive_elapse(P, data.rates, index, dim), data.invariant)
    pieces = [("zero", P)]
    if not pos.is_empty():
        pieces.append(("positive", pos))
    return pieces


def moves_possible(poly, jump, cache: dict, product, shared: frozenset, view=None) -> bool:
    """``False`` when the guard of one automaton's edge in the joint ``jump`` is disjoint from ``poly``.

    The joint guard is the conjunction of the moving automata's guards, so the jump's image is
    then empty: a pruning, never a change of the successors.  A synchronised label offered by
    ``k`` automata with ``m`` edges each is ``m^k`` joint jumps but ``k m`` edges; ``cache`` (one
    per source polyhedron) tests each edge once.  Only the ``shared`` edges (in more than one joint
    jump of the tuple) are tested: for an edge in one jump only, the image finds the emptiness
    itself at the same cost.
    """
    if len(jump.moves) < 2 or not shared:
        return True
    view = product if view is None else view
    for _, t in jump.moves:
        if not t.guard or id(t) not in shared:
            continue
        ok = cache.get(id(t))
        if ok is None:
            G = type(poly)(poly)
            for c in view.edge_guard(t):
                G.add_constraint(c)
            ok = cache[id(t)] = not G.is_empty()
        if not ok:
            return False
    return True


def jump_image(poly, jump, guards: dict, product, dim: int, fixed, images: dict | None = None, view=None):
    """The states a jump leads to from ``poly``: guard, resets, then the target's invariant.

    One operator for both phases (the exact search and the over-approximation).  ``guards``
    caches each jump's guard as PPL constraints, split into the constraints that mention a variable
    the jump assigns (applied before the reset) and the others: those hold of the unchanged
    variables alone, so they commute with the reset, ``f(P & G_pre & G_post) = f(P & G_pre) &
    G_post``, and are applied after it.  ``images`` (one dict per source polyhedron) then shares
    the reset image ``f(P & G_pre)`` between the jumps with the same resets and the same
    ``G_pre``: the joint jumps of a synchronised label (the edge choices of every automaton,
    which reset the same clock) cost one reset image instead of one each.  No emptiness test
    before the image: the image of an empty set is empty, and the caller's one test afterwards
    saves a conversion per jump.  ``view`` (default: ``product``) gives the PPL constraints and the
    target invariant (phase 1's closed variant passes closed ones, with ``guards`` of its own).
    """
    view = product if view is None else view
    split = guards.get(id(jump))
    if split is None:
        assigned = {v for v, _ in jump.resets}
        pre = tuple(c for c in jump.guard if any(n in assigned for n, _ in c.expr.coeffs))
        post = tuple(c for c in jump.guard if c not in pre)
        # one small integer per distinct (resets, G_pre): the key of the shared reset images
        keys = guards.setdefault("reset keys", {})
        split = guards[id(jump)] = (keys.setdefault((jump.resets, pre), len(keys)), view.ppl(pre),
                                    view.ppl(post))
    key, pre_ppl, post_ppl = split
    shared = images is not None and bool(jump.resets)
    R = images.get(key) if shared else None
    if R is None:
        G = type(poly)(poly)
        for c in pre_ppl:
            G.add_constraint(c)
        R = affine_image(G, jump.resets, product.index, dim, fixed, in_place=True)  # G is our copy
        if shared:
            images[key] = R
    P = type(R)(R) if shared else R  # a shared image stays as it is for the other jumps
    for c in post_ppl:
        P.add_constraint(c)
    P.intersection_assign(view.invariant_of(jump.target))
    return P


@dataclass
class State:
    locs: tuple[str, ...]
    poly: Any
    parent: int | None
    jump: _Jump | None
    init: RegionDisjunct | None
    depth: int
    mode: str = "any"  #: the dwell of this state's time piece: "any", "zero" or "positive"
    dead: bool = False
    #: the fixed values of the discrete variables (``None`` where not fixed), see :meth:`Search.key`
    key: tuple | None = None
    #: the entry set (before the time elapse) whose time piece ``poly`` is; never mutated
    entry: Any = None
    #: ``poly``'s constraints, in the order of :func:`within` (computed on first use)
    cons: list | None = None
    #: the bounding box of ``poly``'s closure, see :func:`bounding_box` (computed on first use,
    #: only in location tuples with more than :data:`BOX_FROM` stored states)
    box: tuple | None = None

    def bounds(self) -> tuple:
        if self.box is None:
            self.box = bounding_box(self.poly)
        return self.box

    def contains(self, poly, box: tuple | None = None) -> bool:
        """Whether this state's polyhedron contains ``poly`` (``box``: ``poly``'s, a prefilter)."""
        if box is not None and not box_within(box, self.bounds()):
            return False
        if self.cons is None:
            self.cons = list(self.poly.constraints())
        return within(poly, self.cons)


BOX_FROM = 96
"""Stored states of one location tuple from which a containment test is prefiltered by bounding
boxes.  :func:`~.polyhedra.within` rejects most non-containments with one PPL ``relation_with``
(about 1 us more than a box comparison), and a box costs two PPL linear programs per dimension
(about 50 us on 4 dimensions): worth it only where a new state meets many stored ones (the
leaking gas burner's exact search: thousands per tuple, none containing another)."""


@dataclass
class Search:
    """The passed list: per location tuple, the stored states, indexed by their discrete values.

    ``P <= Q`` requires every discrete variable that ``P`` fixes to lie in ``Q``'s range, and a
    discrete variable that ``P`` leaves free to be free in ``Q`` too; states are filed under the
    tuple of their fixed discrete values (``None`` where not fixed), and a new state is compared
    only with the states filed under its key with some entries widened to ``None`` (an index,
    not an approximation).  Counters, modes and ids kept in discrete variables then cost one
    bucket each instead of a scan of all states of the location tuple.
    """

    product: Product
    states: list[State] = field(default_factory=list)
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

    def fixed_discrete(self, key: tuple | None) -> dict[str, Fraction]:
        """The discrete variables that ``key`` fixes, with their values."""
        if not key:
            return {}
        names = self.product.space.names
        return {names[i]: v for i, v in zip(self.discrete_dims, key) if v is not None}

    def successor_key(self, parent: tuple, resets: Sequence[tuple[str, LinExpr]], poly) -> tuple:
        """The key of a non-empty successor of a state with key ``parent``, without an LP where possible.

        Discrete variables have rate 0 and a jump only intersects (guard, invariant) and resets, so
        a value fixed in the parent stays fixed unless reset, and a constant reset fixes it; only
        a variable free in the parent or reset to an expression needs :meth:`key`'s two LPs.
        """
        reset = dict(resets)
        names = self.product.space.names
        out = []
        for i, v in zip(self.discrete_dims, parent):
            e = reset.get(names[i])
            if e is not None and e.is_constant():
                out.append(e.const)
            elif e is None and v is not None:
                out.append(v)
            else:
                return self.key(poly)
        return tuple(out)

    def covered_in_time(self, locs: tuple[str, ...], poly, key: tuple) -> bool:
        """Whether a stored time-closed state of ``locs`` contains ``poly``, hence all its time successors.

        A state of mode ``"any"`` is ``Q = (S (+) cone(R)) & I`` and one of mode ``"positive"`` is
        ``{s + t r : t > 0, r in R} & I``; both are closed under the time successors of their
        location tuple (``R`` and ``I`` convex: ``t r + t' r' = (t + t') r''`` with ``r'' in R``), so
        ``poly <= Q`` makes every piece of ``post_t(poly)`` a subset of ``Q`` -- the time elapse
        need not be computed.  ``"zero"`` states (no dwell) are not time-closed and are skipped.
        """
        buckets = self.passed.get(locs)
        if not buckets:
            return False
        stored = self._stored(key, buckets)
        box = bounding_box(poly) if len(stored) > BOX_FROM else None
        for j in stored:
            Q = self.states[j]
            if Q.mode != "zero" and Q.contains(poly, box):
                return True
        return False

    def _stored(self, key: tuple, buckets: Mapping[tuple, list[int]]) -> list[int]:
        """The stored states (numbers) that may contain a state with discrete values ``key``."""
        if len(buckets) == 1 and key in buckets:
            return buckets[key]
        out: list[int] = []
        for k in self._candidates(key, buckets):
            out.extend(buckets.get(k, ()))
        return out

    @staticmethod
    def _candidates(key: tuple, buckets: Mapping[tuple, list[int]]) -> list[tuple]:
        """The bucket keys whose states may contain a state with discrete values ``key``."""
        fixed = [i for i, v in enumerate(key) if v is not None]
        if len(fixed) > 8:  # too many patterns: compare with every state of the tuple
            return list(buckets)
        candidates = []
        for mask in range(1 << len(fixed)):
            k = list(key)
            for b, i in enumerate(fixed):
                if mask >> b & 1:
                    k[i] = None
            candidates.append(tuple(k))
        return candidates

    def add(self, st: State, checked_below: int = 0) -> bool:
        """Store ``st`` unless an earlier state of its tuple contains it; retire the ones it contains.

        ``checked_below``: the time-closed states numbered below it are known not to contain
        ``st`` (:meth:`covered_in_time` said so for a subset of ``st.poly``), and are skipped.
        """
        buckets = self.passed.setdefault(st.locs, {})
        if st.key is None:
            st.key = self.key(st.poly) if self.discrete_dims else ()
        key = st.key
        stored = self._stored(key, buckets)
        box = st.bounds() if len(stored) > BOX_FROM else None
        for j in stored:
            Q = self.states[j]
            if j < checked_below and Q.mode != "zero":
                continue
            if Q.contains(st.poly, box):
                return False
        same = buckets.setdefault(key, [])
        keep = []
        for j in same:
            old = self.states[j]
            if st.contains(old.poly, old.bounds() if box is not None else None):
                self.states[j].dead = True  # its successors are among st's
            else:
                keep.append(j)
        keep.append(len(self.states))
        buckets[key] = keep
        self.states.append(st)
        return True


def discrete_holds(constraints: Iterable[Constraint], key: tuple, search: Search) -> bool:
    """``False`` when a constraint over fixed discrete variables alone is false at ``key``.

    Exact rational evaluation, a prefilter only: a ``True`` answer still goes through the
    polyhedral intersection (a guard or an unsafe region disjoint from the state's discrete
    values then costs no polyhedron).
    """
    fixed = search.fixed_discrete(key)
    if not fixed:
        return True
    for c in constraints:
        if c.expr.coeffs and all(n in fixed for n, _ in c.expr.coeffs) and not c.holds(fixed):
            return False
    return True


class Targets:
    """The unsafe disjuncts as ``(index, disjunct, location pattern, polyhedron)``, looked up by tuple."""

    def __init__(self, product: Product, system: System) -> None:
        self.all = []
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
                self.all.append((n, d, pattern, polyhedron(product.space.dim,
                                                            constraints_to_ppl(d.constraints, product.index))))
        self._by_tuple: dict[tuple[str, ...], list] = {}
        # each target filed under one (automaton, location) of its pattern (or none): a tuple
        # looks up only the targets filed under its own locations
        self._anywhere: list[int] = []
        self._filed: dict[tuple[int, str], list[int]] = {}
        for k, t in enumerate(self.all):
            if t[2]:
                self._filed.setdefault(min(t[2].items()), []).append(k)
            else:
                self._anywhere.append(k)

    def at(self, locs: tuple[str, ...]) -> list:
        """The targets whose location pattern matches ``locs``, in order (computed once per tuple)."""
        got = self._by_tuple.get(locs)
        if got is None:
            ks = list(self._anywhere)
            for i, loc in enumerate(locs):
                ks.extend(self._filed.get((i, loc), ()))
            got = [self.all[k] for k in sorted(ks)
                   if all(locs[i] == loc for i, loc in self.all[k][2].items())]
            self._by_tuple[locs] = got
        return got


#: After the first exact witness of a model with parameters, the search goes on to complete the
#: unsafe parameter region for at most this many times the states stored by then, plus
#: :data:`REGION_EXTRA` (``region_budget``): an unsafe model whose reach set is infinite (an
#: unbounded clock) answers *unsafe* with its witness and a region marked incomplete instead of
#: running to ``max_states``.
REGION_FACTOR = 4
REGION_EXTRA = 1000


def explore(system: System, max_states: int = 100_000, timeout: float | None = None,
            keep_reach: bool = False, relevant: frozenset | set | None = None,
            product: "Product | None" = None, t0: float | None = None,
            region_budget: bool = True) -> FixpointOutcome:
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
        The search stops a little earlier (:func:`_reserve`) so that the answer is assembled
        within the time.
    region_budget
        With parameters, stop completing the unsafe parameter region after the first witness
        once :data:`REGION_FACTOR` times the states stored then, plus :data:`REGION_EXTRA`, are
        stored (the region is then reported incomplete).  The search always stops, with a
        complete region, once every parameter valuation the initial states admit is unsafe.
    keep_reach
        Return the reached set too (as IR constraints; for tests and tools).
    relevant
        Explore only these location tuples (``None``: all).  Sound when every location tuple
        from which the unsafe region is reachable is in the set and the set is closed under
        predecessors of its members that can reach it -- the backward closure of the hit
        locations in an over-approximation's location graph (:mod:`.overapprox`): then the
        states computed in the set, the hits, witnesses and parameter region are exactly those
        of the unrestricted search.
    """
    run = Exploration(system, max_states, timeout, keep_reach, relevant, product, t0, region_budget)
    run.advance()
    return run.outcome()


class Exploration:
    """The passed/waiting-list fixpoint of :func:`explore`, advanced in slices (:meth:`advance`).

    :func:`~gnc.backends.reach.fixpoint.decide` runs it by turns with the rest of phase 1 once
    phase 1 has met the unsafe region, and may :meth:`restrict` it on the way to the relevant
    location tuples phase 1 found; it then computes what a search restricted from the start
    computes (see :meth:`restrict`).
    """

    def __init__(self, system: System, max_states: int = 100_000, timeout: float | None = None,
                 keep_reach: bool = False, relevant: frozenset | set | None = None,
                 product: "Product | None" = None, t0: float | None = None, region_budget: bool = True) -> None:
        self.t0 = t0 = time.perf_counter() if t0 is None else t0
        self.system = system
        self.product = product = Product(system) if product is None else product
        self.max_states, self.timeout, self.keep_reach = max_states, timeout, keep_reach
        self.region_budget = region_budget
        self.relevant = relevant
        space = product.space
        self.guards: dict = {}  # PPL constraints of each joint jump's guard (jumps are cached per tuple)
        self.search = search = Search(product, discrete_dims=tuple(
            i for i, k in enumerate(space.kinds) if k == "discrete"))
        self.targets = Targets(product, system)
        self.waiting: deque[int] = deque()
        self.hits: list[tuple[int, Any, RegionDisjunct]] = []
        self.reached_unsafe: set[int] = set()
        self.reason: str | None = None
        self.iterations = 0
        self.complete = True
        self.finished = False
        self.region_complete: bool | None = None
        self.early: Witness | None = None
        #: stored states outside ``relevant`` (stored before :meth:`restrict`), not counted
        #: against ``max_states``
        self.discounted = 0
        for d in system.initial.disjuncts:
            init_poly = polyhedron(space.dim, constraints_to_ppl(d.constraints, product.index))
            for locs in product.all_tuples(d):
                if relevant is not None and tuple(locs) not in relevant:
                    continue
                data = product.data(tuple(locs))
                P = intersect(init_poly, data.invariant)
                if P.is_empty():
                    continue
                for mode, piece in time_pieces(P, data, product.index, space.dim):
                    st = State(tuple(locs), piece, None, None, d, 0, mode, entry=P)
                    if search.add(st):
                        self.waiting.append(len(search.states) - 1)
        params = system.parameters
        # the unsafe parameter region, kept as the search goes (pieces not contained in one
        # another), and the parameter valuations the initial states admit: once those are
        # covered, no state can add to the region
        self.keep_dims = keep_dims = frozenset(i for i, n in enumerate(space.names) if n in params)
        self.pieces: list[Any] = []
        admitted = [projected(search.states[i].entry, keep_dims, space.dim) for i in self.waiting] if params else []
        #: per admitted set, what the region does not cover yet (disjoint polyhedra): the union of
        #: the pieces only grows (a piece dropped is inside the one that replaced it), so each
        #: new piece is subtracted once (see :func:`~.polyhedra.covered_by`)
        self.uncovered = [[] if A.is_empty() else [A] for A in admitted]
        self.witness_at: int | None = None  # states stored when the first witness was found
        self.state_bound = max_states
        self.deadline = None if timeout is None else t0 + timeout - _reserve(timeout)

    def restrict(self, relevant: frozenset | set) -> None:
        """From now on, explore only the location tuples in ``relevant`` (see :func:`explore`);
        for a model without parameters.

        Every stored state of a relevant tuple has only relevant ancestors (a jump into a tuple
        from which the unsafe region is reachable comes from such a tuple, and phase 1's location
        graph contains every jump of the exact search), and a state outside the set has only
        successors outside it; so the relevant states stored so far, in their order in the
        waiting list, are those of the search restricted from the start, and so is everything
        computed after.  The states already stored outside the set are skipped when they come
        up and do not count against ``max_states``.  (With parameters the search's stopping
        rules count the states and the initial valuations it has seen, so
        :func:`~gnc.backends.reach.fixpoint.decide` starts a restricted search instead.)
        """
        assert not self.system.parameters
        self.relevant = relevant
        self.discounted = sum(1 for st in self.search.states if st.locs not in relevant)

    def advance(self, until: float | None = None, pops: int | None = None) -> bool:
        """Work until the search is done (``True``), or ``time.perf_counter()`` passes ``until``, or
        ``pops`` states were taken from the waiting list (``False``)."""
        if self.finished:
            return True
        system, product, search, targets = self.system, self.product, self.search, self.targets
        space, guards, waiting, hits = product.space, self.guards, self.waiting, self.hits
        relevant, timeout, deadline = self.relevant, self.timeout, self.deadline
        params, keep_dims, pieces, uncovered = system.parameters, self.keep_dims, self.pieces, self.uncovered
        discounted = self.discounted
        clock = time.perf_counter
        while waiting:
            if len(search.states) - discounted >= self.state_bound:
                self.complete = False
                self.reason = (
                    f"the bound of {self.max_states} symbolic states was reached"
                    if self.state_bound == self.max_states else
                    f"the search went on for {self.state_bound - self.witness_at} symbolic states after the "
                    f"first witness (found at {self.witness_at}) to complete the unsafe parameter region; "
                    "--complete-region goes on to --max-states")
                break
            now = clock()
            if deadline is not None and now > deadline:
                self.complete, self.reason = False, f"the time limit of {timeout} s was reached"
                break
            if until is not None and now > until:
                return False
            if pops is not None:
                if pops <= 0:
                    return False
                pops -= 1
            k = waiting.popleft()
            st = search.states[k]
            if relevant is not None and st.locs not in relevant:
                continue  # stored before restrict(): no run to the unsafe region passes there
            self.iterations = max(self.iterations, st.depth + 1)
            for n, d, pattern, U in targets.at(st.locs):
                if discrete_holds(d.constraints, st.key, search) and not st.poly.is_disjoint_from(U):
                    Q = intersect(st.poly, U)
                    hits.append((k, Q, d))
                    self.reached_unsafe.add(n)
                    if not params:
                        if self.early is None:
                            # no parameter region to complete: the first exact witness settles it
                            self.early = concretise(system, product, search, k, d)
                        continue
                    found = False
                    if self.witness_at is None:
                        self.early = concretise(system, product, search, k, d)
                        if self.early is not None:
                            found, self.witness_at = True, len(search.states)
                            if self.region_budget:
                                self.state_bound = min(self.max_states, REGION_FACTOR * self.witness_at + REGION_EXTRA)
                    R = projected(Q, keep_dims, space.dim)
                    grew = add_to_union(pieces, R)
                    if grew:
                        uncovered[:] = [subtract(left, R) if left else left for left in uncovered]
                    if self.early is not None and (grew or found) and not any(uncovered):
                        self.region_complete = True  # every admitted valuation is unsafe: nothing to add
            if self.early is not None and (not params or self.region_complete):
                self.complete = False
                break
            if st.dead:
                continue
            data = product.data(st.locs)
            guard_ok: dict[int, bool] = {}  # per edge of this state's jumps: can its own guard hold here
            images: dict = {}  # the reset images shared by this state's jumps (see jump_image)
            for jump in data.jumps:
                if deadline is not None and clock() > deadline:
                    # checked per jump too: one state's successors are a bounded but not small amount of work
                    self.complete, self.reason = False, f"the time limit of {timeout} s was reached"
                    break
                if not jump.consistent or not discrete_holds(jump.guard, st.key, search):
                    continue
                if relevant is not None and jump.target not in relevant:
                    continue  # no run to the unsafe region passes there
                search.jumps_tried += 1
                if not moves_possible(st.poly, jump, guard_ok, product, data.shared_edges):
                    continue
                P = jump_image(st.poly, jump, guards, product, space.dim, search.fixed_discrete(st.key), images)
                tdata = product.data(jump.target)
                if P.is_empty():
                    continue
                key = search.successor_key(st.key, jump.resets, P) if search.discrete_dims else ()
                if search.covered_in_time(jump.target, P, key):
                    continue  # every time successor is already stored
                checked = len(search.states)
                for mode, piece in time_pieces(P, tdata, product.index, space.dim):
                    nst = State(jump.target, piece, k, jump, None, st.depth + 1, mode, key=key, entry=P)
                    # The "any" and "zero" pieces contain P, so no time-closed state checked above
                    # contains them; a "positive" piece need not contain P and is checked in full.
                    if search.add(nst, checked if mode != "positive" else 0):
                        waiting.append(len(search.states) - 1)
            if not self.complete:
                break
        self.finished = True
        return True

    def stopped_at_bound(self) -> bool:
        """Whether the search ended at ``max_states`` (not at its fixpoint, a witness or the time limit)."""
        return self.finished and not self.complete and self.early is None and self.reason is not None \
            and self.reason.startswith("the bound")

    def outcome(self) -> FixpointOutcome:
        """The answer of the finished search (its hits concretised, the parameter region in IR constraints)."""
        system, product, search, hits = self.system, self.product, self.search, self.hits
        space, params, complete, reason = product.space, system.parameters, self.complete, self.reason
        relevant = self.relevant
        stored = len(search.states) - self.discounted
        passed = tuple(l for l in search.passed if relevant is None or l in relevant)
        stats = lambda: FixpointStats(  # noqa: E731 -- computed at the very end, after concretisation
            stored, len(passed), self.iterations, time.perf_counter() - self.t0, search.jumps_tried)

        unsafe_params = union_constraints(self.pieces, space.names) if params else None
        witness = self.early
        for k, Q, d in hits if witness is None else ():
            witness = concretise(system, product, search, k, d)
            if witness is not None:
                break
        extra: dict[str, Any] = dict(reached_unsafe=tuple(sorted(self.reached_unsafe)), reached_locations=passed)
        if self.keep_reach:
            extra["reach"] = tuple(
                (st.locs, tuple(from_ppl_constraint(c, space.names) for c in st.poly.minimized_constraints()))
                for st in search.states if relevant is None or st.locs in relevant)
        extra["region_complete"] = complete if self.region_complete is None else self.region_complete
        if witness is not None:
            return FixpointOutcome("unsafe", witness, unsafe_params, stats(), complete, reason, **extra)
        if hits:
            return FixpointOutcome("inconclusive", None, unsafe_params, stats(), complete,
                                   "the unsafe region is reached only in the closure of the computed states; "
                                   "no exact witness exists along the symbolic paths found", **extra)
        if not complete:
            return FixpointOutcome("inconclusive", None, unsafe_params, stats(), False, reason, **extra)
        return FixpointOutcome("safe", None, unsafe_params, stats(), True, None, **extra)


def _reserve(timeout: float) -> float:
    """Seconds kept back from ``timeout`` for assembling the answer (the parameter region's
    constraints, the witness): 2 %, at most 0.1 s."""
    return min(0.02 * timeout, 0.1)
