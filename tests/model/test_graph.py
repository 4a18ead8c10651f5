"""Reachability and bottom SCCs on compressed sparse rows, against networkx."""

from __future__ import annotations

import random
from array import array

import networkx as nx
import numpy as np
import pytest

from ggc.model.graph import bottom_sccs, can_reach, state_graph


def _random_rows(n: int, seed: int) -> tuple[array[int], array[int], nx.DiGraph]:
    rng = random.Random(seed)
    offsets = array("q", [0])
    succ = array("i")
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    for u in range(n):
        for v in sorted(rng.sample(range(n), rng.randint(0, 3))):
            succ.append(v)
            g.add_edge(u, v)
        offsets.append(len(succ))
    return offsets, succ, g


@pytest.mark.parametrize("seed", range(25))
def test_can_reach_and_bottom_sccs_agree_with_networkx(seed: int) -> None:
    n = random.Random(seed).randint(1, 40)
    offsets, succ, g = _random_rows(n, seed)
    graph = state_graph(offsets, succ)
    targets = sorted(random.Random(seed + 1).sample(range(n), min(n, 2)))
    got = can_reach(graph, targets)
    want = set(targets).union(*(nx.ancestors(g, t) for t in targets))
    assert set(np.flatnonzero(got).tolist()) == want
    # The states that cannot reach a target are closed under successors.
    within = ~got
    sub = g.subgraph(np.flatnonzero(within).tolist())
    cond = nx.condensation(sub)
    bottoms = sorted(sorted(cond.nodes[c]["members"]) for c in cond if cond.out_degree(c) == 0)
    assert bottom_sccs(graph, within) == bottoms


def test_no_targets_reach_nothing_and_a_cycle_is_one_bottom_component() -> None:
    offsets, succ = array("q", [0, 1, 2, 3]), array("i", [1, 2, 1])  # 0 -> 1 <-> 2
    graph = state_graph(offsets, succ)
    assert not can_reach(graph, []).any()
    assert can_reach(graph, [0]).tolist() == [True, False, False]
    assert bottom_sccs(graph, np.ones(3, dtype=bool)) == [[1, 2]]
