"""Vacuity warnings: why a *safe* answer may be safe for a trivial reason.

* ``HY201`` *blocked label*: in a reachable location tuple, an automaton offers a label whose guard
  can hold, but another automaton that declares the label does not offer it in its current
  location, so the transition cannot be taken (HyTech's joint-label semantics).

A label is treated as an *event emitted* by the automata that guard their transitions with it and
*listened to* by the automata whose transitions with it are all unguarded (``when True``), as in
the paper's Fig. 8 (``health`` emits ``Fair`` when ``s >= alpha``; ``goals`` reacts).  Only a
listener's failure to offer a label is reported: an emitter that does not offer its event in a
location simply cannot produce it there, which is intended.
* ``HY202`` *time-lock*: a reachable location tuple where time can pass only boundedly and no
  transition can be taken: runs stop there.
* ``HY203`` *vacuously unreachable unsafe region*: an unsafe disjunct that is unreachable, but
  becomes reachable when every listener offers every label it declares everywhere (each missing
  label turned into an unguarded self-loop of the listener).
"""

from __future__ import annotations

from dataclasses import replace

from gnc.diagnostics import Diagnostic, Note
from gnc.ir.automaton import System, Transition, format_number


def _or_list(items) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]


def describe_disjunct(d) -> str:
    """``(goals=GetToP1 & health=FAIR & x >= 1)``."""
    parts = [f"{a}={l}" for a, l in d.locations] + [str(c) for c in d.constraints]
    return "(" + (" & ".join(parts) or "True") + ")"


def _fmt_locs(system: System, locs) -> str:
    return "(" + ", ".join(f"{a.name}={l}" for a, l in zip(system.automata, locs)) + ")"


def listeners(system: System) -> dict[str, frozenset[int]]:
    """Per label, the automata that declare it and take it only unguarded (they react to it)."""
    out: dict[str, set[int]] = {}
    emitted: set[str] = set()
    for i, a in enumerate(system.automata):
        for lab in a.synclabs:
            guarded = any(t.label == lab and t.guard and not all(c.expr.is_constant() and c.holds({})
                                                                 for c in t.guard)
                          for loc in a.locations for t in loc.transitions)
            if guarded:
                emitted.add(lab)
            else:
                out.setdefault(lab, set()).add(i)
    # a label that nobody guards is a plain rendezvous: nobody is "the" listener
    return {lab: frozenset(ix) for lab, ix in out.items() if lab in emitted}


def vacuity_warnings(system: System, product, outcome, limits, unreached: set[int] | None = None
                     ) -> list[Diagnostic]:
    """The warnings for one exploration ``outcome`` of the path engine.

    ``unreached`` are the unsafe disjuncts known to be unreachable (by default: those the
    exploration did not hit, when it was complete); HY203 is only considered for them.
    """
    out: list[Diagnostic] = []
    automata = system.automata
    listening = listeners(system)
    # HY201, grouped by (offering automaton, its location, label): the blocking locations are listed
    groups: dict[tuple, dict] = {}
    for locs, b, can in outcome.blocked:
        if not can:
            continue
        for i, trans in zip(b.offering, b.offers):
            key = (i, locs[i], b.label)
            g = groups.setdefault(key, {"blockers": {}, "trans": trans})
            for j in b.blocking:
                if j in listening.get(b.label, ()):
                    g["blockers"].setdefault((j, locs[j]), None)
    for (i, loc, label), g in groups.items():
        if not g["blockers"]:
            continue
        blockers = list(g["blockers"])
        by_aut: dict[int, list[str]] = {}
        for j, l in blockers:
            by_aut.setdefault(j, []).append(l)
        parts = [f"{automata[j].name} is in {_or_list(ls)}" for j, ls in by_aut.items()]
        who = _or_list([automata[j].name for j in by_aut]).replace(" or ", " and ")
        targets = sorted({t.target for t in g["trans"]})
        notes = tuple(
            Note(f"'{automata[j].name}' declares '{label}' but does not offer it in {l}",
                 automata[j].location(l).span)
            for j, l in blockers
        )
        out.append(Diagnostic(
            "HY201",
            f"{automata[i].name} cannot take '{label}' from {loc} to {', '.join(targets)} while "
            + " and ".join(parts) + f": {who} {'declares' if len(by_aut) == 1 else 'declare'} '{label}' "
            "but does not offer it there",
            g["trans"][0].label_span or g["trans"][0].span,
            severity="warning",
            notes=notes,
            help=f"a label is taken jointly by every automaton that declares it; offer '{label}' in "
            "those locations (a self-loop if nothing should happen) if it must never be blocked",
        ))
    seen = set()
    for locs, sup in outcome.timelocks:
        if locs in seen:
            continue
        seen.add(locs)
        spans = [a.location(l).span for a, l in zip(automata, locs)]
        out.append(Diagnostic(
            "HY202",
            f"time-lock in {_fmt_locs(system, locs)}: time can pass at most {format_number(sup)} and no "
            "transition can be taken there",
            spans[0] if spans else None, severity="warning",
            notes=tuple(Note(f"{a.name} is in {l} here", sp) for a, l, sp in zip(automata[1:], locs[1:], spans[1:]))))
    out.extend(_vacuous_unsafe(system, outcome, limits, unreached))
    return out


