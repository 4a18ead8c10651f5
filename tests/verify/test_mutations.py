"""Mutation tests: random single mutations of RSGP rule sets, every verdict checked against a
deliberately naive checker written here — a breadth-first search over labelled graphs with
module identities (no symmetry reduction, no types, no caches), ≤ 7 modules."""

from __future__ import annotations

import random
from collections import deque

import networkx as nx
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from networkx.algorithms import isomorphism
from verify_helpers import random_tree_edges, rsgp

from ggc.model.types import ComponentTypes
from ggc.rules.ir import Rule, RuleKind, RuleSet
from ggc.verify.properties import verify_run

Config = tuple[tuple[str, ...], frozenset[tuple[int, int]]]


def _components(n: int, edges: frozenset[tuple[int, int]]) -> list[int]:
    comp = list(range(n))

    def find(x: int) -> int:
        while comp[x] != x:
            x = comp[x]
        return x

    for u, v in edges:
        comp[find(u)] = find(v)
    return [find(x) for x in range(n)]


def naive(rs: RuleSet, n: int, limit: int = 150_000) -> dict[str, object] | None:
    """The verdicts by brute force (None: more than ``limit`` labelled configurations)."""
    target = nx.Graph(list(rs.target.edges))
    final = rs.final_rule.id if rs.final_rule is not None else None
    # Each rule in both orientations, found by its left-hand labels (a plain lookup table).
    oriented: dict[tuple[str, str], list[tuple[Rule, tuple[str, str]]]] = {}
    for r in rs.rules:
        for lhs, rhs in ((r.lhs, r.rhs), (r.lhs[::-1], r.rhs[::-1])):
            if (r, rhs) not in oriented.setdefault(lhs, []):
                oriented[lhs].append((r, rhs))
    init: Config = (tuple([rs.free_label] * n), frozenset())
    seen = {init: 0}
    order = [init]
    succ: list[list[tuple[int, int]]] = []
    changes_complete = False
    shape_cache: dict[frozenset[tuple[int, int]], tuple[bool, bool]] = {}

    def shape(nodes: list[int], edges: frozenset[tuple[int, int]]) -> tuple[bool, bool]:
        index = {x: i for i, x in enumerate(sorted(nodes))}
        key = frozenset((index[u], index[v]) for u, v in edges if u in index)
        got = shape_cache.get(key)
        if got is None:
            g = nx.Graph()
            g.add_nodes_from(range(len(nodes)))
            g.add_edges_from(key)
            safe = isomorphism.GraphMatcher(target, g).subgraph_is_monomorphic()
            complete = len(nodes) == target.number_of_nodes() and nx.is_isomorphic(g, target)
            got = shape_cache[key] = (safe, complete)
        return got

    safe_all = True
    enabled: set[int] = set()
    goal: list[bool] = []
    i = 0
    while i < len(order):
        labels, edges = order[i]
        comp = _components(n, edges)
        members: dict[int, list[int]] = {}
        for x in range(n):
            members.setdefault(comp[x], []).append(x)
        complete_nodes: set[int] = set()
        for nodes in members.values():
            safe, complete = shape(nodes, frozenset(e for e in edges if e[0] in nodes))
            safe_all &= safe
            if complete:
                complete_nodes.update(nodes)
        goal.append(bool(complete_nodes))
        out: list[tuple[int, int]] = []
        for u in range(n):
            for v in range(n):
                if u == v:
                    continue
                e = (min(u, v), max(u, v))
                connected = e in edges
                for r, rhs in oriented.get((labels[u], labels[v]), ()):
                    if r.lhs_connected != connected:
                        continue
                    if r.kind is RuleKind.CONSTRUCT and comp[u] == comp[v]:
                        continue
                    enabled.add(r.id)
                    new_labels = list(labels)
                    new_labels[u], new_labels[v] = rhs
                    new_edges = edges | {e} if r.rhs_connected else edges - {e}
                    cfg = (tuple(new_labels), frozenset(new_edges))
                    if cfg == order[i]:
                        continue
                    if u in complete_nodes or v in complete_nodes:
                        changes_complete = True
                    j = seen.get(cfg)
                    if j is None:
                        if len(order) >= limit:
                            return None
                        j = seen[cfg] = len(order)
                        order.append(cfg)
                    out.append((j, r.id))
        succ.append(out)
        i += 1
    total = len(order)
    pred: list[list[int]] = [[] for _ in range(total)]
    for a, outs in enumerate(succ):
        for b, _r in outs:
            pred[b].append(a)

    def back(sources: list[int]) -> list[bool]:
        mark = [False] * total
        q = deque(sources)
        for s in sources:
            mark[s] = True
        while q:
            x = q.popleft()
            for y in pred[x]:
                if not mark[y]:
                    mark[y] = True
                    q.append(y)
        return mark

    to_goal = back([k for k in range(total) if goal[k]])
    to_init = back([0])
    undone = True
    for a, outs in enumerate(succ):
        for b, rid in outs:
            back_edge = any(c == a for c, _q in succ[b])
            if (rid == final) == back_edge:
                undone = False
    return {
        "safety": safe_all,
        "completion": all(to_goal),
        "stability": not changes_complete,
        "reversibility": all(to_init[k] or goal[k] for k in range(total)),
        "semantic-irreversible": undone and final is not None,
        "dead-rules": sorted(r.id for r in rs.rules if r.id not in enabled),
    }


