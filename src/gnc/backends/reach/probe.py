"""The vacuity probe: a short breadth-first exploration of path prefixes with exact polyhedra.

The vacuity warnings (:mod:`.vacuity`: HY201 blocked labels, HY202 time-locks, HY203 vacuously
unreachable regions) are read off a bounded exploration of the model's symbolic paths.  The path
engine (:class:`~.paths.PathEngine`) explores them with one exact rational LP per question, over
all the variables of the whole path; this module explores *the same nodes in the same order* and
asks *the same questions*, but keeps each node as the polyhedron of its possible entry points
(PPL, exact), so a question costs a few polyhedral operations instead of an LP whose size grows
with the path:

* a node is a path prefix ``(location tuple, E)``, ``E`` the set of valuations with which some
  run along the prefix enters the tuple (the projection of the path engine's row system on the
  current entry);
* its time step, per dwell mode of the tuple (the path engine's ``modes``: ``general``, or the
  split ``zero``/``positive`` for a rate set with a free variable, a strict constraint or a
  recession direction, or ``zero`` alone where time cannot pass), is the exit set ``X``:
  ``E``, ``(E (+) cone(R)) & I``, or ``{e + t r : t > 0, r in R} & I``
  (:func:`~.search.time_pieces`' operators);
* an unsafe disjunct is hit when it meets ``X``; a blocked label *can* be taken when some
  combination of the offering edges has a guard that meets ``X``; a move is enabled (and its child
  queued) when its image -- guard, agreeing double assignments, reset, target invariant -- is
  non-empty; a move back to the same tuple that changes nothing counts as enabled and is not
  followed;
* a node where no mode enables a move is a time-lock when the dwell is bounded: its supremum is
  the maximum of ``t`` over the closure of the lifted system (entry, displacement ``A d REL b t``,
  ``t >= 0``, invariant at the exit), the bound the path engine's LP proposes and certifies.

The answer is an :class:`~.paths.ExploreOutcome` with the fields the warnings read (``blocked``,
``timelocks``, ``hits`` with their trails, ``complete``), and the same bounds (``Limits``:
symbolic states, counted per mode as the path engine counts them, and seconds).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from gnc.ir.automaton import System


@dataclass(frozen=True, slots=True)
class _Rec:
    locs: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ProbeHit:
    disjunct: int
    trail: tuple[_Rec, ...]


@dataclass(slots=True)
class _Node:
    locs: tuple[str, ...]
    entry: Any  # NNC_Polyhedron of the entry points (None until ``pending`` is computed)
    trail: tuple[_Rec, ...]
    #: ``(parent's exit set, move, guard cache)``: the arguments of :meth:`Probe.image` for the entry
    pending: tuple | None = None


class Probe:
    """One bounded exploration of ``system`` (see the module docstring)."""

    def __init__(self, system: System, limits) -> None:
        from gnc.backends.reach.product import Product as PathProduct
        from gnc.backends.reach.search import Product

        self.system = system
        self.limits = limits
        # PPL data per tuple (invariant, rates, cone(R)): the fixpoint engine's, built once
        self.fix = Product.shared(system)
        self.paths = PathProduct(system)  # moves and blocked labels, as the path engine sees them
        self.product = self.paths
        self._modes: dict[tuple[str, ...], tuple[str, ...]] = {}
        self._moves: dict[int, tuple] = {}
        self._edges: dict[int, tuple] = {}
        self._unsafe = None
        self._unsafe_at: dict[tuple[str, ...], list] = {}

    def modes(self, locs: tuple[str, ...]) -> tuple[str, ...]:
        """The path engine's dwell modes of ``locs`` (:meth:`.paths.PathEngine.modes`), from PPL."""
        got = self._modes.get(locs)
        if got is None:
            from gnc.backends.reach.polyhedra import polyhedron

            data = self.fix.data(locs)
            cons, free = self.paths.rates(locs)
            if data.rate_rays is None:
                got = ("zero",)
            elif free or any(c.rel in ("<", ">") for c in cons) or \
                    not polyhedron(self.fix.space.dim, self.fix.ppl(data.rates)).is_bounded():
                got = ("zero", "positive")
            else:
                got = ("general",)
            self._modes[locs] = got
        return got

    def exits(self, node: _Node, mode: str):
        """The exit set of ``node``'s time step in ``mode`` (``None``: the mode has no state)."""
        from gnc.backends.reach.polyhedra import elapse, intersect, positive_elapse

        data = self.fix.data(node.locs)
        if mode == "zero":
            return node.entry
        if mode == "general":
            X = elapse(node.entry, data.rate_rays)
            X.intersection_assign(data.invariant)
            return X
        X = intersect(positive_elapse(node.entry, data.rates, self.fix.index, self.fix.space.dim), data.invariant)
        return None if X.is_empty() else X

    def _edge(self, t) -> list:
        """The PPL constraints of one edge's own guard (once per edge)."""
        got = self._edges.get(id(t))
        if got is None:
            got = self._edges[id(t)] = (t, self.fix.ppl(t.guard))
        return got[1]

    def _move_data(self, move) -> tuple:
        """Per move: the agreement of its double assignments in PPL, and one reset per variable."""
        got = self._moves.get(id(move))
        if got is None:
            from gnc.ir.automaton import Constraint, LinExpr

            agree = []
            resets = []
            for var, exprs in move.resets:
                resets.append((var, exprs[0]))
                for other in exprs[1:]:  # both automata assign it: the values must agree
                    diff = exprs[0] - other
                    agree.append(Constraint(LinExpr.of(diff.coeffs, diff.const), "="))
            got = self._moves[id(move)] = (move, self.fix.ppl(agree), tuple(sorted(resets)))
        return got

    def image(self, X, move, guarded: dict | None = None):
        """The entry set of the child of a node with exit set ``X`` along ``move`` (``None``: empty).

        ``guarded`` (one dict per exit set) caches ``X & G_1 & .. & G_k`` per prefix of the move's
        edges (``G_i`` the own guard of its ``i``-th edge): the joint moves of a label offered by
        several automata are the combinations of their edges, enumerated in order, so consecutive
        moves share prefixes and an empty prefix settles every move that extends it -- ``m^k``
        joint moves cost at most ``1 + m + .. + m^k`` small intersections, most of them pruned.
        """
        from ppl import NNC_Polyhedron

        from gnc.backends.reach.polyhedra import affine_image

        _, agree, resets = self._move_data(move)
        G = X
        if guarded is None:
            guarded = {}
        key: tuple = ()
        for t in move.transitions:
            key += (id(t),)
            got = guarded.get(key, False)
            if got is False:
                got = guarded[key] = _meet(G, self._edge(t))
            if got is None:
                return None
            G = got
        if agree:
            G = NNC_Polyhedron(G)
            for c in agree:
                G.add_constraint(c)
            if G.is_empty():
                return None
        P = affine_image(G, resets, self.fix.index, self.fix.space.dim)  # a new polyhedron
        P.intersection_assign(self.fix.data(move.target).invariant)
        return None if P.is_empty() else P

    def sup_dwell(self, node: _Node) -> Fraction | None:
        """The supremum of the dwell in ``node`` when it is bounded (a time-lock), else ``None``."""
        from ppl import Linear_Expression, NNC_Polyhedron, Variable

        from gnc.backends.reach.polyhedra import closed_constraint, constraints_to_ppl, ppl_constraint

        if self.modes(node.locs) == ("zero",):
            return Fraction(0)
        data = self.fix.data(node.locs)
        n = self.fix.space.dim
        index = self.fix.index
        # the closure of the path engine's "general" step: y (exit), delta (n..2n-1), t (2n)
        Z = NNC_Polyhedron(n, "universe")
        for c in node.entry.minimized_constraints():
            Z.add_constraint(closed_constraint(c))
        Z.add_space_dimensions_and_embed(n + 1)
        for i in range(n):
            Z.affine_image(Variable(i), Variable(i) + Variable(n + i))
        for c in data.rates:
            coeffs = {n + index[v]: q for v, q in c.expr.coeffs}
            if c.expr.const != 0:
                coeffs[2 * n] = c.expr.const
            Z.add_constraint(ppl_constraint(coeffs, Fraction(0), {"<": "<=", ">": ">="}.get(c.rel, c.rel)))
        Z.add_constraint(Variable(2 * n) >= 0)
        for c in constraints_to_ppl(data.invariant_constraints, index):
            Z.add_constraint(closed_constraint(c))
        if Z.is_empty():
            return None
        got = Z.maximize(Linear_Expression(Variable(2 * n)))
        if not got["bounded"]:
            return None
        return Fraction(int(got["sup_n"]), int(got["sup_d"]))

    def unsafe_at(self, locs: tuple[str, ...]) -> list:
        """The unsafe disjuncts whose locations match ``locs``, as ``(index, polyhedron)``."""
        got = self._unsafe_at.get(locs)
        if got is None:
            if self._unsafe is None:
                from gnc.backends.reach.polyhedra import polyhedron

                self._unsafe = [(j, d, polyhedron(self.fix.space.dim, self.fix.ppl(d.constraints)))
                                for j, d in enumerate(self.system.unsafe.disjuncts)]
            got = self._unsafe_at[locs] = [(j, U) for j, d, U in self._unsafe
                                           if self.paths.matches(locs, d.locations)]
        return got

    def explore(self, watch_blocking: bool = True, hits: bool = True):
        """The exploration (never stopping at a hit); an :class:`~.paths.ExploreOutcome`.

        ``hits=False`` skips the unsafe tests (``outcome.hits`` stays empty): the blocking and
        time-lock warnings of a *safe* answer do not need them.
        """
        from ppl import NNC_Polyhedron

        from gnc.backends.reach.paths import ExploreOutcome
        from gnc.backends.reach.polyhedra import polyhedron

        start = time.monotonic()
        limits = self.limits
        out = ExploreOutcome(True, "")
        queue: deque[_Node] = deque()
        dim = self.fix.space.dim
        for disj in self.system.initial.disjuncts:
            init = polyhedron(dim, self.fix.ppl(disj.constraints))
            for locs in self.paths.initial_tuples(disj.locations):
                E = NNC_Polyhedron(init)
                E.intersection_assign(self.fix.data(locs).invariant)
                queue.append(_Node(locs, E, ()))
        while queue:
            if limits.timeout is not None and time.monotonic() - start > limits.timeout:
                out.complete, out.reason = False, f"timeout after {limits.timeout:g} s"
                break
            node = queue.popleft()
            if node.entry is None:  # a child whose image was left for when it is explored
                node.entry = self.image(*node.pending)
                node.pending = None
                if node.entry is None:
                    continue  # the path engine would not have queued it
            elif not node.trail and node.entry.is_empty():
                continue  # an initial tuple whose invariant the initial region misses
            enabled = False
            for mode in self.modes(node.locs):
                out.states += 1
                if out.states > limits.max_states:
                    out.complete, out.reason = False, f"more than {limits.max_states} symbolic states"
                    return out
                X = self.exits(node, mode)
                if X is None:
                    continue
                out.reached.add(node.locs)
                trail = node.trail + (_Rec(node.locs),)
                for j, U in self.unsafe_at(node.locs) if hits else ():
                    if not X.is_disjoint_from(U):
                        out.hits.append(ProbeHit(j, trail))
                moves, blocked = self.paths.moves(node.locs)
                if watch_blocking:
                    for b in blocked:
                        out.blocked.append((node.locs, b, self._can(X, b)))
                guarded: dict = {}
                for move in moves:
                    if move.is_identity_on(node.locs):
                        enabled = True
                        continue
                    if enabled:
                        # the image is needed only if the child is explored: the bound on the
                        # states usually stops the search before most children are reached
                        queue.append(_Node(move.target, None, trail, (X, move, guarded)))
                        continue
                    child = self.image(X, move, guarded)
                    if child is None:
                        continue
                    enabled = True
                    queue.append(_Node(move.target, child, trail))
            if not enabled and watch_blocking:
                sup = self.sup_dwell(node)
                if sup is not None:
                    out.timelocks.append((node.locs, sup))
        return out

    def _can(self, X, b) -> bool:
        """Some combination of the offering automata's edges has a guard that meets ``X``."""
        from itertools import product as cartesian

        for combo in cartesian(*b.offers):
            if _meet(X, [c for t in combo for c in self._edge(t)], need=False) is not None:
                return True
        return False


