r"""The path engine: symbolic forward reachability, one exact LP per path prefix (after BACH).

A *path* is a sequence of location tuples joined by product moves.  Its runs are the solutions of
one linear system over the values at every jump and the dwell times:

* columns: the parameters :math:`p` (constant along the run), the initial values :math:`v^0` of the
  other variables, and per step :math:`k` the dwell time :math:`t_k` and the displacement
  :math:`d_k = w_k - v_k` of each variable whose rate is not fixed;
* the initial region on :math:`v^0`; at each step the invariant at the entry :math:`v_k` and at the
  exit :math:`w_k = v_k + d_k` (convex invariant, straight-line flow: enough); the rate polytope
  :math:`R = \{r : A r \le b\}` scaled by the dwell time, :math:`A d_k \le t_k b`, :math:`t_k \ge 0`
  (clocks: :math:`d = t_k`; discrete variables and parameters: :math:`d = 0`);
* the guard of the move on :math:`w_k`, then :math:`v_{k+1} = \mathrm{reset}(w_k)` (variables not
  assigned keep their value).

When :math:`R` has strict constraints or is unbounded, :math:`\{(t, d) : A d \le t b, t \ge 0\}` is not
exactly :math:`\{(t, t r) : r \in R, t \ge 0\}` at :math:`t = 0`; such a step is split into the two exact
cases *no dwell* (:math:`t = 0, d = 0`) and *positive dwell* (:math:`t > 0`).  A prefix whose system is
infeasible is not extended (prefix pruning); a move that returns to the same location tuple without
changing any variable is skipped (its successor is contained in the current symbolic state, because
:math:`tR + sR = (t+s)R` for convex :math:`R`).  Every feasibility answer is exact
(:mod:`.exact`); a bound on the number of symbolic states or on time makes the answer
*inconclusive*.  Cyclic products that do not become infeasible are left to the fixpoint engine.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product as cartesian
from typing import Hashable

from gnc.backends.reach import exact
from gnc.backends.reach.exact import Row, rows_from
from gnc.backends.reach.product import FIXED_RATE, Move, Product
from gnc.backends.reach.result import CheckResult, Counterexample, Jump, Stats, Step
from gnc.ir.automaton import Constraint, LinExpr, System

Col = Hashable
Aff = dict  # Col | None -> Fraction; the key None holds the constant

_ZERO = Fraction(0)
#: systems with at least this many rows go to HiGHS first (answers still certified exactly)
FLOAT_LP_ROWS = 56


@dataclass(frozen=True, slots=True)
class Limits:
    max_states: int = 100_000  #: symbolic states (path prefixes) before *inconclusive*
    timeout: float | None = None  #: seconds before *inconclusive*


def _at(expr: LinExpr, state: dict[str, Aff]) -> Aff:
    out: Aff = {None: expr.const}
    for name, c in expr.coeffs:
        for col, v in state[name].items():
            out[col] = out.get(col, _ZERO) + c * v
    return out


def _row(aff: Aff, rel: str) -> Row:
    coeffs = {k: v for k, v in aff.items() if k is not None and v != 0}
    return rows_from([(coeffs, rel, -aff.get(None, _ZERO))])[0]


def _constraint_row(c: Constraint, state: dict[str, Aff]) -> Row:
    return _row(_at(c.expr, state), c.rel)


def _evaluate(aff: Aff, point: dict) -> Fraction:
    return sum((v * (point.get(k, _ZERO) if k is not None else 1) for k, v in aff.items()), _ZERO)


@dataclass(frozen=True, slots=True)
class _StepRec:
    locs: tuple[str, ...]
    entry: dict
    dwell: Aff
    exit: dict
    move: Move | None


@dataclass(slots=True)
class _Node:
    locs: tuple[str, ...]
    entry: dict
    rows: tuple[Row, ...]
    trail: tuple[_StepRec, ...]
    via_zero_dwell: bool = False  # the node's entry rows were proven feasible by the parent


@dataclass
class _Hit:
    disjunct: int
    rows: tuple[Row, ...]
    trail: tuple[_StepRec, ...]


@dataclass
class ExploreOutcome:
    """Raw result of an exploration (before counterexamples and parameter regions are built)."""

    complete: bool
    reason: str
    hits: list[_Hit] = field(default_factory=list)
    reached: set = field(default_factory=set)
    states: int = 0
    lps: int = 0
    #: (location tuple, Blocked, whether the offering guards can hold) seen at reachable states
    blocked: list = field(default_factory=list)
    #: location tuples where a time-lock was seen: (locs, sup dwell)
    timelocks: list = field(default_factory=list)


class _OutOfTime(Exception):
    """The exploration's time limit passed (raised by :meth:`PathEngine.feasible`)."""