def explorer(rs: RuleSet, n: int) -> dict[str, object]:
    res = verify_run(ComponentTypes(rs), n)
    by = {f.name: f for f in res.findings}
    out: dict[str, object] = {name: by[name].verdict == "pass"
                              for name in ("safety", "completion", "stability", "reversibility")}
    out["semantic-irreversible"] = by["single-irreversible"].numbers["not_undone"] == 0 and rs.final_rule is not None
    out["dead-rules"] = by["lint"].numbers["dead_rules"]
    return out


def _with(rs: RuleSet, rules: list[Rule]) -> RuleSet:
    return RuleSet(rs.target, tuple(rules), rs.free_label, rs.frr, rs.modules, rs.start, rs.meta)


def _copy(r: Rule, **kw: object) -> Rule:
    d: dict[str, object] = {"id": r.id, "kind": r.kind, "lhs": r.lhs, "rhs": r.rhs, "weight": r.weight,
                            "reverse_of": r.reverse_of, "irreversible": r.irreversible}
    d.update(kw)
    return Rule(**d)  # type: ignore[arg-type]


def mutate(rs: RuleSet, how: str, rng: random.Random) -> RuleSet | None:
    rules = list(rs.rules)
    k = rng.randrange(len(rules))
    r = rules[k]
    labels = list(rs.labels) + ["fresh"]
    if how == "label":
        side = rng.choice(("lhs", "rhs"))
        pos = rng.randrange(2)
        pair = list(getattr(r, side))
        pair[pos] = rng.choice(labels)
        rules[k] = _copy(r, **{side: (pair[0], pair[1])})
    elif how == "drop-reversal":
        rev = [i for i, x in enumerate(rules) if x.reverse_of is not None]
        if not rev:
            return None
        del rules[rng.choice(rev)]
    elif how == "flip-connection":
        lc, rc = r.lhs_connected, r.rhs_connected
        options = [kind for kind in (RuleKind.of(not lc, rc), RuleKind.of(lc, not rc)) if kind is not None]
        rules[k] = _copy(r, kind=rng.choice(options))
    elif how == "duplicate":
        rhs = (rng.choice(labels), rng.choice(labels))
        rules.append(_copy(r, id=max(x.id for x in rules) + 1, rhs=rhs, irreversible=False,
                           reverse_of=None))
    elif how == "swap":
        side = rng.choice(("lhs", "rhs"))
        pair = getattr(r, side)
        if pair[0] == pair[1]:
            return None
        rules[k] = _copy(r, **{side: (pair[1], pair[0])})
    return _with(rs, rules)


MUTATIONS = ("label", "drop-reversal", "flip-connection", "duplicate", "swap")


def _check(n: int, seed: int, how: str, extra: int) -> None:
    edges = random_tree_edges(n, seed)
    rs = mutate(rsgp(edges), how, random.Random(seed * 7 + 1))
    assume(rs is not None)
    assert rs is not None
    want = naive(rs, n + extra, limit=30_000 if n + extra <= 6 else 200_000)
    assume(want is not None)
    assert explorer(rs, n + extra) == want


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 5), st.integers(0, 10**6), st.sampled_from(MUTATIONS), st.integers(0, 1))
def test_mutated_rule_sets_agree_with_the_naive_checker(n: int, seed: int, how: str, extra: int) -> None:
    _check(n, seed, how, extra)


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(6, 7), st.integers(0, 10**6), st.sampled_from(MUTATIONS))
def test_mutated_rule_sets_agree_with_the_naive_checker_up_to_7_modules(n: int, seed: int, how: str) -> None:
    _check(n, seed, how, 0)


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 6), st.integers(0, 10**6))
def test_unmutated_rsgp_agrees_with_the_naive_checker(n: int, seed: int) -> None:
    rs = rsgp(random_tree_edges(n, seed))
    want = naive(rs, n)
    assert want is not None and want["dead-rules"] == []
    assert all(v for k, v in want.items() if k != "dead-rules")
    assert explorer(rs, n) == want
    fwd = rs.without_reversals()
    assert explorer(fwd, n) == naive(fwd, n)


def test_the_naive_checker_can_fail() -> None:
    # A rule set whose seed rule was dropped never forms anything: completion must FAIL.
    rs = rsgp([(0, 1), (1, 2)])
    broken = _with(rs, [r for r in rs.rules if r.id != 1])
    want = naive(broken, 3)
    assert want is not None and not want["completion"]
    assert explorer(broken, 3) == want