def _meet(X, constraints: list, need: bool = True):
    """``X & constraints``, or ``None`` when it is empty (``need=False``: any non-``None`` value
    means non-empty, the polyhedron itself may not be built).

    PPL's ``relation_with`` answers from ``X``'s generators, without the conversion an emptiness
    test after adding the constraints costs: a constraint disjoint from ``X`` makes the
    intersection empty, constraints that ``X`` satisfies add nothing, and one that only meets
    ``X`` settles the emptiness when it is the only one left.
    """
    from ppl import NNC_Polyhedron, Poly_Con_Relation

    disjoint, inside = Poly_Con_Relation.is_disjoint(), Poly_Con_Relation.is_included()
    rest = []
    for c in constraints:
        rel = X.relation_with(c)
        if rel.implies(disjoint):
            return None
        if not rel.implies(inside):
            rest.append(c)
    if not rest:
        return X  # X satisfies every constraint (never mutated by the callers)
    if len(rest) == 1 and not need:
        return X  # it meets X: non-empty
    G = NNC_Polyhedron(X)
    for c in rest:
        G.add_constraint(c)
    return None if G.is_empty() else G


def explore(system: System, limits, watch_blocking: bool = True, hits: bool = True):
    """The probe's exploration: :class:`Probe` with pplpy, else the path engine's (the same nodes).

    ``hits=False``: the unsafe tests may be skipped (the warnings of a *safe* answer).
    """
    from gnc.backends.reach.polyhedra import load_ppl

    if load_ppl():
        return Probe(system, limits).explore(watch_blocking=watch_blocking, hits=hits)
    from gnc.backends.reach.paths import PathEngine

    return PathEngine(system, limits).explore(stop_at_first=False, watch_blocking=watch_blocking)