def offer_everything(system: System) -> System:
    """``system`` where every listener offers each label it listens to in every location (self-loops)."""
    listening = listeners(system)
    new_auts = []
    for i, a in enumerate(system.automata):
        locs = []
        for loc in a.locations:
            missing = [lab for lab in a.synclabs
                       if lab not in loc.offered_labels and i in listening.get(lab, ())]
            if missing:
                loops = tuple(Transition(loc.name, (), lab, (), loc.span) for lab in missing)
                loc = replace(loc, transitions=loc.transitions + loops)
            locs.append(loc)
        new_auts.append(replace(a, locations=tuple(locs)))
    return replace(system, automata=tuple(new_auts))


def _vacuous_unsafe(system: System, outcome, limits, unreached: set[int] | None) -> list[Diagnostic]:
    from gnc.backends.reach.probe import explore

    listening = listeners(system)
    # only a listener's block can make a region vacuously unreachable
    if not system.unsafe.disjuncts or not any(
            can and any(j in listening.get(b.label, ()) for j in b.blocking) for _locs, b, can in outcome.blocked):
        return []
    if unreached is None:
        if not outcome.complete:
            return []
        reached = {h.disjunct for h in outcome.hits}
        unreached = {j for j in range(len(system.unsafe.disjuncts)) if j not in reached}
    unreached = sorted(unreached)
    if not unreached:
        return []
    opened = offer_everything(system)
    unreached = _may_reach(opened, unreached, limits)
    if not unreached:
        return []
    relaxed = explore(opened, limits, watch_blocking=False)
    hits = {}
    for h in relaxed.hits:
        hits.setdefault(h.disjunct, h)
    out = []
    for j in unreached:
        if j in hits:
            d = system.unsafe.disjuncts[j]
            path = " -> ".join(_fmt_locs(system, rec.locs) for rec in hits[j].trail)
            out.append(Diagnostic(
                "HY203",
                f"the unsafe region {describe_disjunct(d)} is unreachable only because labels are blocked: "
                f"if every automaton that reacts to a label offered it everywhere, {path} would reach it",
                d.span, severity="warning"))
    return out


def _may_reach(system: System, disjuncts: list[int], limits) -> list[int]:
    """The ``disjuncts`` that the convex over-approximation of ``system`` meets (a filter).

    The over-approximation (:mod:`.overapprox`, phase 1 of the fixpoint engine) contains every
    reachable state, so a disjunct it does not meet is unreachable and the path exploration can
    only fail to find a run to it: dropping it changes no warning.  Where the over-approximation
    does not complete (its bound, the probe's time) or pplpy is missing, every disjunct is kept.
    On a model whose labels are all offered once opened (the paper's Fig. 8), this replaces a
    full path exploration of the opened model by one hull per location tuple.
    """
    import time

    from gnc.backends.reach.polyhedra import load_ppl

    if not load_ppl():
        return disjuncts
    from gnc.backends.reach.overapprox import overapproximate
    from gnc.backends.reach.search import Product, Search, Targets

    product = Product(system)
    search = Search(product, discrete_dims=tuple(i for i, k in enumerate(product.space.kinds) if k == "discrete"))
    deadline = None if limits.timeout is None else time.perf_counter() + limits.timeout
    hull = overapproximate(system, product, search, Targets(product, system), 20 * limits.max_states, deadline)
    if not hull.complete:
        return disjuncts
    return [j for j in disjuncts if j in hull.hit_disjuncts]


