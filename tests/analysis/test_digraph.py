"""``analysis/digraph.py`` against networkx, on graphs built by random sequences of calls.

The same calls build a :class:`~gnc.analysis.digraph.DiGraph` and a ``networkx.DiGraph``; then
every routine's answer is networkx's: cycles (and ``find_cycle``'s very cycle), the strongly
connected components, reachability, the topological order itself, Bellman-Ford lengths and
negative cycles, Dijkstra lengths, and :meth:`DiGraph.to_networkx` is a replica (node,
successor, predecessor orders and attributes).
"""

from __future__ import annotations

from fractions import Fraction

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.analysis.digraph import (
    DiGraph,
    bellman_ford_potentials,
    dijkstra_lengths,
    find_cycle,
    has_cycle,
    has_path,
    strongly_connected_components,
    topological_sort,
)

NODES = st.sampled_from(["a", "b", "c", "d", "e", "f", 1, 2, (3, "x")])
WEIGHTS = st.one_of(st.integers(-4, 6), st.fractions(min_value=-3, max_value=5, max_denominator=4))
CALLS = st.lists(st.one_of(
    st.tuples(st.just("edge"), NODES, NODES, WEIGHTS),
    st.tuples(st.just("edge"), NODES, NODES, WEIGHTS),
    st.tuples(st.just("node"), NODES),
    st.tuples(st.just("remove"), NODES, NODES),
), max_size=30)


def build(calls):
    mine, theirs = DiGraph(), nx.DiGraph()
    for call in calls:
        if call[0] == "edge":
            _, u, v, w = call
            for g in (mine, theirs):
                g.add_edge(u, v, weight=w, why=str(w))
        elif call[0] == "node":
            for g in (mine, theirs):
                g.add_node(call[1])
        else:
            _, u, v = call
            mine.remove_edges_from([(u, v)])
            if theirs.has_edge(u, v):
                theirs.remove_edges_from([(u, v)])
    return mine, theirs


def shape(g):
    return (list(g.nodes), [(n, list(g.succ[n].items())) for n in g.nodes],
            [(n, list(g.pred[n].items())) for n in g.nodes])


@settings(max_examples=150, deadline=None)
@given(CALLS)
def test_the_graph_and_its_replica_are_networkx_s(calls):
    mine, theirs = build(calls)
    assert mine.nodes == list(theirs.nodes)
    assert list(mine.edges(data=True)) == list(theirs.edges(data=True))
    assert list(mine.edges(data="weight")) == list(theirs.edges(data="weight"))
    assert all(mine.has_edge(u, v) == theirs.has_edge(u, v) for u in mine for v in mine)
    assert shape(mine.to_networkx()) == shape(theirs)
    assert shape(mine.to_networkx().copy()) == shape(theirs.copy())


@settings(max_examples=150, deadline=None)
@given(CALLS)
def test_cycles_components_and_orders_are_networkx_s(calls):
    mine, theirs = build(calls)
    acyclic = nx.is_directed_acyclic_graph(theirs)
    assert has_cycle(mine) == (not acyclic)
    if acyclic:
        assert find_cycle(mine) is None
        assert topological_sort(mine) == list(nx.topological_sort(theirs))
    else:
        assert find_cycle(mine) == nx.find_cycle(theirs)
        with pytest.raises(ValueError):
            topological_sort(mine)
    assert all(has_path(mine, u, v) == nx.has_path(theirs, u, v) for u in mine for v in mine)
    assert ({frozenset(c) for c in strongly_connected_components(mine)}
            == {frozenset(c) for c in nx.strongly_connected_components(theirs)})


@settings(max_examples=150, deadline=None)
@given(CALLS)
def test_shortest_paths_are_networkx_s(calls):
    mine, theirs = build(calls)
    lengths = bellman_ford_potentials(mine, list(mine.edges(data="weight")))
    aug = theirs.copy()
    aug.add_node("source")
    aug.add_weighted_edges_from(("source", n, 0) for n in theirs.nodes)
    try:
        expected = nx.single_source_bellman_ford_path_length(aug, "source", weight="weight")
    except nx.NetworkXUnbounded:
        assert lengths is None
    else:
        expected.pop("source")
        assert lengths == expected
    for source in list(mine)[:3]:
        def weight(u, v, d):
            return abs(d["weight"]) + Fraction(1, 3) * (u == v)

        assert dijkstra_lengths(mine, source, weight) == nx.single_source_dijkstra_path_length(
            theirs, source, weight=weight)


def test_networkx_is_imported_only_to_name_a_cycle():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    code = ("import sys\nfrom gnc.diagnostics import GncError\nfrom gnc.pipeline import analyse_file\n"
            "try:\n    analyse_file(sys.argv[1])\nexcept GncError:\n    pass\nprint('networkx' in sys.modules)\n")
    seen = []
    for example in ("examples/two_sites.gn", "examples/invalid/non_unique_ordering.gn",
                    "examples/invalid/dependent_cycle.gn", "examples/invalid/inconsistent_timing.gn"):
        run = subprocess.run([sys.executable, "-c", code, str(root / example)], capture_output=True, text=True,
                             env={"PYTHONPATH": str(root / "src"), "PATH": "/usr/bin:/bin"})
        seen.append(run.stdout.strip().splitlines()[-1] if run.stdout.strip() else run.stderr[-300:])
    assert seen == ["False", "False", "True", "True"], seen  # networkx names the cycles