class PathEngine:
    """Breadth-first exploration of path prefixes (shortest counterexamples first)."""

    def __init__(self, system: System, limits: Limits = Limits()) -> None:
        self.system = system
        self.product = Product(system)
        self.limits = limits
        self.kinds = self.product.kinds
        self._modes: dict[tuple[str, ...], tuple[str, ...]] = {}
        self._ids = 0
        self.lps = 0
        self._float = None  # the HiGHS front (floatlp.FloatLP), made when a system is large
        self._deadline: float | None = None  # monotonic time; set only while explore runs

    # -- LP ----------------------------------------------------------------------------------
    def feasible(self, rows) -> exact.LPResult:
        """Certified feasibility: exact simplex for small systems, HiGHS + exact certificates for large.

        During :meth:`explore` with a timeout, an LP asked for past the deadline raises
        :class:`_OutOfTime` instead: the limit then bounds the expansion of one state too (its
        unsafe tests, guards and blocking checks are each an LP), not only the queue.
        """
        if self._deadline is not None and time.monotonic() > self._deadline:
            raise _OutOfTime
        self.lps += 1
        if len(rows) >= FLOAT_LP_ROWS:
            front = self._float_front()
            if front:
                return front.feasible(rows)
        return exact.feasible(rows)

    def _float_front(self):
        """The HiGHS front (made once), or ``False`` when highspy is not installed."""
        if self._float is None:
            try:
                from gnc.backends.reach.floatlp import FloatLP

                self._float = FloatLP()
            except ImportError:
                self._float = False
        return self._float

    # -- time elapse ---------------------------------------------------------------------------
    def modes(self, locs: tuple[str, ...]) -> tuple[str, ...]:
        """``general`` (t >= 0 exact), or the split ``zero``/``positive``, or only ``zero`` (no rate)."""
        if locs in self._modes:
            return self._modes[locs]
        cons, free = self.product.rates(locs)
        rrows = []
        for c in cons:
            aff: Aff = {None: c.expr.const}
            for v, a in c.expr.coeffs:
                kind = self.kinds[v]
                if kind in FIXED_RATE:
                    aff[None] += a * FIXED_RATE[kind]
                else:
                    aff[("r", v)] = aff.get(("r", v), _ZERO) + a
            rrows.append(_row(aff, c.rel))
        if not self.feasible(rrows).feasible:
            mode: tuple[str, ...] = ("zero",)
        elif free or any(r.rel == "<" for r in rrows) or self._unbounded(rrows):
            mode = ("zero", "positive")
        else:
            mode = ("general",)
        self._modes[locs] = mode
        return mode

    def _unbounded(self, rrows: list[Row]) -> bool:
        """The rate polytope has a nonzero recession direction."""
        cone = [Row(r.coeffs, "=" if r.rel == "=" else "<=", _ZERO) for r in rrows]
        keys = sorted({k for r in rrows for k in r.coeffs}, key=repr)
        box = [Row({k: Fraction(s)}, "<=", Fraction(1)) for k in keys for s in (1, -1)]
        for k in keys:
            for s in (1, -1):
                self.lps += 1
                status, _pt, value = exact.maximize(cone + box, {k: Fraction(s)})
                if status == "optimal" and value > 0:
                    return True
        return False

    def elapse(self, locs, entry: dict, mode: str) -> tuple[Aff, dict, list[Row]]:
        """Dwell time, exit state and the rows of one time step in ``mode``."""
        if mode == "zero":
            return {}, entry, []
        self._ids += 1
        nid = self._ids
        t_col = ("t", nid)
        t: Aff = {t_col: Fraction(1)}
        rows = [_row({t_col: Fraction(-1)}, "<" if mode == "positive" else "<=")]
        d: dict[str, Aff] = {}
        for v in self.product.names:
            kind = self.kinds[v]
            if kind in FIXED_RATE:
                d[v] = {t_col: FIXED_RATE[kind]} if FIXED_RATE[kind] != 0 else {}
            else:
                d[v] = {("d", nid, v): Fraction(1)}
        cons, _free = self.product.rates(locs)
        for c in cons:
            aff: Aff = {t_col: c.expr.const}
            for v, a in c.expr.coeffs:
                for col, val in d[v].items():
                    aff[col] = aff.get(col, _ZERO) + a * val
            rows.append(_row(aff, c.rel))
        exit_state = {}
        for v in self.product.names:
            aff = dict(entry[v])
            for col, val in d[v].items():
                aff[col] = aff.get(col, _ZERO) + val
            exit_state[v] = aff
        return t, exit_state, rows

    # -- exploration ---------------------------------------------------------------------------
    def explore(self, stop_at_first: bool = True, watch_blocking: bool = True) -> ExploreOutcome:
        """Explore the symbolic paths breadth first; a bound stops it with ``complete = False``."""
        start = time.monotonic()
        out = ExploreOutcome(True, "")
        self._deadline = None if self.limits.timeout is None else start + self.limits.timeout
        try:
            return self._explore(start, out, stop_at_first, watch_blocking)
        except _OutOfTime:
            # hits found so far stay (each has its own exact LP); the rest is unknown
            out.complete, out.reason = False, f"timeout after {self.limits.timeout:g} s"
            out.lps = self.lps
            return out
        finally:
            self._deadline = None

    def _explore(self, start: float, out: ExploreOutcome, stop_at_first: bool, watch_blocking: bool) -> ExploreOutcome:
        system = self.system
        state0 = {}
        for v in system.variables:
            state0[v.name] = {("p", v.name) if v.kind == "parameter" else ("v0", v.name): Fraction(1)}
        queue: deque[_Node] = deque()
        for disj in system.initial.disjuncts:
            rows = tuple(_constraint_row(c, state0) for c in disj.constraints)
            for locs in self.product.initial_tuples(disj.locations):
                inv = tuple(_constraint_row(c, state0) for c in self.product.invariant(locs))
                queue.append(_Node(locs, state0, rows + inv, ()))
        unsafe = list(enumerate(system.unsafe.disjuncts))
        while queue:
            if self.limits.timeout is not None and time.monotonic() - start > self.limits.timeout:
                out.complete, out.reason = False, f"timeout after {self.limits.timeout:g} s"
                break
            node = queue.popleft()
            if not node.via_zero_dwell:
                if not self.feasible(node.rows).feasible:
                    continue
            enabled = False
            for mode in self.modes(node.locs):
                out.states += 1
                if out.states > self.limits.max_states:
                    out.complete, out.reason = False, f"more than {self.limits.max_states} symbolic states"
                    out.lps = self.lps
                    return out
                status = self._expand(node, mode, out, queue, unsafe, stop_at_first, watch_blocking)
                if status == "stop":
                    out.lps = self.lps
                    return out
                enabled = enabled or status == "enabled"
            if not enabled and watch_blocking:
                # neither mode offers a move: a time-lock if the dwell is bounded
                sup = self._sup_dwell(node, "general" if self.modes(node.locs) != ("zero",) else "zero")
                if sup is not None:
                    out.timelocks.append((node.locs, sup))
        out.lps = self.lps
        return out

    def _expand(self, node: _Node, mode: str, out: ExploreOutcome, queue, unsafe, stop_at_first: bool,
                watch_blocking: bool) -> str:
        """One time step of ``node`` in ``mode``, its unsafe tests and its moves.

        Returns ``stop`` (first counterexample found), ``enabled`` (some move or a subsumed
        self-loop is possible), ``none`` (no move) or ``empty`` (this mode has no state).
        """
        dwell, exit_state, erows = self.elapse(node.locs, node.entry, mode)
        rows = node.rows + tuple(erows)
        if mode != "zero":
            rows += tuple(_constraint_row(c, exit_state) for c in self.product.invariant(node.locs))
            if mode == "positive" and not self.feasible(rows).feasible:
                return "empty"
        out.reached.add(node.locs)
        for j, disj in unsafe:
            if not self.product.matches(node.locs, disj.locations):
                continue
            urows = rows + tuple(_constraint_row(c, exit_state) for c in disj.constraints)
            if self.feasible(urows).feasible:
                trail = node.trail + (_StepRec(node.locs, node.entry, dwell, exit_state, None),)
                out.hits.append(_Hit(j, urows, trail))
                if stop_at_first:
                    out.complete = False
                    out.reason = "stopped at the first counterexample"
                    return "stop"
        moves, blocked = self.product.moves(node.locs)
        if watch_blocking:
            for b in blocked:
                can = False
                for combo in cartesian(*b.offers):
                    guard = [c for t in combo for c in t.guard]
                    if self.feasible(rows + tuple(_constraint_row(c, exit_state) for c in guard)).feasible:
                        can = True
                        break
                out.blocked.append((node.locs, b, can))
        enabled = False
        for move in moves:
            if move.is_identity_on(node.locs):
                enabled = True  # a self-loop that changes nothing: its successors are subsumed
                continue
            grows = tuple(_constraint_row(c, exit_state) for c in move.guard)
            entry, rrows = self._reset(exit_state, move)
            inv = tuple(_constraint_row(c, entry) for c in self.product.invariant(move.target))
            child_rows = rows + grows + tuple(rrows) + inv
            if not self.feasible(child_rows).feasible:
                continue  # prefix pruning
            enabled = True
            step = _StepRec(node.locs, node.entry, dwell, exit_state, move)
            queue.append(_Node(move.target, entry, child_rows, node.trail + (step,), True))
        return "enabled" if enabled else "none"

    def _reset(self, exit_state: dict, move: Move) -> tuple[dict, list[Row]]:
        entry = dict(exit_state)
        rows: list[Row] = []
        for var, exprs in move.resets:
            first = _at(exprs[0], exit_state)
            entry[var] = first
            for other in exprs[1:]:  # two automata assign the same variable: both must agree
                diff = dict(first)
                for k, v in _at(other, exit_state).items():
                    diff[k] = diff.get(k, _ZERO) - v
                rows.append(_row(diff, "="))
        return entry, rows

    def _sup_dwell(self, node: _Node, mode: str) -> Fraction | None:
        """A bound on the dwell in ``node`` when time cannot pass forever (a time-lock), else ``None``.

        The bound is proposed by an LP (exact for small systems, HiGHS for large ones) and then
        confirmed exactly: the dwell exceeding it must be infeasible (certified).
        """
        if mode == "zero" and self.modes(node.locs) == ("zero",):
            return _ZERO
        dwell, exit_state, erows = self.elapse(node.locs, node.entry, "general")
        rows = list(node.rows) + erows + [_constraint_row(c, exit_state) for c in self.product.invariant(node.locs)]
        objective = {k: v for k, v in dwell.items() if k is not None}
        bound = self._propose_sup(rows, objective)
        if bound is None:
            return None
        beyond = rows + [_row({**{k: -v for k, v in objective.items()}, None: bound}, "<")]  # dwell > bound
        if self.feasible(beyond).feasible:
            return None
        return bound

    def _propose_sup(self, rows: list[Row], objective: dict) -> Fraction | None:
        closed = [Row(r.coeffs, "<=" if r.rel == "<" else r.rel, r.rhs) for r in rows]
        self.lps += 1
        if len(rows) < FLOAT_LP_ROWS:
            status, _pt, value = exact.maximize(closed, objective)
            return value if status == "optimal" else None
        front = self._float_front()
        if not front:
            status, _pt, exact_value = exact.maximize(closed, objective)
            return exact_value if status == "optimal" else None
        value = front.maximize(closed, objective)
        if value is None:
            return None
        # a little above the float optimum, as a simple rational: confirmed (or not) exactly
        return Fraction(value + 1e-6).limit_denominator(1000)

    # -- counterexamples -----------------------------------------------------------------------
    def counterexample(self, hit: _Hit, robust: bool = True) -> Counterexample:
        """Exact numbers for a hit, with the largest margin found, validated by replay."""
        from gnc.backends.reach.replay import replay
        from gnc.backends.reach.witness import robust_point

        candidates = []
        if robust:
            pt = robust_point(hit.rows)
            if pt is not None:
                candidates.append(pt)
        res = exact.feasible(hit.rows)
        if res.point is not None:
            candidates.append(res.point)
        for point in candidates:
            cex = self._build(hit, point)
            if not replay(self.system, cex):
                return cex
        raise exact.CertificationError("no counterexample of this path replays exactly")

    def _build(self, hit: _Hit, point: dict) -> Counterexample:
        names = self.product.names
        automata = [a.name for a in self.system.automata]
        steps = []
        for rec in hit.trail:
            entry = tuple((n, _evaluate(rec.entry[n], point)) for n in names)
            ex = tuple((n, _evaluate(rec.exit[n], point)) for n in names)
            jump = None
            if rec.move is not None:
                jump = Jump(rec.move.label, tuple(automata[i] for i in sorted(rec.move.movers)))
            steps.append(Step(tuple(zip(automata, rec.locs)), entry, _evaluate(rec.dwell, point), ex, jump))
        params = tuple((n, point.get(("p", n), _ZERO)) for n in self.system.parameters)
        return Counterexample(params, tuple(steps), hit.disjunct)