def _region_text(region) -> str:
    if not region:
        return "no parameter valuation"
    parts = [" & ".join(str(c) for c in conj) or "True" for conj in region]
    return " | ".join(f"({p})" if len(region) > 1 else p for p in parts)


def _point_text(point) -> str:
    return ", ".join(f"{n} = {format_number(v)}" for n, v in point.items())


def timelock_warnings(system: System, outcome, reported: set | frozenset = frozenset()) -> list[Diagnostic]:
    """``HY202`` for each confirmed time-lock of a :class:`.timelock.TimelockOutcome`, ``HY204`` for
    each possible one (or for a check that could not run); ``reported``: the tuples whose time-lock
    the probe already reported, as the start of its message, ``time-lock in (..)`` (not repeated)."""
    automata = system.automata
    if not outcome.proved and not outcome.locks and not outcome.possible:
        return [Diagnostic(
            "HY204", f"time-lock freedom is not established: {outcome.reason}", system.unsafe.span or system.span,
            severity="warning",
            help="runs that stop (time cannot pass, no transition enabled) could make 'safe' hold vacuously")]
    out: list[tuple[str, Diagnostic]] = []
    outside = ""
    if outcome.candidate_parameters is not None:
        outside = (f"; for the parameters outside {_region_text(outcome.candidate_parameters)} no reachable "
                   "state time-locks")
    for lock, code in [(l, "HY202") for l in outcome.locks] + [(l, "HY204") for l in outcome.possible]:
        where = _fmt_locs(system, lock.locs)
        if f"time-lock in {where}" in reported:
            continue
        spans = [a.location(l).span for a, l in zip(automata, lock.locs)]
        point = f" such as {_point_text(lock.point)}" if lock.point else ""
        params = "" if lock.parameters is None else f" (for the parameters {_region_text(lock.parameters)})"
        if code == "HY202":
            msg = (f"time-lock in {where}: from the reachable states{point} time cannot pass and no "
                   f"transition can be taken{params}{outside}")
        else:
            msg = (f"possible time-lock in {where}: at states{point} time cannot pass (or only up to a bound it "
                   f"never reaches) and no transition can be taken{params}; the exact search could neither "
                   f"confirm nor refute that they are reachable{outside}")
        out.append((where, Diagnostic(
            code, msg, spans[0] if spans else None, severity="warning",
            notes=tuple(Note(f"{a.name} is in {l} here", sp) for a, l, sp in zip(automata[1:], lock.locs[1:], spans[1:])),
            help="runs stop there: a safety verdict says nothing about what would happen next")))
    return _folded(out)


#: time-lock warnings of one code listed one by one; the rest are named in one more warning
LISTED_TIMELOCKS = 3


def _folded(warnings: list[tuple[str, Diagnostic]]) -> list[Diagnostic]:
    """At most :data:`LISTED_TIMELOCKS` warnings per code, then one that names the other tuples
    (a chain of 128 stages had 129 HY202 warnings of the same shape); ``warnings``: ``(location
    tuple as written, warning)`` pairs."""
    out: list[Diagnostic] = []
    for code in ("HY202", "HY204"):
        same = [(where, w) for where, w in warnings if w.code == code]
        out.extend(w for _, w in same[:LISTED_TIMELOCKS])
        rest = [w for _, w in same[LISTED_TIMELOCKS:]]
        if rest:
            wheres = [where for where, _ in same[LISTED_TIMELOCKS:]]
            shown = ", ".join(wheres[:10]) + (f" and {len(wheres) - 10} more" if len(wheres) > 10 else "")
            what = "time-locks" if code == "HY202" else "possible time-locks"
            out.append(Diagnostic(code, f"{what} in {len(rest)} more location tuples of the same kind: {shown}",
                                  rest[0].span, severity="warning", help=rest[0].help))
    return out
