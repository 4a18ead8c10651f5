"""ggc.testing's strategies give what they promise: every random tree's text describes exactly
that tree and those ports, every RSGP rule set passes the RSGP checks, hand-written rule sets
keep their stated shape, bad arguments are refused at once, and a missing hypothesis is
explained."""

from __future__ import annotations

import importlib
import sys

import networkx as nx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import InvalidArgument

from ggc.pipeline import compile_text
from ggc.rules.check import check_rsgp
from ggc.rules.ir import RuleKind, RuleSet
from ggc.testing import WrittenTree, hand_rule_sets, rule_sets, target_trees


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(target_trees(max_modules=30))
def test_a_written_tree_compiles_to_exactly_its_tree_and_ports(tree: WrittenTree) -> None:
    target = compile_text(tree.text, "t.gg").ruleset.target
    assert target.name == tree.name
    assert sorted(target.nodes) == sorted(tree.nodes) and len(tree.edges) == len(tree.nodes) - 1
    assert nx.utils.graphs_equal(nx.Graph(target.edges), nx.Graph(tree.edges))
    assert max(d for _, d in nx.Graph(tree.edges).degree) <= 4
    written = {}
    for (u, v), (pu, pv) in zip(tree.edges, tree.ports):
        written[(u, v)], written[(v, u)] = (pu, pv), (pv, pu)
    # A target without any port records none (edge_ports is empty, as rules.json leaves it out).
    recorded = target.edge_ports or ((None, None),) * len(target.edges)
    assert dict(zip(target.edges, recorded)) == {e: written[e] for e in target.edges}


@settings(max_examples=40, deadline=None)
@given(target_trees(3, 12, max_degree=2, port_share=0.0, spelled=False, name="snake"))
def test_the_arguments_shape_the_trees(tree: WrittenTree) -> None:
    assert 3 <= len(tree.nodes) <= 12 and tree.name == "snake"
    assert all(d <= 2 for _, d in nx.Graph(tree.edges).degree)
    assert set(tree.ports) == {(None, None)}
    assert "#" not in tree.text and "." not in tree.text


@settings(max_examples=40, deadline=None)
@given(rule_sets(max_modules=8))
def test_rule_sets_are_rsgp_output(rs: RuleSet) -> None:
    assert check_rsgp(rs) == []
    assert 2 <= rs.target.size <= 8 and rs.frr in (1, 2, 6, 20)
    assert {r.weight for r in rs.forward_rules} == {rs.frr}


@settings(max_examples=60, deadline=None)
@given(hand_rule_sets(max_rules=4, max_target=3, labels=("F", "G")))
def test_hand_rule_sets_keep_their_stated_shape(rs: RuleSet) -> None:
    assert 1 <= len(rs.rules) <= 4 and 2 <= rs.target.size <= 3 and rs.free_label == "F"
    assert [r.id for r in rs.rules] == list(range(1, len(rs.rules) + 1))
    assert rs.final_rule is rs.rules[-1] and rs.rules[0].reverse_of is None
    assert set(rs.labels) <= {"F", "G"}
    assert all(isinstance(r.kind, RuleKind) for r in rs.rules)
    assert nx.is_tree(nx.Graph(rs.target.edges))


@pytest.mark.parametrize("make", [
    lambda: target_trees(1),
    lambda: target_trees(5, 4),
    lambda: target_trees(max_degree=5),
    lambda: target_trees(3, max_degree=1),
    lambda: target_trees(port_share=1.5),
    lambda: rule_sets(frr=0),
    lambda: hand_rule_sets(max_rules=0),
    lambda: hand_rule_sets(labels=("A", "A")),
])
def test_bad_arguments_are_refused_when_the_strategy_is_made(make: object) -> None:
    with pytest.raises(InvalidArgument):
        make()  # type: ignore[operator]


def test_without_hypothesis_the_import_error_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "hypothesis", None)  # makes `import hypothesis` fail
    monkeypatch.delitem(sys.modules, "ggc.testing")
    with pytest.raises(ImportError, match=r"pip install 'ggc-robotics\[testing\]'"):
        importlib.import_module("ggc.testing")