def _robust_affordable(limits: Limits, t0: float) -> bool:
    """Whether the largest-margin witness (cvxpy) fits the time that is left.

    A cold cvxpy import alone takes about 1.5 s, more than a short ``--timeout`` leaves; the exact
    simplex vertex is then the counterexample (as exact and as replayed, only nearer a boundary).
    """
    import sys

    if limits.timeout is None or "cvxpy" in sys.modules:
        return True
    return limits.timeout - (time.monotonic() - t0) > 3.0


def check(system: System, limits: Limits = Limits(), vacuity: bool = True) -> CheckResult:
    """Decide the safety question of ``system`` with the path engine."""
    from gnc.backends.reach.params import parameter_region

    from gnc.diagnostics import GncError

    problems = [d for d in system.validate() if d.severity == "error"]
    if problems:  # a programmatic producer (the lowering) built an ill-formed system
        raise GncError(problems)
    t0 = time.monotonic()
    engine = PathEngine(system, limits)
    parametric = bool(system.parameters)
    try:
        outcome = engine.explore(stop_at_first=not parametric, watch_blocking=vacuity)
        cex = engine.counterexample(outcome.hits[0], robust=_robust_affordable(limits, t0)) \
            if outcome.hits else None
    except exact.CertificationError as exc:
        # the exact LP could not confirm an answer (e.g. its pivot limit): no verdict, not a guess
        stats = Stats(iterations=engine.lps, seconds=time.monotonic() - t0, engine="paths",
                      locations_total=engine.product.size)
        return CheckResult("inconclusive", stats=stats, reason=f"exact arithmetic could not confirm an answer: {exc}")
    region = None
    region_complete = True
    if parametric:
        # what is left of the same limit: the region is then incomplete, not late
        deadline = None if limits.timeout is None else t0 + limits.timeout
        region, lps, projected = parameter_region([h.rows for h in outcome.hits], system.parameters, deadline)
        engine.lps += lps
        region_complete = outcome.complete and projected
    if outcome.hits:
        verdict = "unsafe"
    elif outcome.complete:
        verdict = "safe"
    else:
        verdict = "inconclusive"
    warnings: tuple = ()
    if vacuity:
        from gnc.backends.reach.vacuity import vacuity_warnings

        left = limits
        if limits.timeout is not None:
            # the vacuity probe explores again: give it what is left of the limit, not a new one
            from dataclasses import replace

            left = replace(limits, timeout=max(limits.timeout - (time.monotonic() - t0), 1e-3))
        warnings = tuple(vacuity_warnings(system, engine.product, outcome, left))
    stats = Stats(
        symbolic_states=outcome.states,
        locations_reached=len(outcome.reached),
        locations_total=engine.product.size,
        iterations=engine.lps,
        seconds=time.monotonic() - t0,
        engine="paths",
    )
    return CheckResult(
        verdict,  # type: ignore[arg-type]
        cex,
        region,
        region_complete,
        warnings,
        stats,
        outcome.reason if verdict == "inconclusive" else "",
        frozenset(h.disjunct for h in outcome.hits),
        frozenset(outcome.reached),
    )


