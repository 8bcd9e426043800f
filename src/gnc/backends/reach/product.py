"""The parallel composition of a :class:`~gnc.ir.automaton.System`, built on the fly.

HyTech's product semantics (``docs/semantics.md``):

* a location tuple holds one location per automaton; its invariant is the conjunction of theirs;
* its rate set is the conjunction of every automaton's rate constraints there; a variable that no
  automaton constrains there has an arbitrary rate; clocks have rate 1, discrete variables and
  parameters rate 0, whatever the automata say (the reader rejects contradicting rates);
* an unlabelled transition moves its automaton alone (interleaving);
* a label is taken jointly by *every* automaton that declares it, each with one of its transitions
  with that label from its current location; if one of them offers none, the label is blocked.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from itertools import product as cartesian

from gnc.ir.automaton import Constraint, LinExpr, System, Transition

FIXED_RATE = {"clock": Fraction(1), "discrete": Fraction(0), "parameter": Fraction(0)}


@dataclass(frozen=True, slots=True)
class Move:
    """A joint discrete step of the product."""

    label: str | None
    movers: tuple[int, ...]  #: indices of the automata that move
    transitions: tuple[Transition, ...]  #: one per mover
    target: tuple[str, ...]
    guard: tuple[Constraint, ...]
    resets: tuple[tuple[str, tuple[LinExpr, ...]], ...]  #: var -> the expressions assigned to it

    def is_identity_on(self, source: tuple[str, ...]) -> bool:
        """Same location tuple and every assigned variable keeps its value: the successor is subsumed."""
        if self.target != source:
            return False
        for var, exprs in self.resets:
            if any(e.coeffs != ((var, Fraction(1)),) or e.const != 0 for e in exprs):
                return False
        return True


@dataclass(frozen=True, slots=True)
class Blocked:
    """A label some automata offer in a location tuple while others that declare it do not."""

    label: str
    offering: tuple[int, ...]
    offers: tuple[tuple[Transition, ...], ...]  #: per offering automaton, its transitions with the label
    blocking: tuple[int, ...]


class Product:
    """Location tuples, their invariants, rates and moves, computed when first asked for."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.automata = system.automata
        self.kinds = {v.name: v.kind for v in system.variables}
        self.names = system.names
        self._locs = [{loc.name: loc for loc in a.locations} for a in system.automata]
        labels: dict[str, list[int]] = {}
        for i, a in enumerate(system.automata):
            for lab in a.synclabs:
                labels.setdefault(lab, []).append(i)
        self.label_owners = {lab: tuple(ix) for lab, ix in labels.items()}
        self.invariant = lru_cache(maxsize=None)(self._invariant)
        self.rates = lru_cache(maxsize=None)(self._rates)
        self.moves = lru_cache(maxsize=None)(self._moves)

    @property
    def size(self) -> int:
        n = 1
        for a in self.automata:
            n *= len(a.locations)
        return n

    def location(self, i: int, name: str):
        return self._locs[i][name]

    def _invariant(self, locs: tuple[str, ...]) -> tuple[Constraint, ...]:
        return tuple(c for i, name in enumerate(locs) for c in self._locs[i][name].invariant)

    def _rates(self, locs: tuple[str, ...]) -> tuple[tuple[Constraint, ...], frozenset[str]]:
        """Rate constraints of the tuple, and the variables whose rate is neither fixed nor constrained."""
        cons = tuple(c for i, name in enumerate(locs) for c in self._locs[i][name].rates)
        mentioned = {v for c in cons for v in c.variables}
        free = frozenset(n for n in self.names if self.kinds[n] not in FIXED_RATE and n not in mentioned)
        return cons, free

    def _moves(self, locs: tuple[str, ...]) -> tuple[tuple[Move, ...], tuple[Blocked, ...]]:
        moves: list[Move] = []
        blocked: list[Blocked] = []
        for i, name in enumerate(locs):
            for t in self._locs[i][name].transitions:
                if t.label is None:
                    moves.append(self._move(locs, None, (i,), (t,)))
        for label, owners in self.label_owners.items():
            offers = [tuple(t for t in self._locs[i][locs[i]].transitions if t.label == label) for i in owners]
            if all(offers):
                for combo in cartesian(*offers):
                    moves.append(self._move(locs, label, owners, combo))
            elif any(offers):
                offering = tuple(i for i, o in zip(owners, offers) if o)
                blocked.append(Blocked(label, offering, tuple(o for o in offers if o),
                                       tuple(i for i, o in zip(owners, offers) if not o)))
        return tuple(moves), tuple(blocked)

    def _move(self, locs, label, movers, transitions) -> Move:
        target = list(locs)
        guard: list[Constraint] = []
        resets: dict[str, list[LinExpr]] = {}
        for i, t in zip(movers, transitions):
            target[i] = t.target
            guard.extend(t.guard)
            for r in t.resets:
                resets.setdefault(r.var, []).append(r.expr)
        return Move(label, tuple(movers), tuple(transitions), tuple(target), tuple(guard),
                    tuple((v, tuple(es)) for v, es in resets.items()))

    def initial_tuples(self, located: tuple[tuple[str, str], ...]) -> list[tuple[str, ...]]:
        """Full tuples matching a partial location assignment (unnamed automata: any location)."""
        fixed = dict(located)
        choices = [[fixed[a.name]] if a.name in fixed else list(a.location_names) for a in self.automata]
        return [tuple(c) for c in cartesian(*choices)]

    def matches(self, locs: tuple[str, ...], located: tuple[tuple[str, str], ...]) -> bool:
        index = {a.name: i for i, a in enumerate(self.automata)}
        return all(locs[index[a]] == loc for a, loc in located)


def is_cyclic(system: System) -> bool:
    """Some automaton has a cycle of transitions other than self-loops that change nothing.

    The product of acyclic automata is acyclic, so then every path is finite and the path engine
    terminates; otherwise it may not (the fixpoint engine is the one for cycles).
    """
    for a in system.automata:
        succ: dict[str, set[str]] = {loc.name: set() for loc in a.locations}
        for loc in a.locations:
            for t in loc.transitions:
                identity = t.target == loc.name and all(
                    r.expr.coeffs == ((r.var, Fraction(1)),) and r.expr.const == 0 for r in t.resets)
                if not identity:
                    succ[loc.name].add(t.target)
        state: dict[str, int] = {}  # 1 on the stack, 2 done

        def visit(n: str) -> bool:
            state[n] = 1
            for m in succ.get(n, ()):
                if state.get(m) == 1 or (m not in state and visit(m)):
                    return True
            state[n] = 2
            return False

        if any(n not in state and visit(n) for n in succ):
            return True
    return False
