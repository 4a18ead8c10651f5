"""Canonical forms of labelled trees and the subtree oracle, against networkx."""

from __future__ import annotations

import random

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st
from networkx.algorithms import isomorphism

from ggc.model.canon import Canon, SubtreeOracle, centres


@st.composite
def labelled_trees(draw: st.DrawFn, max_n: int = 9, labels: int = 3) -> tuple[tuple[int, ...], list[tuple[int, int]]]:
    n = draw(st.integers(1, max_n))
    edges = [(draw(st.integers(0, v - 1)), v) for v in range(1, n)]
    labs = tuple(draw(st.integers(0, labels - 1)) for _ in range(n))
    return labs, edges


def adjacency(n: int, edges: list[tuple[int, int]]) -> tuple[tuple[int, ...], ...]:
    adj: list[list[int]] = [[] for _ in range(n)]
    for u, v in edges:
        adj[u].append(v)
        adj[v].append(u)
    return tuple(tuple(a) for a in adj)


def to_nx(labels: tuple[int, ...], edges: list[tuple[int, int]]) -> nx.Graph:
    g = nx.Graph()
    for i, lab in enumerate(labels):
        g.add_node(i, label=lab)
    g.add_edges_from(edges)
    return g


def permuted(labels: tuple[int, ...], edges: list[tuple[int, int]], seed: int) -> tuple[tuple[int, ...], list[tuple[int, int]]]:
    n = len(labels)
    perm = list(range(n))
    random.Random(seed).shuffle(perm)
    new_labels = [0] * n
    for i, p in enumerate(perm):
        new_labels[p] = labels[i]
    new_edges = [(perm[u], perm[v]) if seed % 2 else (perm[v], perm[u]) for u, v in edges]
    random.Random(seed + 1).shuffle(new_edges)
    return tuple(new_labels), new_edges


@settings(max_examples=300, deadline=None)
@given(labelled_trees(), st.integers(0, 10_000))
def test_permuted_copies_have_the_same_key(tree: tuple[tuple[int, ...], list[tuple[int, int]]], seed: int) -> None:
    labels, edges = tree
    canon = Canon()
    pl, pe = permuted(labels, edges, seed)
    assert canon.key(labels, adjacency(len(labels), edges)) == canon.key(pl, adjacency(len(pl), pe))
    assert canon.shape(adjacency(len(labels), edges)) == canon.shape(adjacency(len(pl), pe))


@settings(max_examples=400, deadline=None)
@given(labelled_trees(max_n=7, labels=2), labelled_trees(max_n=7, labels=2))
def test_keys_agree_with_networkx_isomorphism(a: tuple[tuple[int, ...], list[tuple[int, int]]],
                                              b: tuple[tuple[int, ...], list[tuple[int, int]]]) -> None:
    canon = Canon()
    ka = canon.key(a[0], adjacency(len(a[0]), a[1]))
    kb = canon.key(b[0], adjacency(len(b[0]), b[1]))
    iso = nx.is_isomorphic(to_nx(*a), to_nx(*b), node_match=lambda x, y: x["label"] == y["label"])
    assert (ka == kb) == iso
    sa = canon.shape(adjacency(len(a[0]), a[1]))
    sb = canon.shape(adjacency(len(b[0]), b[1]))
    assert (sa == sb) == nx.is_isomorphic(to_nx(*a), to_nx(*b))


@settings(max_examples=300, deadline=None)
@given(labelled_trees(max_n=7, labels=1), labelled_trees(max_n=9, labels=1))
def test_subtree_oracle_agrees_with_networkx_monomorphism(t: tuple[tuple[int, ...], list[tuple[int, int]]],
                                                         g: tuple[tuple[int, ...], list[tuple[int, int]]]) -> None:
    canon = Canon()
    oracle = SubtreeOracle(canon, adjacency(len(g[0]), g[1]))
    got = oracle.embeds(adjacency(len(t[0]), t[1]))
    want = isomorphism.GraphMatcher(to_nx(*g), to_nx(*t)).subgraph_is_monomorphic()
    assert got == want


def test_centres_of_paths_and_stars() -> None:
    assert centres(adjacency(5, [(0, 1), (1, 2), (2, 3), (3, 4)])) == [2]
    assert centres(adjacency(4, [(0, 1), (1, 2), (2, 3)])) == [1, 2]
    assert centres(adjacency(5, [(0, 1), (0, 2), (0, 3), (0, 4)])) == [0]
    assert centres(adjacency(1, [])) == [0]


def test_a_deep_path_needs_no_recursion() -> None:
    n = 5000
    canon = Canon()
    edges = [(i, i + 1) for i in range(n - 1)]
    k1 = canon.key(tuple([0] * n), adjacency(n, edges))
    k2 = canon.key(tuple([0] * n), adjacency(n, [(n - 1 - u, n - 1 - v) for u, v in edges]))
    assert k1 == k2


def test_the_subtree_oracle_handles_deep_trees_without_recursion() -> None:
    canon = Canon()
    n = 1300  # a component 1,200 deep from its centre would overflow a recursive search
    oracle = SubtreeOracle(canon, adjacency(n, [(i, i + 1) for i in range(n - 1)]))
    assert oracle.embeds(adjacency(1250, [(i, i + 1) for i in range(1249)]))
    # A spider with three legs is not a subtree of a path.
    legs = [(0, 1)] + [(i, i + 1) for i in range(1, 400)] + [(0, 401)] + [(i, i + 1) for i in range(401, 800)]
    legs += [(0, 801)]
    assert not oracle.embeds(adjacency(802, legs))