#: an acyclic product with at least this many paths goes to the fixpoint engine under ``auto``
#: (the path engine enumerates every interleaving; the fixpoint merges them)
MANY_PATHS = 2_000


def path_count(system: System, cap: int = MANY_PATHS) -> int:
    """How many paths the path engine could enumerate (saturated at ``cap``), guards ignored.

    Paths of an acyclic product from its initial tuples, moves that change nothing skipped (as
    the engine does); an upper bound on the engine's symbolic states.  Counted by dynamic
    programming over the reachable tuple graph, so the count itself stays cheap.
    """
    product = Product(system)
    starts: list[tuple[str, ...]] = []
    for d in system.initial.disjuncts:
        starts.extend(product.initial_tuples(d.locations))
    memo: dict[tuple[str, ...], int] = {}
    for s in starts:
        stack = [(s, False)]
        while stack:
            locs, expanded = stack.pop()
            if locs in memo:
                continue
            moves = [m for m in product.moves(locs)[0] if not m.is_identity_on(locs)]
            if not expanded:
                stack.append((locs, True))
                stack.extend((m.target, False) for m in moves if m.target not in memo and m.target != locs)
                continue
            memo[locs] = min(cap, 1 + sum(memo.get(m.target, cap) for m in moves))
    return min(cap, sum(memo.get(s, 0) for s in starts))
