"""The one rule-table compilation, and the views every client derives from it."""

from __future__ import annotations

import pytest

from ggc.emit.firmware import build_tables
from ggc.model.tables import FREE_CODE, NO_PORT, rule_tables
from ggc.model.types import ComponentTypes
from ggc.ports import PORTS
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.model import build_model
from tests.analyze.helpers import random_tree_rules
from tests.model.helpers import lattice_rsgp
from tests.sim.helpers import grammar, hand_ruleset


def _sets() -> list[RuleSet]:
    # A rule with equal left-hand labels and equal new labels, and one joining two structures.
    odd = hand_ruleset([("a", "b"), ("b", "c"), ("c", "d")], [
        ("construct", ("A", "A"), ("x", "x"), 2.0, None),
        ("communicate", ("x", "x"), ("y", "z"), 3.0, None),
        ("destroy", ("x", "x"), ("A", "A"), 1.0, 1),
        ("construct", ("z", "y"), ("w", "v"), 4.0, None),
    ])
    return [grammar("hexapod"), grammar("snake5").without_reversals(), random_tree_rules(9, 4), odd]


def _expected_rows(rs: RuleSet, label: str) -> list[tuple[int, int, str, str, str]]:
    """The thesis's candidate list of a label, read off the rules: every (rule, side) whose
    left-hand side holds the label on that side, in rule order, side 0 first."""
    out = []
    for i, r in enumerate(rs.rules):
        for side in (0, 1):
            if r.lhs[side] == label:
                out.append((i, side, r.lhs[1 - side], r.rhs[side], r.rhs[1 - side]))
    return out


@pytest.mark.parametrize("rs", _sets())
def test_rows_are_every_rule_side_in_rule_order(rs: RuleSet) -> None:
    t = rule_tables(rs)
    assert t.labels == rs.labels and t.labels[FREE_CODE] == rs.free_label
    assert [t.code(lab) for lab in t.labels] == list(range(t.n_labels))
    for code, rows in enumerate(t.sides):
        got = [(s.rule, s.side, t.labels[s.partner], t.labels[s.new_own], t.labels[s.new_partner])
               for s in rows]
        assert got == _expected_rows(rs, t.labels[code])
        assert all(s.own == code and s.kind is rs.rules[s.rule].kind for s in rows)
    assert sum(len(rows) for rows in t.sides) == 2 * len(rs.rules)
    for i, r in enumerate(rs.rules):
        assert (t.labels[t.lhs[i][0]], t.labels[t.lhs[i][1]]) == r.lhs
        assert (t.labels[t.rhs[i][0]], t.labels[t.rhs[i][1]]) == r.rhs
        assert t.reversal[i] == (r.reverse_of is not None) and t.weights[i] == r.weight


@pytest.mark.parametrize("rs", _sets())
def test_pairs_split_constructs_from_edge_rules(rs: RuleSet) -> None:
    t = rule_tables(rs)
    cons, edge = t.by_pair(construct=True), t.by_pair(construct=False)
    assert sum(map(len, cons.values())) + sum(map(len, edge.values())) == 2 * len(rs.rules)
    for (own, partner), rows in cons.items():
        assert all(s.kind is RuleKind.CONSTRUCT and (s.own, s.partner) == (own, partner) for s in rows)
    for rows in edge.values():
        assert all(s.kind is not RuleKind.CONSTRUCT for s in rows)
        assert [(s.rule, s.side) for s in rows] == sorted((s.rule, s.side) for s in rows)


@pytest.mark.parametrize("rs", _sets())
def test_the_simulators_arrays_are_the_tables(rs: RuleSet) -> None:
    t = rule_tables(rs)
    m = build_model(rs)
    assert m.labels == t.labels and m.free == FREE_CODE
    for code, rows in enumerate(t.sides):
        lo = int(m.cand_start[code])
        block = [(int(m.cand_rule[k]), int(m.cand_side[k])) for k in range(lo, lo + int(m.cand_count[code]))]
        assert block == [(s.rule, s.side) for s in rows]
        weights = [float(t.weights[s.rule]) for s in rows]
        assert [float(m.cand_cum[k]) for k in range(lo, lo + len(block))] == \
            [sum(weights[:k + 1]) for k in range(len(weights))]
        lo = int(m.rev_start[code])
        rev = [(int(m.cand_rule[k]), int(m.cand_side[k])) for k in range(lo, lo + int(m.rev_count[code]))]
        assert rev == [(s.rule, s.side) for s in rows if t.reversal[s.rule]]
        mine = m.lab_rules[m.lab_rule_start[code]:m.lab_rule_start[code + 1]].tolist()
        assert mine == sorted({s.rule for s in rows})


@pytest.mark.parametrize("rs", _sets())
def test_the_firmware_rows_are_the_tables(rs: RuleSet) -> None:
    t = rule_tables(rs)
    fw = build_tables(rs)
    assert fw.labels == t.labels and fw.free == FREE_CODE
    assert list(fw.first) == [0] + [sum(len(r) for r in t.sides[:k + 1]) for k in range(t.n_labels)]
    rows = [s for rows in t.sides for s in rows]
    assert [(e.own, e.rule, e.role, e.partner, e.new_own, e.new_partner) for e in fw.entries] == \
        [(s.own, t.rule_ids[s.rule], s.side, s.partner, s.new_own, s.new_partner) for s in rows]


@pytest.mark.parametrize("rs", _sets())
def test_component_types_index_each_rule_both_ways_once(rs: RuleSet) -> None:
    for exact in (False, True):
        types = ComponentTypes(rs, exact=exact)
        t = types.tables
        for i, r in enumerate(rs.rules):
            (a, b), (x, y) = t.lhs[i], t.rhs[i]
            p, q = t.ports[i] if types.ported else (NO_PORT, NO_PORT)
            if r.kind is RuleKind.CONSTRUCT:
                assert (r.id, x, y, p, q) in types.construct_rules[(a, b)]
                assert (r.id, y, x, q, p) in types.construct_rules[(b, a)]
            else:
                keep = r.kind is RuleKind.COMMUNICATE
                assert (r.id, x, y, keep, p, q) in types.edge_rules[(a, b)]
                assert (r.id, y, x, keep, q, p) in types.edge_rules[(b, a)]
        for table in (types.construct_rules, types.edge_rules):
            for entries in table.values():
                assert len(set(entries)) == len(entries)


def test_port_codes_are_the_rules_ports() -> None:
    rs = lattice_rsgp(7, 3)
    t = rule_tables(rs)
    assert t.ported
    assert t.ports == tuple((PORTS.index(r.ports[0]), PORTS.index(r.ports[1])) for r in rs.rules)
    assert ComponentTypes(rs, exact=True).ported and not ComponentTypes(rs).ported
    assert not rule_tables(grammar("hexapod")).ported
