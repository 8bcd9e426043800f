"""The paper's Section IV preparation: elaborate out, time points, unique ordering, groups.

Every tactic is elaborated out (alternatives share their parent's time points), every goal
gets a start and an end time point, and the temporal constraints between them form a
simple temporal network (difference constraints ``t_j - t_i <= w``):

* a goal's end is not before its start; ``duration [lb, ub]`` bounds ``end - start``;
* a sequence ``A then B`` makes ``end(A) = start(B)``; ``A with B`` shares starts and ends;
* a parent's interval is its elaboration's; roots share the mission's start and end;
* a ``during`` goal has its owner's interval; a ``before`` goal runs from the start of the
  sibling that precedes its owner in a sequence (walking up the tree) to its owner's start;
* ``timing end(A) -> start(B) in [lb, ub]`` bounds ``start(B) - end(A)``.

Equalities are merged with a union-find, orderings with zero lower bounds in cycles are
merged too (they force equality); the rest must be consistent (no negative cycle) and
**uniquely ordered**: any two time points entailed ordered or equal.  The order is checked
in linear time on the precedence DAG (a unique topological order); only pairs it leaves
open are decided exactly with shortest paths.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from gnc.analysis.digraph import (
    DiGraph,
    bellman_ford_potentials,
    dijkstra_lengths,
    has_path,
    strongly_connected_components,
    topological_sort,
)
from gnc.diagnostics import Diagnostic, Note
from gnc.ir import goalnet as ir

MISSION = "<mission>"


@dataclass(frozen=True, slots=True)
class Choice:
    """Goal ``goal`` elaborated with its tactic number ``tactic``."""

    goal: str
    tactic: int


@dataclass
class Schedule:
    """The prepared network: ordered time points, groups and the context of every goal."""

    network: ir.GoalNetwork
    classes: list[list[ir.TimePoint]]  # equal time points, in temporal order
    rank: dict[ir.TimePoint, int]  # time point -> index of its class
    contexts: dict[str, tuple[Choice, ...]]  # goal -> the tactic choices that bring it in
    groups: list["Group"] = field(default_factory=list)
    instants: dict[int, list[str]] = field(default_factory=dict)  # zero-length goals per class
    diagnostics: list[Diagnostic] = field(default_factory=list)

    def start(self, goal: str) -> int:
        return self.rank[ir.TimePoint("start", goal)]

    def end(self, goal: str) -> int:
        return self.rank[ir.TimePoint("end", goal)]

    def compatible(self, a: str, b: str) -> bool:
        """Can goals ``a`` and ``b`` be elaborated together (no conflicting tactic choice)?"""
        return _compatible(self.contexts[a], self.contexts[b])


@dataclass(frozen=True)
class Group:
    index: int
    start: int  # class index
    end: int
    goals: tuple[str, ...]  # active between the two time points, in declaration order


class _UnionFind:
    def __init__(self):
        self.parent: dict = {}

    def find(self, x):
        parent = self.parent
        parent.setdefault(x, x)
        root = x
        while parent[root] != root:
            root = parent[root]
        while parent[x] != root:
            parent[x], x = root, parent[x]
        return root

    def union(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[rb] = ra


def _start(goal: str) -> ir.TimePoint:
    return ir.TimePoint("start", goal)


def _end(goal: str) -> ir.TimePoint:
    return ir.TimePoint("end", goal)


@dataclass
class _Network:
    """Difference constraints before solving: equalities and bounded differences."""

    equal: list[tuple[ir.TimePoint, ir.TimePoint, object]] = field(default_factory=list)
    # (source, target, lo, hi, why): lo <= target - source <= hi (None: unbounded)
    bounds: list[tuple[ir.TimePoint, ir.TimePoint, Fraction | None, Fraction | None, object]] = field(
        default_factory=list)
    why_point: dict[ir.TimePoint, str] = field(default_factory=dict)


def build_schedule(network: ir.GoalNetwork) -> Schedule:
    """Elaborate out, solve the temporal network and form the groups (diagnostics collected)."""
    net = _Network()
    contexts: dict[str, tuple[Choice, ...]] = {}
    parents = network.parents()

    def elab_points(elab: ir.Elaboration, ctx, why) -> tuple[ir.TimePoint, ir.TimePoint]:
        match elab:
            case ir.Ref(goal=goal):
                visit(goal, ctx)
                return _start(goal), _end(goal)
            case ir.Seq(items=items):
                spans = [elab_points(i, ctx, why) for i in items]
                for (_, prev_end), (next_start, _) in zip(spans, spans[1:]):
                    net.equal.append((prev_end, next_start, why))
                return spans[0][0], spans[-1][1]
            case ir.Par(items=items):
                spans = [elab_points(i, ctx, why) for i in items]
                for s, e in spans[1:]:
                    net.equal.append((spans[0][0], s, why))
                    net.equal.append((spans[0][1], e, why))
                return spans[0]
        raise TypeError(f"not an elaboration: {elab!r}")

    def visit(name: str, ctx: tuple[Choice, ...]) -> None:
        goal = network.goals[name]
        contexts[name] = ctx
        s, e = _start(name), _end(name)
        lo, hi = goal.duration if goal.duration is not None else (Fraction(0), None)
        net.bounds.append((s, e, lo, hi, goal.span))
        for tactic in goal.tactics:
            sub_ctx = ctx + (Choice(name, tactic.index),) if len(goal.tactics) > 1 else ctx
            bs, be = elab_points(tactic.body, sub_ctx, tactic.span)
            net.equal.append((s, bs, tactic.span))
            net.equal.append((e, be, tactic.span))
        for child in goal.during:
            visit(child, ctx)
            net.equal.append((s, _start(child), network.goals[child].span))
            net.equal.append((e, _end(child), network.goals[child].span))
        for child in goal.before:
            visit(child, ctx)
            net.equal.append((_end(child), s, network.goals[child].span))
            net.equal.append((_start(child), _preceding_start(network, parents, name), network.goals[child].span))

    mission_start, mission_end = _start(MISSION), _end(MISSION)
    net.bounds.append((mission_start, mission_end, Fraction(0), None, None))
    for root in network.roots:
        visit(root, ())
        net.equal.append((mission_start, _start(root), None))
        net.equal.append((mission_end, _end(root), None))
    for goal in network.goals:
        if goal not in contexts:  # unreachable from a root: an elaboration cycle, reported already
            contexts[goal] = ()
    for timing in network.timings:
        net.bounds.append((timing.source, timing.target, timing.lo, timing.hi, timing.span))

    points = [mission_start, mission_end] + [p for g in contexts for p in (_start(g), _end(g))]
    schedule = _solve(network, net, points, contexts)
    if not any(d.severity == "error" for d in schedule.diagnostics):
        _form_groups(schedule)
    return schedule


def _preceding_start(network: ir.GoalNetwork, parents: dict[str, str], name: str) -> ir.TimePoint:
    """Start of the sibling before ``name`` (or before an ancestor) in a sequence; else its own start."""
    node = name
    while node in parents:
        parent = network.goals[parents[node]]
        for tactic in parent.tactics:
            found = _previous_in(tactic.body, node)
            if found is not None:
                return _start(found)
        node = parent.name
    return _start(name)


def _previous_in(elab: ir.Elaboration, target: str) -> str | None:
    """The first goal of the sequence item just before the item holding ``target``."""
    match elab:
        case ir.Ref():
            return None
        case ir.Seq(items=items):
            for i, item in enumerate(items):
                if target in ir.elaboration_goals(item):
                    inner = _previous_in(item, target)
                    if inner is not None:
                        return inner
                    if i > 0 and _starts_with(item, target):
                        return ir.elaboration_goals(items[i - 1])[0]
                    return None
            return None
        case ir.Par(items=items):
            for item in items:
                if target in ir.elaboration_goals(item):
                    return _previous_in(item, target)
            return None
    raise TypeError(f"not an elaboration: {elab!r}")


def _starts_with(elab: ir.Elaboration, target: str) -> bool:
    match elab:
        case ir.Ref(goal=goal):
            return goal == target
        case ir.Seq(items=items):
            return _starts_with(items[0], target)
        case ir.Par(items=items):
            return any(_starts_with(i, target) for i in items)
    return False


def _solve(network, net: _Network, points, contexts) -> Schedule:
    uf = _UnionFind()
    for p in points:
        uf.find(p)
    for a, b, _ in net.equal:
        uf.union(a, b)
    # Zero-lower-bound orderings that form cycles force equality too.
    prec = DiGraph()
    prec.add_nodes_from({uf.find(p) for p in points})
    for s, e, lo, hi, why in net.bounds:
        a, b = uf.find(s), uf.find(e)
        if lo is not None and lo >= 0 and a != b:
            prec.add_edge(a, b)
        if hi is not None and hi <= 0 and a != b:
            prec.add_edge(b, a)
    for scc in strongly_connected_components(prec):
        scc = list(scc)
        for other in scc[1:]:
            uf.union(scc[0], other)
    diagnostics: list[Diagnostic] = []
    point_key = _point_key(network)
    # Bounds between merged classes: the distance graph (edge u -> v, weight w: v - u <= w).
    dist = DiGraph()
    members: dict = {}
    for p in points:
        members.setdefault(uf.find(p), []).append(p)
    dist.add_nodes_from(members)
    numeric = False
    for s, e, lo, hi, why in net.bounds:
        a, b = uf.find(s), uf.find(e)
        if hi is not None:
            _tighten(dist, a, b, hi, why)
            numeric |= hi > 0 or a == b
        if lo is not None:
            _tighten(dist, b, a, -lo, why)
            numeric |= lo > 0
        if a == b and ((lo is not None and lo > 0) or (hi is not None and hi < 0)):
            diagnostics.append(_inconsistent(network, s, e, why, "forces a goal to take no time but bounds it away "
                                             "from zero" if s.goal == e.goal else "contradicts an equality"))
    if diagnostics:
        return Schedule(network, [], {}, contexts, diagnostics=diagnostics)
    potentials = None
    if numeric:
        dist.remove_edges_from([(u, v) for u, v in dist.edges() if u == v and dist[u][v]["weight"] >= 0])
        potentials = _potentials(dist)
        if potentials is None:
            diagnostics.append(_negative_cycle_diagnostic(network, dist, members))
            return Schedule(network, [], {}, contexts, diagnostics=diagnostics)
        # Entailed equalities lie on zero-weight cycles: the components strongly connected through
        # edges of zero reduced weight w(u, v) + p(u) - p(v) are rigid (every distance inside is
        # fixed, d(u, v) = p(v) - p(u)), so their nodes of equal potential are equal time points.
        zero = DiGraph()
        zero.add_nodes_from(dist)
        zero.add_edges_from((u, v) for u, v, d in dist.edges(data=True)
                            if d["weight"] + potentials[u] - potentials[v] == 0)
        rep: dict = {}
        for scc in strongly_connected_components(zero):
            by_potential: dict = {}
            for c in scc:
                by_potential.setdefault(potentials[c], []).append(c)
            for same in by_potential.values():
                first = min(same, key=lambda c: point_key(_representative(members[c])))
                for c in same:
                    rep[c] = first
        if any(rep[c] != c for c in rep):
            merged_members: dict = {}
            for c, pts in members.items():
                merged_members.setdefault(rep[c], []).extend(pts)
            members = merged_members
            contracted = DiGraph()
            contracted.add_nodes_from(members)
            for u, v, d in dist.edges(data=True):
                if rep[u] != rep[v]:
                    _tighten(contracted, rep[u], rep[v], d["weight"], d.get("why"))
            dist = contracted
            potentials = {rep[c]: p for c, p in potentials.items()}
    # Precedence: an edge u -> v of weight w <= 0 bounds v - u <= 0, so v comes no later than u.
    order_graph = DiGraph()
    order_graph.add_nodes_from(members)
    for u, v, data in dist.edges(data=True):
        if data["weight"] <= 0 and u != v:
            order_graph.add_edge(v, u)
    lengths_cache: dict = {}
    exclusive = _exclusion(members, contexts)

    def unordered(a, b) -> bool:
        """Is neither order of classes ``a`` and ``b`` entailed?  (Else the entailed edge is added.)"""
        if numeric and _entailed_before(dist, potentials, a, b, lengths_cache):
            order_graph.add_edge(a, b)
            return False
        if numeric and _entailed_before(dist, potentials, b, a, lengths_cache):
            order_graph.add_edge(b, a)
            raise _Reorder
        return True

    while True:
        order = topological_sort(order_graph)
        try:
            if not exclusive:
                open_pairs = [(a, b) for a, b in zip(order, order[1:]) if not order_graph.has_edge(a, b)]
            else:
                # Time points of alternative tactics of one goal never occur in one run: they need
                # no order between them (their classes then interleave in ``order``, and a
                # configuration crosses the other tactic's boundaries without event).  Every pair
                # that can occur together must be ordered, adjacent in ``order`` or not.
                open_pairs = [(a, b) for i, a in enumerate(order) for b in order[i + 1:]
                              if frozenset((a, b)) not in exclusive and not has_path(order_graph, a, b)]
            reported: set = set()
            for a, b in open_pairs:
                if a in reported or not unordered(a, b):
                    continue
                reported.add(a)
                diagnostics.append(_not_ordered(network, members, a, b))
        except _Reorder:
            diagnostics = [d for d in diagnostics if d.code != "GN202"]
            continue
        break
    if any(d.severity == "error" for d in diagnostics):
        return Schedule(network, [], {}, contexts, diagnostics=diagnostics)
    classes = [sorted(members[c], key=point_key) for c in order]
    rank = {p: i for i, cls in enumerate(classes) for p in cls}
    return Schedule(network, classes, rank, contexts, diagnostics=diagnostics)


class _Reorder(Exception):
    """An entailed order contradicts the topological order tried: sort again."""


def _not_ordered(network, members, a, b) -> Diagnostic:
    pa, pb = _representative(members[a]), _representative(members[b])
    return Diagnostic(
        "GN202",
        f"time points {pa} and {pb} are not uniquely ordered: the temporal constraints allow either "
        "to come first",
        _span_of(network, pa),
        label=f"{pa} is here",
        notes=(Note(f"{pb} is here", _span_of(network, pb)),),
        help="goals must have a unique ordering (the paper's Section IV): put the goals in sequence "
             "('then'), in parallel ('with'), or add a 'timing' constraint",
    )


def _exclusion(members, contexts) -> set[frozenset]:
    """Pairs of classes no run has together: every point of one is only in tactics that exclude
    every point of the other (alternative tactics of one goal)."""
    ctx = {c: {contexts.get(p.goal, ()) for p in pts} for c, pts in members.items()}
    alternatives = [c for c, cs in ctx.items() if () not in cs]
    out: set[frozenset] = set()
    for i, a in enumerate(alternatives):
        for b in alternatives[i + 1:]:
            if not any(_compatible(x, y) for x in ctx[a] for y in ctx[b]):
                out.add(frozenset((a, b)))
    return out


def _compatible(a: tuple[Choice, ...], b: tuple[Choice, ...]) -> bool:
    chosen = {c.goal: c.tactic for c in a}
    return all(chosen.get(c.goal, c.tactic) == c.tactic for c in b)


def _tighten(graph, u, v, w, why=None) -> None:
    if graph.has_edge(u, v):
        if w < graph[u][v]["weight"]:
            graph[u][v]["weight"] = w
            graph[u][v]["why"] = why
    else:
        graph.add_edge(u, v, weight=w, why=why)


def _potentials(dist):
    """Shortest distances from a virtual source (a feasible schedule), or None on a negative cycle.

    The weights are scaled to integers (by the LCM of their denominators) for the Bellman-Ford
    run, which is exact and several times faster than Fraction arithmetic.
    """
    import math

    scale = 1
    for _, _, w in dist.edges(data="weight"):
        scale = math.lcm(scale, Fraction(w).denominator)
    lengths = bellman_ford_potentials(dist, [(u, v, int(w * scale)) for u, v, w in dist.edges(data="weight")])
    if lengths is None:
        return None
    return {n: Fraction(d, scale) for n, d in lengths.items()}


def _entailed_before(dist, potentials, a, b, cache) -> bool:
    """Is ``a <= b`` entailed?  Yes iff the tightest bound on ``a - b`` (a path b -> a) is <= 0.

    Dijkstra on the reduced weights (non-negative thanks to the potentials), cached per source.
    """
    if b not in cache:
        def reduced(u, v, d):
            return d["weight"] + potentials[u] - potentials[v]

        cache[b] = dijkstra_lengths(dist, b, reduced)
    d = cache[b].get(a)
    return d is not None and d - potentials[b] + potentials[a] <= 0


def _negative_cycle_diagnostic(network, dist, members) -> Diagnostic:
    import networkx as nx

    aug = dist.to_networkx().copy()  # (the copy networkx made of its own graph, as before)
    aug.add_node(_SOURCE)
    aug.add_edges_from((_SOURCE, n, {"weight": 0}) for n in dist.nodes)
    cycle = [n for n in nx.find_negative_cycle(aug, _SOURCE, weight="weight") if n != _SOURCE]
    if len(cycle) > 1 and cycle[0] == cycle[-1]:
        cycle = cycle[:-1]
    points = list(dict.fromkeys(_representative(members[c]) for c in cycle))
    spans = [dist[u][v].get("why") for u, v in zip(cycle, cycle[1:] + cycle[:1]) if dist.has_edge(u, v)]
    spans = sorted({s for s in spans if s is not None}, key=lambda s: (s.file, s.line, s.col))
    primary = spans[-1] if spans else (_span_of(network, points[0]) if points else None)
    return Diagnostic(
        "GN201",
        "the temporal constraints are inconsistent: no schedule satisfies them all (they bound "
        + ", ".join(str(p) for p in points) + " in a contradictory cycle)",
        primary,
        notes=tuple(Note("this bound is part of the contradiction", s) for s in spans[:-1]),
    )


_SOURCE = "<source>"


def _inconsistent(network, s, e, why, what) -> Diagnostic:
    return Diagnostic("GN201", f"the temporal constraints are inconsistent: {s} .. {e} {what}", why)


def _representative(points: list[ir.TimePoint]) -> ir.TimePoint:
    named = [p for p in points if p.goal != MISSION]
    return sorted(named or points, key=lambda p: (p.goal.count("."), p.goal, p.kind))[0]


def _span_of(network: ir.GoalNetwork, point: ir.TimePoint):
    goal = network.goals.get(point.goal)
    return goal.span if goal is not None else None


def _point_key(network: ir.GoalNetwork):
    index = {name: i for i, name in enumerate(network.goals)}

    def key(p: ir.TimePoint):
        return (p.goal != MISSION, index.get(p.goal, -1), p.kind != "end")

    return key


def _form_groups(schedule: Schedule) -> None:
    """Goals active between consecutive time points, by a sweep over start ranks."""
    network = schedule.network
    starts: dict[int, list[str]] = {}
    for name in network.goals:
        s, e = schedule.start(name), schedule.end(name)
        if s == e:
            schedule.instants.setdefault(s, []).append(name)
            goal = network.goals[name]
            if not goal.is_implicit and goal.kind == "achieve" and isinstance(goal.constraint, ir.AtPoint):
                schedule.diagnostics.append(Diagnostic(
                    "GN203", f"goal {name} is forced to take no time: the temporal constraints make its start "
                    f"and its end one time point, but it must drive '{goal.var}' to its target",
                    goal.span, help="an achieve goal needs an interval; check the 'timing' constraints on "
                    f"start({name}) and end({name})"))
        else:
            starts.setdefault(s, []).append(name)
    active: dict[str, int] = {}
    order = {name: i for i, name in enumerate(network.goals)}
    for i in range(len(schedule.classes) - 1):
        for name in starts.get(i, ()):
            active[name] = schedule.end(name)
        for name in [n for n, end in active.items() if end <= i]:
            del active[name]
        goals = tuple(sorted(active, key=order.__getitem__))
        schedule.groups.append(Group(len(schedule.groups) + 1, i, i + 1, goals))
