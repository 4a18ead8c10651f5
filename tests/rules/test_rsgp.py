"""RSGP (docs/semantics.md §3): counts, growth order, walk-backs, reversals, labels, start choice."""

from __future__ import annotations

import pytest

from ggc.compile.rsgp import compile_tree, default_start
from ggc.dsl.lower import lower, select_target
from ggc.dsl.parser import parse_text
from ggc.pipeline import compile_source, compile_text
from ggc.rules.check import check_rsgp
from ggc.rules.ir import RuleKind, Step
from tests.conftest import GRAMMARS


def test_hexapod_counts() -> None:
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    kinds = [r.kind for r in rs.forward_rules]
    assert rs.target.size == 23
    assert kinds.count(RuleKind.CONSTRUCT) == 22
    # The longest path runs foot-knee-hip-b1-m1-b2-m2-b3-hip-knee-foot (10 edges): RSGP walks
    # back over every other edge once, 22 - 10 = 12 communication rules.
    assert kinds.count(RuleKind.COMMUNICATE) == 12
    assert len(rs.reversal_rules) == 33
    assert sum(r.irreversible for r in rs.rules) == 1
    assert check_rsgp(rs) == []


def test_snake_has_no_communication() -> None:
    rs = compile_text("target s { a -- b -- c -- d -- e }").ruleset
    assert [r.kind for r in rs.rules].count(RuleKind.COMMUNICATE) == 0
    assert rs.start in ("a", "e")
    first = rs.rules[0]
    assert first.lhs == ("A", "A") and first.kind is RuleKind.CONSTRUCT


def test_two_modules_is_one_irreversible_rule() -> None:
    rs = compile_text("target p { a -- b }").ruleset
    assert len(rs.rules) == 1 and rs.rules[0].irreversible and rs.rules[0].lhs == ("A", "A")


def test_star_walks_back_from_each_finished_arm() -> None:
    rs = compile_text("target s { hub -- a1 -- a2; hub -- b1 -- b2; hub -- c1 -- c2 }").ruleset
    steps = [(r.provenance.step, r.provenance.edge) for r in rs.forward_rules]
    walks = [e for s, e in steps if s is Step.WALK_BACK]
    # Start at an arm tip, finish at another arm's tip: the one arm in between is walked back.
    assert len(walks) == 2
    assert walks[0][1] == walks[1][0] and walks[1][1] == "hub"


def test_walk_back_uses_current_labels_and_reversals_are_exact() -> None:
    rs = compile_source(str(GRAMMARS / "deeptree.gg")).ruleset
    by_id = {r.id: r for r in rs.rules}
    for r in rs.reversal_rules:
        f = by_id[r.reverse_of]  # type: ignore[index]
        assert r.lhs == f.rhs and r.rhs == f.lhs and r.weight == 1
        assert r.kind is (RuleKind.DESTROY if f.kind is RuleKind.CONSTRUCT else RuleKind.COMMUNICATE)
        assert r.provenance.edge == f.provenance.edge and r.provenance.span == f.provenance.span


def test_frr_weights() -> None:
    rs = compile_text("target s { a -- b -- c; frr = 3 }").ruleset
    assert [r.weight for r in rs.forward_rules] == [3, 3]
    assert [r.weight for r in rs.reversal_rules] == [1]
    assert compile_text("target s { a -- b -- c; frr = 3 }", frr=9).ruleset.forward_rules[0].weight == 9


def test_default_start_minimises_communication() -> None:
    text = "target t { a -- b -- c -- d; c -- e; b -- f -- g -- h; g -- i }"
    f = parse_text(text, "t.gg")
    tree = lower(f, select_target(f, None))
    counts = {}
    for leaf in tree.leaves():
        rs = compile_tree(tree, start=leaf)
        counts[leaf] = sum(r.kind is RuleKind.COMMUNICATE for r in rs.forward_rules)
    best = compile_tree(tree)
    assert best.start == default_start(tree.nodes, [(e.u, e.v) for e in tree.edges])
    assert counts[best.start] == min(counts.values())
    assert max(counts.values()) > min(counts.values())  # the choice matters here


def test_start_override_and_labels_are_readable() -> None:
    rs = compile_text("target s { a -- b -- c }", start="c").ruleset
    assert rs.start == "c"
    assert rs.rules[0].rhs == ("c:1", "b:1")
    assert rs.target.final_labels == ("a:1", "b:2", "c:1")


def test_ports_ride_on_the_rules() -> None:
    rs = compile_text("target s { a.E -- b.W; b.N -- c.S; start = a }").ruleset
    constructs = [r for r in rs.forward_rules if r.kind is RuleKind.CONSTRUCT]
    assert constructs[0].ports == ("E", "W")
    assert constructs[1].ports == ("N", "S")
    rs = compile_text("target s { a.E -- b.W; b.N -- c.S; start = c }").ruleset
    constructs = [r for r in rs.forward_rules if r.kind is RuleKind.CONSTRUCT]
    assert constructs[0].ports == ("S", "N") and constructs[1].ports == ("W", "E")


def test_provenance_points_at_the_source_edge() -> None:
    c = compile_text("target s {\n  a -- b\n  b -- c\n}\n", "s.gg", start="a")
    r1, r2 = c.ruleset.forward_rules
    assert r1.provenance.edge == ("a", "b") and r1.provenance.span is not None
    assert (r1.provenance.span.file, r1.provenance.span.line) == ("s.gg", 2)
    assert r2.provenance.span is not None and r2.provenance.span.line == 3


def test_deep_trees_do_not_recurse() -> None:
    rs = compile_text("target s { x[1..20000] }").ruleset
    assert len(rs.rules) == 2 * 19999 - 1


@pytest.mark.parametrize("path", sorted(GRAMMARS.glob("*.gg")), ids=lambda p: p.name)
def test_same_input_same_rules(path) -> None:  # type: ignore[no-untyped-def]
    f = parse_text(path.read_text(), str(path))
    for d in f.definitions:
        if hasattr(d, "body") and type(d).__name__ == "Target":
            a = compile_text(path.read_text(), str(path), target=d.name.text).ruleset
            b = compile_text(path.read_text(), str(path), target=d.name.text).ruleset
            assert a == b


@pytest.mark.slow
def test_hundred_thousand_modules() -> None:
    """A large random tree compiles to a rule set that keeps every RSGP invariant and survives
    a rules.json round trip (timing lives in benchmarks/compile.py, not here)."""
    from ggc.emit import rules_json
    from ggc.randtree import random_tree, tree_to_gg
    from ggc.rules.serial import from_json

    _, edges = random_tree(100_000, seed=7)
    rs = compile_text(tree_to_gg("big", edges), "big.gg").ruleset
    assert rs.target.size == 100_000
    assert check_rsgp(rs) == []
    assert from_json(rules_json.convert(rs, source="big.gg"), "big.json") == rs
