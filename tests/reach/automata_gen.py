"""Generated small hybrid automata and an independent random simulator, for the checker's tests.

The generator (a hypothesis strategy) builds :class:`~gnc.ir.automaton.System` values straight in
the IR: one main automaton of 2-4 locations over 1-3 variables (analog or clock, optionally one
parameter), random rational rate intervals (some strict, some unbounded or free), invariants,
guards and resets, and optionally a two-location partner automaton that shares a label, so the
blocking semantics of HyTech's joint labels is exercised too.

The simulator does not use either engine: it samples concrete runs from the IR semantics (a rate
vector in each location tuple's rate set, a dwell inside the invariant, an enabled joint move),
with a seeded :class:`numpy.random.Generator`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import product as cartesian
from typing import Mapping

import numpy as np
from hypothesis import strategies as st

from gnc.ir.automaton import (
    Automaton,
    Constraint,
    LinExpr,
    Location,
    Region,
    RegionDisjunct,
    Reset,
    System,
    Transition,
    Variable,
)

FIXED = {"clock": Fraction(1), "discrete": Fraction(0), "parameter": Fraction(0)}
SMALL = [Fraction(v) for v in (-2, -1, 0, 1, 2)] + [Fraction(1, 2), Fraction(3, 2), Fraction(-1, 2)]
POSITIVE = [Fraction(v) for v in (1, 2, 3, 4)] + [Fraction(1, 2), Fraction(5, 2)]


def _c(coeffs: Mapping[str, Fraction | int], const: Fraction | int, rel: str) -> Constraint:
    return Constraint(LinExpr.of(coeffs, const), rel)  # type: ignore[arg-type]


@st.composite
def small_systems(draw, max_locations: int = 4, acyclic: bool = False) -> System:
    """A random small system: 2-4 locations, 1-3 variables, optional parameter and partner.

    ``acyclic``: every edge of the main automaton goes to a later location (the product then
    has finitely many paths, which the path engine enumerates to the end).
    """
    nvars = draw(st.integers(1, 3))
    kinds = [draw(st.sampled_from(["analog", "analog", "clock"])) for _ in range(nvars)]
    names = [f"x{i}" for i in range(nvars)]
    has_param = draw(st.booleans())
    variables = [Variable(n, k) for n, k in zip(names, kinds)]
    if has_param:
        variables.append(Variable("p", "parameter"))
    partner = draw(st.booleans())
    nloc = draw(st.integers(2, max_locations))
    bounds = POSITIVE + (["p"] if has_param else [])

    def atom() -> Constraint:
        var = draw(st.sampled_from(names))
        rel = draw(st.sampled_from(["<=", ">=", "<", ">", "="]))
        form = draw(st.sampled_from(["const", "const", "diff"] + (["param"] if has_param else [])))
        if form == "diff" and nvars > 1:
            other = draw(st.sampled_from([n for n in names if n != var]))
            return _c({var: 1, other: -1}, -draw(st.sampled_from(SMALL)), rel)
        if form == "param":
            return _c({var: 1, "p": -1}, 0, rel)
        return _c({var: 1}, -draw(st.sampled_from(POSITIVE + [Fraction(0)])), rel)

    locations = []
    for i in range(nloc):
        rates: list[Constraint] = []
        for n, k in zip(names, kinds):
            if k != "analog":
                continue
            shape = draw(st.sampled_from(["interval", "interval", "interval", "equal", "free", "strict", "ray"]))
            lo = draw(st.sampled_from(SMALL))
            hi = lo + draw(st.sampled_from([Fraction(0), Fraction(1, 2), Fraction(1), Fraction(2)]))
            if shape == "interval":
                rates += [_c({n: 1}, -lo, ">="), _c({n: 1}, -hi, "<=")]
            elif shape == "equal":
                rates.append(_c({n: 1}, -lo, "="))
            elif shape == "strict":
                rates += [_c({n: 1}, -lo, ">"), _c({n: 1}, -(lo + 1), "<=")]
            elif shape == "ray":
                rates.append(_c({n: 1}, -lo, ">="))
        invariant: list[Constraint] = []
        if draw(st.booleans()):
            var = draw(st.sampled_from(names))
            invariant.append(Constraint(_inv(var, draw(st.sampled_from(bounds))), "<="))
        transitions = []
        for _ in range(draw(st.integers(1, 3))):
            # Mostly forward edges so that many systems are acyclic and both engines conclude.
            if i == nloc - 1 and acyclic:
                break
            if not acyclic and draw(st.integers(0, 4)) == 0:
                target = draw(st.integers(0, nloc - 1))
            else:
                target = min(nloc - 1, i + draw(st.integers(1, 2)))
            guard = tuple(atom() for _ in range(draw(st.integers(0, 3))))
            resets: list[Reset] = []
            if draw(st.booleans()):
                var = draw(st.sampled_from(names))
                value = draw(st.sampled_from([Fraction(0), Fraction(1), "copy"]))
                if value == "copy" and nvars > 1:
                    other = draw(st.sampled_from([n for n in names if n != var]))
                    resets.append(Reset(var, LinExpr.var(other)))
                else:
                    resets.append(Reset(var, LinExpr.constant(0 if value == "copy" else value)))
            label = "a" if partner and draw(st.integers(0, 2)) == 0 else None
            transitions.append(Transition(f"L{target}", guard, label, tuple(resets)))
        locations.append(Location(f"L{i}", tuple(invariant), tuple(rates), tuple(transitions)))
    automata = [Automaton("A", ("a",) if partner else (), tuple(locations), "L0")]
    if partner:
        # B offers 'a' in M0 only: A's 'a'-edges are blocked while B is in M1 (HyTech).
        m0 = Location("M0", (), (), (Transition("M1", (), "a", ()),))
        m1 = Location("M1", (), (), (Transition("M0", (atom(),), None, ()),))
        automata.append(Automaton("B", ("a",), (m0, m1), "M0"))
    init_cons = [_c({n: 1}, 0, "=") if draw(st.booleans()) else _c({n: 1}, -1, "<=") for n in names]
    init_cons += [_c({n: 1}, 0, ">=") for n in names]
    if has_param:
        init_cons += [_c({"p": 1}, 0, ">="), _c({"p": 1}, -3, "<=")]
    init_locs = (("A", "L0"),) + ((("B", "M0"),) if partner else ())
    unsafe_loc = f"L{draw(st.integers(1, nloc - 1))}"
    unsafe_cons = tuple(atom() for _ in range(draw(st.integers(1, 2))))
    unsafe = Region((RegionDisjunct((("A", unsafe_loc),), unsafe_cons),))
    return System(tuple(variables), tuple(automata), Region((RegionDisjunct(init_locs, tuple(init_cons)),)), unsafe)


def _inv(var: str, bound) -> LinExpr:
    if bound == "p":
        return LinExpr.of({var: 1, "p": -1})
    return LinExpr.of({var: 1}, -bound)


# ---------------------------------------------------------------------------------------------
# An independent simulator.


@dataclass(frozen=True, slots=True)
class Visit:
    locs: tuple[str, ...]
    values: dict


def _rate_box(system: System, locs: tuple[str, ...]):
    """Per variable: (lo, lo_strict, hi, hi_strict) from single-variable rate constraints (None: free)."""
    box: dict[str, list] = {}
    for v in system.variables:
        if v.kind in FIXED:
            box[v.name] = [FIXED[v.kind], False, FIXED[v.kind], False]
        else:
            box[v.name] = [None, False, None, False]
    for a, l in zip(system.automata, locs):
        for c in a.location(l).rates:
            (n, k), = c.expr.coeffs  # the generator writes single-variable rate constraints only
            val = -c.expr.const / k
            rel = c.rel if k > 0 else {"<": ">", "<=": ">=", ">=": "<=", ">": "<", "=": "="}[c.rel]
            b = box[n]
            if rel in (">=", ">", "="):
                if b[0] is None or val > b[0] or (val == b[0] and rel == ">"):
                    b[0], b[1] = val, rel == ">"
            if rel in ("<=", "<", "="):
                if b[2] is None or val < b[2] or (val == b[2] and rel == "<"):
                    b[2], b[3] = val, rel == "<"
    return box


def _frac(rng: np.random.Generator, lo: Fraction, hi: Fraction, open_lo: bool, open_hi: bool) -> Fraction:
    if lo == hi:
        return lo
    u = Fraction(int(rng.integers(1, 8)), 8) if (open_lo or open_hi) else Fraction(int(rng.integers(0, 9)), 8)
    return lo + (hi - lo) * u


def simulate(system: System, rng: np.random.Generator, steps: int = 8) -> list[Visit]:
    """One random run from a random point of the first initial disjunct; the visited states."""
    names = [v.name for v in system.variables]
    d0 = system.initial.disjuncts[0]
    order = [a.name for a in system.automata]
    locs = tuple(dict(d0.locations)[a] for a in order)
    values = {n: Fraction(0) for n in names}
    # The generator's initial regions are boxes 0 <= x <= 1 or x = 0 (p in [0, 3]).
    for n in names:
        ub = [c for c in d0.constraints if c.expr.variables == (n,) and c.rel == "<="]
        eq = [c for c in d0.constraints if c.expr.variables == (n,) and c.rel == "="]
        if eq:
            values[n] = -eq[0].expr.const
        elif ub:
            values[n] = _frac(rng, Fraction(0), -ub[0].expr.const, False, False)
    visits: list[Visit] = []

    def inv_ok(ls, vals) -> bool:
        return all(c.holds(vals) for a, l in zip(system.automata, ls) for c in a.location(l).invariant)

    if not inv_ok(locs, values) or not all(c.holds(values) for c in d0.constraints):
        return visits
    for _ in range(steps):
        visits.append(Visit(locs, dict(values)))
        box = _rate_box(system, locs)
        if any(b[0] is not None and b[2] is not None and (b[0] > b[2] or (b[0] == b[2] and (b[1] or b[3])))
               for b in box.values()):
            rate = None  # empty rate set: time cannot pass
        else:
            rate = {}
            for n, (lo, ls_, hi, hs) in box.items():
                lo_ = lo if lo is not None else (hi - 2 if hi is not None else Fraction(-2))
                hi_ = hi if hi is not None else lo_ + 2
                rate[n] = _frac(rng, lo_, hi_, ls_, hs)
        tmax: Fraction | None = Fraction(0) if rate is None else None
        strict_at_max = False
        if rate is not None:
            for a, l in zip(system.automata, locs):
                for c in a.location(l).invariant:
                    # c: e(x) REL 0 with e(x + t r) = e(x) + t * slope
                    slope = sum((q * rate[n] for n, q in c.expr.coeffs), Fraction(0))
                    val = c.expr.evaluate(values)
                    if c.rel in ("<=", "<") and slope > 0:
                        lim = -val / slope
                    elif c.rel in (">=", ">") and slope < 0:
                        lim = -val / slope
                    elif c.rel == "=" and slope != 0:
                        lim = Fraction(0)
                    else:
                        continue
                    if tmax is None or lim < tmax:
                        tmax, strict_at_max = lim, c.strict
        cap = Fraction(4) if tmax is None else tmax
        dwell = _frac(rng, Fraction(0), cap, False, strict_at_max)
        if rate is not None and dwell > 0:
            mid = {n: values[n] + rate[n] * dwell / 2 for n in names}
            visits.append(Visit(locs, mid))
            values = {n: values[n] + rate[n] * dwell for n in names}
        if not inv_ok(locs, values):
            break
        visits.append(Visit(locs, dict(values)))
        moves = _enabled(system, locs, values)
        if not moves:
            break
        target, new_values = moves[int(rng.integers(0, len(moves)))]
        locs, values = target, new_values
    return visits


def _enabled(system: System, locs: tuple[str, ...], values: dict) -> list:
    """Every joint move enabled at ``values`` whose target state satisfies the target invariant."""
    automata = system.automata
    candidates = []
    for i, (a, l) in enumerate(zip(automata, locs)):
        for t in a.location(l).transitions:
            if t.label is None:
                candidates.append(((i, t),))
    labels = sorted({lab for a in automata for lab in a.synclabs})
    for lab in labels:
        owners = [i for i, a in enumerate(automata) if lab in a.synclabs]
        options = [[(i, t) for t in automata[i].location(locs[i]).transitions if t.label == lab] for i in owners]
        if all(options):
            candidates.extend(cartesian(*options))
    out = []
    for combo in candidates:
        if not all(c.holds(values) for _, t in combo for c in t.guard):
            continue
        new = dict(values)
        target = list(locs)
        for i, t in combo:
            target[i] = t.target
            for r in t.resets:
                new[r.var] = r.expr.evaluate(values)
        target_t = tuple(target)
        if all(c.holds(new) for a, l in zip(automata, target_t) for c in a.location(l).invariant):
            out.append((target_t, new))
    return out


def in_unsafe(system: System, visit: Visit) -> bool:
    order = [a.name for a in system.automata]
    locs = dict(zip(order, visit.locs))
    return any(all(locs.get(a) == l for a, l in d.locations) and all(c.holds(visit.values) for c in d.constraints)
               for d in system.unsafe.disjuncts)
