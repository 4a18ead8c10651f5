"""The one exploration in its two parametrisations: the verifier's distinct successors with
parent pointers, and the analyser's weighted moves — the latter against a brute-force count of
every module-level move of a representative configuration of each state."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from ggc.model.chain import Chain, ChainTooLarge, build_chain
from ggc.model.explore import StateLimit, explore, explore_weighted, successors
from ggc.model.types import FREE, ComponentTypes
from ggc.model.weighted import WeightedTransitions
from ggc.rules.ir import RuleKind, RuleSet
from tests.analyze.helpers import random_tree_rules, trimer
from tests.sim.helpers import grammar, hand_ruleset

State = tuple[int, ...]


def _joining() -> RuleSet:
    # Two dimers dock into a 4-chain (a construct between two structures); equal labels on a side.
    return hand_ruleset([("a", "b"), ("b", "c"), ("c", "d")], [
        ("construct", ("A", "A"), ("x", "y"), 2.0, None),
        ("destroy", ("x", "y"), ("A", "A"), 1.0, 1),
        ("construct", ("y", "y"), ("z", "z"), 3.0, None),
    ])


CASES = [(trimer(2.0), 4), (grammar("snake5"), 6), (random_tree_rules(5, 2), 6), (_joining(), 6),
         (grammar("snake5").without_reversals(), 5)]


# -- the verifier's view --------------------------------------------------------------------

@pytest.mark.parametrize(("rs", "n"), CASES)
def test_rows_hold_each_successor_once_and_parents_give_shortest_traces(rs: RuleSet, n: int) -> None:
    types = ComponentTypes(rs)
    ex = explore(types, n)
    depth = [ex.depth(i) for i in range(len(ex.states))]
    for i, s in enumerate(ex.states):
        row = list(ex.succ[ex.offsets[i]:ex.offsets[i + 1]])
        assert len(set(row)) == len(row) and i not in row
        assert set(row) == {ex.states.index(new) for new, _r, _w in successors(types, s) if new != s}
        assert all(depth[j] <= depth[i] + 1 for j in row)  # breadth-first: parents are nearest
    for j in range(1, len(ex.states)):
        p = ex.parent[j]
        assert (ex.states[j], ex.parent_rule[j]) in {(new, r) for new, r, _w in successors(types, ex.states[p])}
        assert depth[j] == depth[p] + 1 and depth[j - 1] <= depth[j]
    assert list(ex.goal) == [int(any(types.complete[t] for t in s[1:])) for s in ex.states]


def test_the_state_limit_truncates_the_verifier_and_stops_the_analyser() -> None:
    rs = random_tree_rules(8, 1)
    ex = explore(ComponentTypes(rs), 9, max_states=40)
    assert ex.truncated and len(ex.states) == 40 and ex.expanded < 40
    assert len(ex.goal) == 40 and len(ex.offsets) == 41
    with pytest.raises(StateLimit):
        explore_weighted(WeightedTransitions(ComponentTypes(rs), "thesis", 9), max_states=40)
    with pytest.raises(ChainTooLarge):
        build_chain(rs, 9, "ctmc", max_states=40)


# -- the analyser's view, against every module-level move -----------------------------------

def _configuration(types: ComponentTypes, s: State) -> tuple[list[int], list[set[int]]]:
    """Module labels and adjacency of one configuration in state ``s``."""
    labels: list[int] = [FREE] * s[0]
    adj: list[set[int]] = [set() for _ in range(s[0])]
    for t in s[1:]:
        off = len(labels)
        labels.extend(types.labels[t])
        adj.extend({off + w for w in nbrs} for nbrs in types.adj[t])
    return labels, adj


def _state_of(types: ComponentTypes, labels: list[int], adj: list[set[int]]) -> State:
    seen = [False] * len(labels)
    free = 0
    parts = []
    for root in range(len(labels)):
        if seen[root]:
            continue
        order = [root]
        seen[root] = True
        for v in order:
            for w in sorted(adj[v]):
                if not seen[w]:
                    seen[w] = True
                    order.append(w)
        pos = {v: i for i, v in enumerate(order)}
        t = types.intern(tuple(labels[v] for v in order), tuple(tuple(pos[w] for w in sorted(adj[v])) for v in order))
        if t == FREE:
            free += 1
        else:
            parts.append(t)
    return (free,) + tuple(sorted(parts))


def _component(adj: list[set[int]], v: int) -> set[int]:
    out, todo = {v}, [v]
    while todo:
        for w in adj[todo.pop()]:
            if w not in out:
                out.add(w)
                todo.append(w)
    return out


def _applied(labels: list[int], adj: list[set[int]], x: int, y: int, nx: int, ny: int,
             kind: RuleKind) -> tuple[list[int], list[set[int]]]:
    labels = list(labels)
    adj = [set(a) for a in adj]
    labels[x], labels[y] = nx, ny
    if kind is RuleKind.CONSTRUCT:
        adj[x].add(y)
        adj[y].add(x)
    elif kind is RuleKind.DESTROY:
        adj[x].discard(y)
        adj[y].discard(x)
    return labels, adj


def _brute_force(types: ComponentTypes, s: State, semantics: str, w: list[float]) -> dict[State, float]:
    """Probability per attempt (thesis) or rate (ctmc) of every move of a configuration of s,
    by the successor state, found by trying every module, rule, side and partner."""
    t = types.tables
    labels, adj = _configuration(types, s)
    n = len(labels)
    out: dict[State, float] = defaultdict(float)
    if semantics == "thesis":
        for m in range(n):
            rows = t.sides[labels[m]]
            total = sum(w[r.rule] for r in rows)
            comp = _component(adj, m)
            for row in rows:
                pick = w[row.rule] / total / n
                if row.kind is RuleKind.CONSTRUCT:
                    partners = [(o, 1.0 / (n - 1)) for o in range(n) if o not in comp]
                else:
                    partners = [(o, 1.0 / len(adj[m])) for o in adj[m]]
                for o, p in partners:
                    if labels[o] == row.partner:
                        new = _applied(labels, adj, m, o, row.new_own, row.new_partner, row.kind)
                        out[_state_of(types, *new)] += pick * p
        return out
    for ri, ((a, b), (na, nb)) in enumerate(zip(t.lhs, t.rhs)):
        rate = w[ri] / (2.0 if a == b else 1.0)
        for x in range(n):
            comp = _component(adj, x)
            for y in range(n):
                if x == y or (labels[x], labels[y]) != (a, b):
                    continue
                if (t.kinds[ri] is RuleKind.CONSTRUCT) == (y in comp) or \
                        (t.kinds[ri] is not RuleKind.CONSTRUCT and y not in adj[x]):
                    continue
                new = _applied(labels, adj, x, y, na, nb, t.kinds[ri])
                out[_state_of(types, *new)] += rate
    return out


def _chain_moves(chain: Chain, w: np.ndarray) -> dict[int, dict[State, float]]:
    cw = chain.contribution_weights(w)
    out: dict[int, dict[State, float]] = defaultdict(lambda: defaultdict(float))
    for src, dst, c in zip(chain.src.tolist(), chain.dst.tolist(), cw.tolist()):
        out[src][chain.states[dst]] += c
    return out


@pytest.mark.parametrize("semantics", ["thesis", "ctmc"])
@pytest.mark.parametrize(("rs", "n"), CASES)
def test_weighted_moves_count_every_module_level_move(rs: RuleSet, n: int, semantics: str) -> None:
    chain = build_chain(rs, n, semantics)
    w = chain.weights(3.0)
    moves = _chain_moves(chain, w)
    for i, s in enumerate(chain.states):
        if chain.goal[i]:
            assert i not in moves  # the first completion absorbs
            continue
        want = _brute_force(chain.types, s, semantics, w.tolist())
        got = moves.get(i, {})
        assert set(got) == set(want), s
        for dst, value in want.items():
            assert got[dst] == pytest.approx(value, rel=1e-12), (s, dst)


def test_weighted_exploration_reaches_the_verifiers_states_up_to_goals() -> None:
    for rs, n in CASES:
        types = ComponentTypes(rs)
        ex = explore(types, n)
        chain = build_chain(rs, n, "thesis")
        # The verifier expands goal states, the chain absorbs there: its states are those
        # reachable without passing through a goal.
        reach = {0}
        todo = [0]
        while todo:
            i = todo.pop()
            if ex.goal[i]:
                continue
            for j in ex.succ[ex.offsets[i]:ex.offsets[i + 1]]:
                if j not in reach:
                    reach.add(j)
                    todo.append(j)
        assert set(chain.states) == {ex.states[i] for i in reach}
