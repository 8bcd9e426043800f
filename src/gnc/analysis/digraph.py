"""A small directed graph and the few algorithms the static analysis needs, without networkx.

Importing networkx costs about 0.15-0.25 s, more than the whole analysis of a mission, so the
passes that run on every ``.gn`` check (:mod:`gnc.analysis.resolve`, :mod:`gnc.analysis.schedule`)
use :class:`DiGraph` and the routines below: answers that do not depend on how they are found
(whether a graph has a cycle, its strongly connected components as a partition, reachability,
shortest-path lengths by Bellman-Ford with negative-cycle detection and by Dijkstra), and the
topological order networkx gives, by networkx's own algorithm on the same node and edge orders.

Where a diagnostic names a witness that another algorithm could choose differently -- the cycle
of GN127/GN146, the negative cycle of an inconsistent schedule -- the pass asks networkx, on
:meth:`DiGraph.to_networkx`, an exact replica (nodes, successors and predecessors in networkx's
insertion order), so those messages are networkx's as before; only invalid programs import it.
"""

from __future__ import annotations

import heapq
from typing import Any, Callable, Hashable, Iterable, Iterator


class DiGraph:
    """The subset of ``networkx.DiGraph`` the analysis uses, with networkx's iteration orders:
    nodes in insertion order (``add_edge`` adds a missing source, then a missing target), each
    node's successors and predecessors in the order their edges were added."""

    __slots__ = ("_succ", "_pred", "_log")

    def __init__(self) -> None:
        self._succ: dict[Hashable, dict[Hashable, dict]] = {}
        self._pred: dict[Hashable, dict[Hashable, dict]] = {}
        self._log: dict[tuple[Hashable, Hashable], None] = {}  # every edge, in insertion order

    # -- building -----------------------------------------------------------------------------
    def add_node(self, n: Hashable) -> None:
        if n not in self._succ:
            self._succ[n] = {}
            self._pred[n] = {}

    def add_nodes_from(self, nodes: Iterable[Hashable]) -> None:
        for n in nodes:
            self.add_node(n)

    def add_edge(self, u: Hashable, v: Hashable, **attr: Any) -> None:
        self.add_node(u)
        self.add_node(v)
        data = self._succ[u].get(v)
        if data is None:
            data = {}
            self._succ[u][v] = data
            self._pred[v][u] = data
            self._log[(u, v)] = None
        data.update(attr)

    def add_edges_from(self, edges: Iterable[tuple]) -> None:
        for e in edges:
            if len(e) == 3:
                self.add_edge(e[0], e[1], **e[2])
            else:
                self.add_edge(e[0], e[1])

    def remove_edges_from(self, edges: Iterable[tuple[Hashable, Hashable]]) -> None:
        for u, v in edges:
            if v in self._succ.get(u, ()):
                del self._succ[u][v]
                del self._pred[v][u]
                del self._log[(u, v)]

    # -- reading ------------------------------------------------------------------------------
    def __iter__(self) -> Iterator[Hashable]:
        return iter(self._succ)

    def __contains__(self, n: Hashable) -> bool:
        return n in self._succ

    def __len__(self) -> int:
        return len(self._succ)

    def __getitem__(self, u: Hashable) -> dict[Hashable, dict]:
        return self._succ[u]

    @property
    def nodes(self) -> list[Hashable]:
        return list(self._succ)

    def has_edge(self, u: Hashable, v: Hashable) -> bool:
        return v in self._succ.get(u, ())

    def edges(self, data: bool | str = False) -> Iterator[tuple]:
        """``(u, v)``, ``(u, v, attributes)`` (``data=True``) or ``(u, v, attributes[data])``, in
        networkx's order: by source node, then by the source's successors."""
        for u, nbrs in self._succ.items():
            for v, d in nbrs.items():
                if data is False:
                    yield u, v
                elif data is True:
                    yield u, v, d
                else:
                    yield u, v, d.get(data)

    def to_networkx(self):
        """The same graph as a ``networkx.DiGraph``: nodes, successor and predecessor orders and
        attributes as if it had been built by networkx with the same calls."""
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(self._succ)
        for u, v in self._log:
            g.add_edge(u, v, **self._succ[u][v])
        return g


# ---- algorithms ------------------------------------------------------------------------------


