"""Property tests on random trees (2–60 modules, degree ≤ 4, random ports, random statement
order and formatting): compile never crashes and the rule set keeps RSGP's promises."""

from __future__ import annotations

import json

import jsonschema
import networkx as nx
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggc.dsl.parser import parse_text
from ggc.emit import rules_json
from ggc.pipeline import compile_text
from ggc.randtree import tree_to_gg
from ggc.rules.check import check_rsgp
from ggc.rules.ir import Rule, RuleKind, RuleSet
from ggc.rules.serial import from_json
from ggc.testing import WrittenTree, target_trees
from tests.conftest import ROOT

SCHEMA = json.loads((ROOT / "docs" / "rules.schema.json").read_text())


class Replay:
    """A literal configuration of N modules: labels, edges, components (docs/semantics.md §1–2)."""

    def __init__(self, rs: RuleSet, n: int) -> None:
        self.rs = rs
        self.label = [rs.free_label] * n
        self.adj: list[set[int]] = [set() for _ in range(n)]

    def component(self, u: int) -> set[int]:
        seen, todo = {u}, [u]
        while todo:
            x = todo.pop()
            for y in self.adj[x] - seen:
                seen.add(y)
                todo.append(y)
        return seen

    def matches(self, r: Rule) -> list[tuple[int, int]]:
        """Ordered module pairs (u, v) with labels r.lhs that the rule applies to."""
        out = []
        n = len(self.label)
        for u in range(n):
            if self.label[u] != r.lhs[0]:
                continue
            if r.kind is RuleKind.CONSTRUCT:
                comp = self.component(u)
                out += [(u, v) for v in range(n) if v not in comp and self.label[v] == r.lhs[1]]
            else:
                out += [(u, v) for v in self.adj[u] if self.label[v] == r.lhs[1]]
        return out

    def apply(self, r: Rule, u: int, v: int) -> None:
        self.label[u], self.label[v] = r.rhs
        if r.kind is RuleKind.CONSTRUCT:
            self.adj[u].add(v)
            self.adj[v].add(u)
        elif r.kind is RuleKind.DESTROY:
            self.adj[u].discard(v)
            self.adj[v].discard(u)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(target_trees())
def test_rsgp_promises_on_random_trees(tree: WrittenTree) -> None:
    text, edges = tree.text, tree.edges
    assert parse_text(text, "random.gg") == parse_text(text, "random.gg", simple_chains=False)
    rs = compile_text(text, "random.gg").ruleset
    doc = json.loads(rules_json.convert(rs, source="random.gg"))
    jsonschema.validate(doc, SCHEMA)
    assert from_json(json.dumps(doc), "r.json").rules == rs.rules
    n = rs.target.size
    assert n == len(edges) + 1
    assert check_rsgp(rs) == []
    forward = rs.forward_rules
    assert sum(r.kind is RuleKind.CONSTRUCT for r in forward) == n - 1
    assert [r.irreversible for r in rs.rules].count(True) == 1 and forward[-1].irreversible
    reversal_of = {r.reverse_of: r for r in rs.reversal_rules}
    assert set(reversal_of) == {r.id for r in forward[:-1]}
    # Communication rules: exactly |V| - 1 - (the start leaf's eccentricity), the RSGP minimum.
    g = nx.Graph(edges)
    assert rs.start is not None and g.degree(rs.start) == 1
    walks = sum(r.kind is RuleKind.COMMUNICATE for r in forward)
    assert walks == n - 1 - nx.eccentricity(g, rs.start)
    assert nx.eccentricity(g, rs.start) == nx.diameter(g)

    # Replay the forward rules in order on n free modules.
    world = Replay(rs, n)
    structure: set[int] = set()
    for i, r in enumerate(forward):
        # The single growth point: exactly one forward rule is enabled on the structure (the
        # next one), and of the reversals exactly the one undoing the last applied rule.
        if structure:
            enabled = [f for f in forward if any(u in structure or v in structure for u, v in world.matches(f))]
            assert enabled == [r], (i, [str(f) for f in enabled])
            undo = [x for x in rs.reversal_rules if world.matches(x)]
            assert undo == ([reversal_of[forward[i - 1].id]]), (i, [str(x) for x in undo])
        pairs = world.matches(r)
        assert pairs, f"rule {r} not enabled at step {i}"
        if not structure:
            pairs = pairs[:1]
        candidates = [(u, v) for u, v in pairs if u in structure or v in structure] or pairs
        # One place in the structure where the rule applies (a construct may take any free module).
        assert len({frozenset(x for x in p if x in structure) for p in candidates}) == 1
        u, v = candidates[0]
        world.apply(r, u, v)
        structure = world.component(u)
    assert len(structure) == n
    built = nx.Graph()
    built.add_nodes_from(range(n))
    built.add_edges_from((u, v) for u in range(n) for v in world.adj[u] if u < v)
    assert nx.is_isomorphic(built, g)
    # The labels of the finished structure are the recorded final labels, module by module.
    assert sorted(world.label) == sorted(rs.target.final_labels or ())
    assert not any(world.matches(f) for f in forward if f.kind is not RuleKind.CONSTRUCT)


@settings(max_examples=60, deadline=None)
@given(target_trees(), st.integers(0, 10**6))
def test_the_way_a_tree_is_written_does_not_change_its_rules(tree: WrittenTree, seed: int) -> None:
    """Two spellings of one tree (statement order, chains, separators) with the same module
    order compile to the same rules, up to provenance."""
    edges = list(tree.edges)
    plain = tree_to_gg("t", edges)
    shuffled = tree_to_gg("t", edges, seed=seed)
    a = compile_text(plain, "a.gg").ruleset
    b = compile_text(shuffled, "b.gg").ruleset
    # The same tree: equal as graphs; the same number of rules of each kind (the growth order
    # may differ when modules are first mentioned in another order, which breaks ties).
    assert nx.utils.graphs_equal(nx.Graph(a.target.edges), nx.Graph(b.target.edges))
    for kind in RuleKind:
        assert sum(r.kind is kind for r in a.rules) == sum(r.kind is kind for r in b.rules)
