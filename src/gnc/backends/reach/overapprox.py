"""Phase 1 of the fixpoint engine: a convex over-approximation of the reachable set.

The exact engine (:func:`gnc.backends.reach.fixpoint.explore`) keeps the reachable set as a union
of polyhedra per location tuple, and the number of pieces is what makes it slow on models where
many interleavings reach a location with slightly different constraints.  This phase keeps **one
convex polyhedron per bucket** -- a location tuple and the fixed values of the discrete variables
(the same index as the exact engine's passed list) -- and replaces the union by its convex hull
(PPL's ``poly_hull_assign``), as PHAVer and PHAVerLite do by default:

* a bucket's polyhedron ``H`` is time-closed: after every enlargement it is replaced by
  ``post_t(H)`` (the exact time successors of a convex set inside the invariant, the same
  operator as the exact engine's; the zero-dwell and positive-dwell pieces of an unbounded or
  strict rate set are hulled too);
* a successor ``S`` of a jump goes into the target's bucket unless ``H`` already contains it;
  otherwise ``H := post_t(hull(H, S))``; after :data:`WIDEN_DELAY` enlargements of one bucket the
  hull is widened (H79, then intersected with the invariant and the bucket's discrete values,
  which every piece satisfies), which makes the iteration terminate on loops that count;
* every bucket whose value changed is processed again, so the final value of each bucket has its
  successors computed and its intersection with the unsafe region tested.

Every operation over-approximates (the hull and the widening contain the union; time and jump
successors are the exact monotone operators), so the final buckets contain every reachable state:
**if no bucket meets the unsafe region, the system is safe** -- a proof, for every parameter
valuation.  Otherwise the over-approximation says nothing about the run (the hit may be spurious)
and the exact engine decides; it needs to explore only the location tuples from which a hit
location is reachable in the *abstract location graph* recorded here (a pair ``l -> l'`` whenever
a bucket of ``l`` has a non-empty jump successor in ``l'``): a concrete run to the unsafe region
visits only such tuples, and every reachable state of such a tuple is reached through such tuples
only, so the restricted exact search computes exactly the same symbolic states there, the same
hits, witnesses and unsafe parameter region.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from gnc.ir.automaton import System

#: enlargements of one bucket before its hull is widened
WIDEN_DELAY = 6
#: distinct discrete valuations kept apart per location tuple; further ones share one bucket
#: (a counter in a discrete variable would otherwise make a new bucket per value, and no
#: widening would ever apply)
MAX_KEYS = 16


@dataclass
class HullOutcome:
    """What phase 1 found.

    ``safe``: no bucket meets the unsafe region (a proof).  ``complete`` is ``False`` when the
    work bound stopped the iteration (then nothing may be concluded, and ``relevant`` is
    ``None``).  ``relevant``: the location tuples from which a hit location is reachable in the
    abstract location graph (the hit locations included).
    """

    safe: bool
    complete: bool
    buckets: int
    locations: int
    processed: int
    widened: int
    seconds: float
    hit_locations: frozenset = frozenset()
    #: the unsafe disjuncts (indices) the over-approximation meets; the others are unreachable
    hit_disjuncts: frozenset = frozenset()
    relevant: frozenset | None = None
    edges: dict = field(default_factory=dict)
    #: the final polyhedron of every bucket ``(location tuple, discrete key)``
    polyhedra: dict = field(default_factory=dict)


class ClosedView:
    """The product's constraints and invariants topologically closed, as closed polyhedra (``C_Polyhedron``).

    Phase 1 may compute with closures: the closure of a set contains it, and every operator
    applied to closed sets (intersection with closed guards, invariants and unsafe regions, the
    reset image, the convex hull, H79, and the time elapse ``(P (+) cl cone(R)) & cl I``, the cone
    from ``R``'s generators whose closure points count as directions) contains the closure of
    the exact result.  So the closed buckets contain every reachable state as well, and a closed
    run that meets no unsafe region proves safety.  PPL's closed polyhedra have no epsilon
    dimension: their conversions, hulls and emptiness tests cost a fraction of the NNC ones (3-5x
    on the 10-dimensional states of ``examples/multi_fault.gn``).
    """

    def __init__(self, product) -> None:
        self.product = product
        self._ppl: dict[int, Any] = {}
        self._inv: dict[tuple, Any] = {}
        self._mov: dict[tuple, Any] = {}
        self._edges: dict[int, tuple] = {}
        self._targets: dict[int, Any] = {}

    def ppl(self, constraints) -> list:
        from gnc.backends.reach.polyhedra import closed_constraint

        out = []
        for c, pc in zip(constraints, self.product.ppl(constraints)):
            got = self._ppl.get(id(pc))
            if got is None:
                got = self._ppl[id(pc)] = (pc, closed_constraint(pc))
            out.append(got[1])
        return out

    def edge_guard(self, t) -> list:
        got = self._edges.get(id(t))
        if got is None:
            got = self._edges[id(t)] = (t, self.ppl(t.guard))
        return got[1]

    def invariant_of(self, locs: tuple):
        got = self._inv.get(locs)
        if got is None:
            from gnc.backends.reach.polyhedra import closure

            got = self._inv[locs] = closure(self.product.data(locs).invariant)
        return got

    def moving_of(self, locs: tuple):
        got = self._mov.get(locs, False)
        if got is False:
            from gnc.backends.reach.polyhedra import closure

            m = self.product.data(locs).moving_invariant
            got = self._mov[locs] = None if m is None else closure(m)
        return got

    def target(self, U):
        got = self._targets.get(id(U))
        if got is None:
            from gnc.backends.reach.polyhedra import closure

            got = self._targets[id(U)] = (U, closure(U))
        return got[1]

    def post(self, P, locs: tuple, data):
        """The closed time successors ``(P (+) cl cone(R)) & cl I`` (one closed polyhedron)."""
        from gnc.backends.reach.polyhedra import elapse

        if data.rate_rays is None or not data.rate_rays:
            return type(P)(P)
        E = elapse(P, data.rate_rays)
        moving = self.moving_of(locs)
        if moving is not None:
            E.intersection_assign(moving)
        return E


#: the last complete outcomes, per system (``id`` -> (system, outcome)); see :func:`last_complete`
_COMPLETE: dict[int, tuple] = {}


def last_complete(system: System) -> "HullOutcome | None":
    """The last complete over-approximation computed for ``system`` (the same object), or ``None``.

    The time-lock check (:mod:`.timelock`) after a *safe* answer reads the hulls of the phase that
    proved it instead of computing them again.
    """
    got = _COMPLETE.get(id(system))
    return got[1] if got is not None and got[0] is system else None


def _remember(system: System, outcome: "HullOutcome") -> "HullOutcome":
    if len(_COMPLETE) >= 4:
        _COMPLETE.pop(next(iter(_COMPLETE)))
    _COMPLETE[id(system)] = (system, outcome)
    return outcome


def backward_closure(edges: dict, targets) -> set:
    """The location tuples from which one of ``targets`` is reachable in the location graph
    ``edges`` (tuple -> successor tuples), the targets included."""
    back: dict[tuple, set] = {}
    for src, dsts in edges.items():
        for dst in dsts:
            back.setdefault(dst, set()).add(src)
    seen = set(targets)
    stack = list(seen)
    while stack:
        l = stack.pop()
        for p in back.get(l, ()):
            if p not in seen:
                seen.add(p)
                stack.append(p)
    return seen


def _hull_pieces(P, data, product, search):
    """``post_t(P)`` as one polyhedron (the hull of the exact engine's time pieces)."""
    from gnc.backends.reach.search import time_pieces

    pieces = time_pieces(P, data, product.index, product.space.dim)
    H = pieces[0][1]
    if len(pieces) > 1:
        from ppl import NNC_Polyhedron

        H = NNC_Polyhedron(H)
        for _, Q in pieces[1:]:
            H.poly_hull_assign(Q)
    return H


def overapproximate(system: System, product, search, targets, max_work: int,
                    deadline: float | None, closed: bool = False, stop_at_hit: bool = False) -> HullOutcome:
    """Iterate the convex-hull abstraction to its fixpoint (see the module docstring).

    ``product`` and ``search`` are the exact engine's :class:`~.search.Product` and :class:`~.search.Search`
    (for the location data and the discrete-value keys); ``targets`` its unsafe targets.
    ``max_work`` bounds the number of bucket processings, ``deadline`` (``time.perf_counter``)
    the time; either stops the phase with ``complete = False``.  ``closed``: compute with
    topological closures (:class:`ClosedView`; coarser, much cheaper, as sound).  ``stop_at_hit``:
    stop (``complete = False``) at the first bucket that meets the unsafe region, when only a
    proof of safety is of use.
    """
    steps = hull_steps(system, product, search, targets, max_work, deadline, closed)
    while True:
        try:
            progress = next(steps)
        except StopIteration as done:
            return done.value
        if stop_at_hit and progress.hit:
            steps.close()
            return progress.stopped()


@dataclass
class HullProgress:
    """Where :func:`hull_steps` is: yielded after each bucket's unsafe tests, before its jumps."""

    H: dict
    t0: float
    processed: int = 0
    widened: int = 0
    hit: bool = False

    def stopped(self) -> HullOutcome:
        """The outcome of an iteration stopped here (incomplete: nothing may be concluded)."""
        return HullOutcome(False, False, len(self.H), len({locs for locs, _ in self.H}), self.processed,
                           self.widened, time.perf_counter() - self.t0)


def hull_steps(system: System, product, search, targets, max_work: int, deadline: float | None,
               closed: bool = False):
    """:func:`overapproximate` as a generator: yields its :class:`HullProgress` once per bucket,
    after the bucket's unsafe tests and before its jumps, and returns the :class:`HullOutcome`.

    A consumer may stop it at any yield (:func:`overapproximate`'s ``stop_at_hit``) or interleave
    it with other work (:func:`gnc.backends.reach.fixpoint.decide` runs the exact search beside
    it once it has met the unsafe region); resumed, it computes what an uninterrupted run does.
    """
    from ppl import C_Polyhedron, NNC_Polyhedron

    from gnc.backends.reach.polyhedra import constraints_to_ppl, intersect, polyhedron
    from gnc.backends.reach.search import discrete_holds, jump_image, moves_possible

    cls = C_Polyhedron if closed else NNC_Polyhedron
    view = ClosedView(product) if closed else product

    t0 = time.perf_counter()
    space = product.space
    dim = space.dim
    H: dict[tuple, Any] = {}
    updates: dict[tuple, int] = {}
    queued: set[tuple] = set()
    waiting: deque[tuple] = deque()
    edges: dict[tuple, set] = {}
    hit_locations: set = set()
    hit_disjuncts: set[int] = set()
    guards: dict[int, list] = {}
    widened = 0

    def keypolyhedron(key: tuple):
        from ppl import Variable

        P = cls(dim, "universe")
        for i, v in zip(search.discrete_dims, key):
            if v is not None:
                P.add_constraint(v.denominator * Variable(i) == v.numerator)
        return P

    keys: dict[tuple, set] = {}

    def insert(locs: tuple, key: tuple, S) -> None:
        nonlocal widened
        seen = keys.setdefault(locs, set())
        if key not in seen:
            if len(seen) >= MAX_KEYS:
                key = (None,) * len(key)
            seen.add(key)
        b = (locs, key)
        old = H.get(b)
        data = product.data(locs)
        post = (lambda Q: view.post(Q, locs, data)) if closed else (lambda Q: _hull_pieces(Q, data, product, search))
        if old is None:
            H[b] = post(S)
            updates[b] = 0
        else:
            if old.contains(S):
                return
            new = cls(old)
            new.poly_hull_assign(S)
            updates[b] += 1
            if updates[b] > WIDEN_DELAY:
                new.H79_widening_assign(old)
                new.intersection_assign(view.invariant_of(locs))
                if key and any(v is not None for v in key):
                    new.intersection_assign(keypolyhedron(key))
                widened += 1
            H[b] = post(new)
        if b not in queued:
            queued.add(b)
            waiting.append(b)

    for d in system.initial.disjuncts:
        init_poly = polyhedron(dim, constraints_to_ppl(d.constraints, product.index))
        if closed:
            from gnc.backends.reach.polyhedra import closure

            init_poly = closure(init_poly)
        for locs in product.all_tuples(d):
            locs = tuple(locs)
            P = intersect(init_poly, view.invariant_of(locs))
            if P.is_empty():
                continue
            key = search.key(P) if search.discrete_dims else ()
            insert(locs, key, P)

    progress = HullProgress(H, t0)
    processed = 0
    complete = True
    while waiting:
        if processed >= max_work or (deadline is not None and time.perf_counter() > deadline):
            complete = False
            break
        b = waiting.popleft()
        queued.discard(b)
        processed += 1
        locs, key = b
        P = H[b]
        data = product.data(locs)
        for n, d, pattern, U in targets.at(locs):
            if locs in hit_locations and n in hit_disjuncts:
                continue
            if discrete_holds(d.constraints, key, search) and \
                    not P.is_disjoint_from(view.target(U) if closed else U):
                hit_locations.add(locs)
                hit_disjuncts.add(n)
        progress.processed, progress.widened, progress.hit = processed, widened, bool(hit_locations)
        yield progress
        fixed = search.fixed_discrete(key)
        out = edges.setdefault(locs, set())
        guard_ok: dict[int, bool] = {}
        images: dict = {}
        for jump in data.jumps:
            if not jump.consistent or not discrete_holds(jump.guard, key, search):
                continue
            if not moves_possible(P, jump, guard_ok, product, data.shared_edges, view):
                continue
            S = jump_image(P, jump, guards, product, dim, fixed, images, view)
            if S.is_empty():
                continue
            out.add(jump.target)
            skey = search.successor_key(key, jump.resets, S) if search.discrete_dims else ()
            insert(jump.target, skey, S)
    seconds = time.perf_counter() - t0
    locations = len({locs for locs, _ in H})
    if not complete:
        return HullOutcome(False, False, len(H), locations, processed, widened, seconds)
    if not hit_locations:
        return _remember(system, HullOutcome(True, True, len(H), locations, processed, widened, seconds,
                                             edges=edges, polyhedra=H))
    relevant = backward_closure(edges, hit_locations)
    return _remember(system, HullOutcome(False, True, len(H), locations, processed, widened, seconds,
                                         frozenset(hit_locations), frozenset(hit_disjuncts), frozenset(relevant),
                                         edges, H))