def has_cycle(graph: DiGraph) -> bool:
    """Whether ``graph`` has a directed cycle (a self-loop counts)."""
    indegree = {n: len(p) for n, p in graph._pred.items()}
    ready = [n for n, d in indegree.items() if d == 0]
    seen = 0
    while ready:
        n = ready.pop()
        seen += 1
        for m in graph._succ[n]:
            indegree[m] -= 1
            if indegree[m] == 0:
                ready.append(m)
    return seen < len(indegree)


def find_cycle(graph: DiGraph) -> list[tuple[Hashable, Hashable]] | None:
    """``networkx.find_cycle``'s cycle (its edges), or ``None`` when there is none; networkx is
    imported only when there is one."""
    if not has_cycle(graph):
        return None
    import networkx as nx

    return nx.find_cycle(graph.to_networkx())


def strongly_connected_components(graph: DiGraph) -> list[set[Hashable]]:
    """The strongly connected components (Tarjan's algorithm, iterative)."""
    succ = graph._succ
    index: dict[Hashable, int] = {}
    low: dict[Hashable, int] = {}
    on_stack: set[Hashable] = set()
    stack: list[Hashable] = []
    out: list[set[Hashable]] = []
    counter = 0
    for root in succ:
        if root in index:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        work = [(root, iter(succ[root]))]
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(succ[child])))
                    break
                if child in on_stack and index[child] < low[node]:
                    low[node] = index[child]
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    if low[node] < low[parent]:
                        low[parent] = low[node]
                if low[node] == index[node]:
                    component = set()
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.add(m)
                        if m == node:
                            break
                    out.append(component)
    return out


def topological_sort(graph: DiGraph) -> list[Hashable]:
    """The topological order ``networkx.topological_sort`` gives (Kahn's algorithm by generations,
    in node and successor order: the same list), ``ValueError`` on a cycle.  Where alternative
    tactics leave classes of time points unordered, the schedule keeps this order, so it must be
    networkx's exactly."""
    pred, succ = graph._pred, graph._succ
    indegree = {v: len(p) for v, p in pred.items() if p}
    generation = [v for v, p in pred.items() if not p]
    order: list[Hashable] = []
    while generation:
        order.extend(generation)
        following = []
        for node in generation:
            for child in succ[node]:
                indegree[child] -= 1
                if indegree[child] == 0:
                    following.append(child)
                    del indegree[child]
        generation = following
    if indegree:
        raise ValueError("the graph has a cycle")
    return order


def has_path(graph: DiGraph, source: Hashable, target: Hashable) -> bool:
    """Whether ``target`` is reachable from ``source`` (a node reaches itself)."""
    if source == target:
        return source in graph._succ
    seen = {source}
    stack = [source]
    succ = graph._succ
    while stack:
        for child in succ[stack.pop()]:
            if child == target:
                return True
            if child not in seen:
                seen.add(child)
                stack.append(child)
    return False


def bellman_ford_potentials(nodes: Iterable[Hashable], edges: list[tuple[Hashable, Hashable, Any]]
                            ) -> dict[Hashable, Any] | None:
    """Shortest-path lengths from a virtual source joined to every node by a 0-weight edge, over
    the weighted ``edges`` ``(u, v, w)``, or ``None`` when they form a negative cycle."""
    dist: dict[Hashable, Any] = {n: 0 for n in nodes}
    for _ in range(len(dist) + 1):
        changed = False
        for u, v, w in edges:
            if dist[u] + w < dist[v]:
                dist[v] = dist[u] + w
                changed = True
        if not changed:
            return dist
    return None  # still shrinking after |V| + 1 rounds: a negative cycle


def dijkstra_lengths(graph: DiGraph, source: Hashable,
                     weight: Callable[[Hashable, Hashable, dict], Any]) -> dict[Hashable, Any]:
    """Shortest-path lengths from ``source`` to every node it reaches, for non-negative weights
    given by ``weight(u, v, attributes)``."""
    dist: dict[Hashable, Any] = {}
    best: dict[Hashable, Any] = {source: 0}
    heap: list = [(0, 0, source)]
    tie = 1
    succ = graph._succ
    while heap:
        d, _, u = heapq.heappop(heap)
        if u in dist:
            continue
        dist[u] = d
        for v, data in succ[u].items():
            if v in dist:
                continue
            nd = d + weight(u, v, data)
            if v not in best or nd < best[v]:
                best[v] = nd
                heapq.heappush(heap, (nd, tie, v))
                tie += 1
    return dist
