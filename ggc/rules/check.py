"""Invariants of the rule IR, checked on any rule set (``check``) and, for RSGP output, the
stronger stack discipline of a single growth point (``check_rsgp``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ggc.errorcodes import (
    CONSTRUCT_COUNT,
    FRESH_LABELS,
    INEXACT_REVERSAL,
    IRREVERSIBLE,
    LABELS,
    MISSING_REVERSAL,
    REVERSE_OF,
    RULE_IDS,
    SEED,
    TARGET_EDGE,
    TARGET_LABELS,
    TARGET_NODES,
    TARGET_PORTS,
    TARGET_SIZE,
    TARGET_TREE,
    WEIGHT,
)
from ggc.rules.ir import RuleKind, RuleSet, Target

__all__ = ["DisjointSets", "Violation", "check", "check_rsgp", "is_exact_reversal"]


class DisjointSets:
    """Union–find over the elements 0 … n − 1 (path halving), to tell whether edges close a
    cycle and which elements they connect."""

    __slots__ = ("_parent",)

    def __init__(self, n: int) -> None:
        self._parent = list(range(n))

    def find(self, x: int) -> int:
        """The representative of x's set."""
        parent = self._parent
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(self, a: int, b: int) -> bool:
        """Join the sets of a and b; False when they were one set already (the edge a–b closes
        a cycle)."""
        parent = self._parent
        # find() twice, written out: lowering calls this once per edge of targets of 10^5 modules.
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a == b:
            return False
        parent[a] = b
        return True


@dataclass(frozen=True, slots=True)
class Violation:
    """One broken invariant: a stable code, what is wrong, and the rule concerned (if any)."""

    code: str
    message: str
    rule: int | None = None

    def __str__(self) -> str:
        where = f"rule {self.rule}: " if self.rule is not None else ""
        return f"{where}{self.message} [{self.code}]"


_INVERSE = {
    RuleKind.CONSTRUCT: RuleKind.DESTROY,
    RuleKind.DESTROY: RuleKind.CONSTRUCT,
    RuleKind.COMMUNICATE: RuleKind.COMMUNICATE,
}


def is_exact_reversal(forward_kind: RuleKind, forward_lhs: tuple[str, str],
                      forward_rhs: tuple[str, str], kind: RuleKind, lhs: tuple[str, str],
                      rhs: tuple[str, str]) -> bool:
    """Whether ``kind lhs => rhs`` undoes ``forward``, written either way round."""
    if _INVERSE[forward_kind] is not kind:
        return False
    if lhs == forward_rhs and rhs == forward_lhs:
        return True
    return lhs == forward_rhs[::-1] and rhs == forward_lhs[::-1]


def target_violations(t: Target) -> list[Violation]:
    """The violated invariants of a target: distinct nodes, at least two, a tree (n - 1 edges
    between its nodes, no cycle), and per-edge and per-node records that line up."""
    out: list[Violation] = []
    names = set(t.nodes)
    if len(names) != len(t.nodes):
        out.append(Violation(TARGET_NODES, "target nodes are not distinct"))
    if len(t.nodes) < 2:
        out.append(Violation(TARGET_SIZE, "a target has at least two modules"))
    if len(t.edges) != len(t.nodes) - 1:
        out.append(Violation(TARGET_TREE, f"a tree on {len(t.nodes)} modules has "
                                            f"{len(t.nodes) - 1} edges, not {len(t.edges)}"))
    index = {n: i for i, n in enumerate(t.nodes)}
    joined = DisjointSets(len(t.nodes))
    for u, v in t.edges:
        if u not in names or v not in names:
            out.append(Violation(TARGET_EDGE, f"edge {u} -- {v} names a module not in the target"))
            continue
        if not joined.union(index[u], index[v]):
            out.append(Violation(TARGET_TREE, f"edge {u} -- {v} closes a cycle"))
    if t.edge_ports and len(t.edge_ports) != len(t.edges):
        out.append(Violation(TARGET_PORTS, "edge_ports does not list one pair per edge"))
    if t.final_labels is not None and len(t.final_labels) != len(t.nodes):
        out.append(Violation(TARGET_LABELS, "final_labels does not list one label per node"))
    return out


def check(rs: RuleSet) -> list[Violation]:
    """The violated invariants of any ggc-rules/1 rule set (empty: all hold).

    Checked: the target is a tree whose per-node and per-edge records line up; rule ids are
    1…n in order; weights are positive and finite; every ``reverse_of`` names a forward rule
    that it undoes exactly and no forward rule is reversed twice; exactly one rule is
    irreversible, it is a forward rule, and nothing reverses it.
    """
    out = target_violations(rs.target)
    by_id = {}
    for i, r in enumerate(rs.rules, start=1):
        if r.id != i:
            out.append(Violation(RULE_IDS, f"rule ids must be 1…n in order; position {i} has id {r.id}",
                                 r.id))
        by_id[r.id] = r
        if not (r.weight > 0 and math.isfinite(r.weight)):
            out.append(Violation(WEIGHT, f"weight {r.weight} is not a positive number", r.id))
        if not all(isinstance(x, str) and x for x in r.lhs + r.rhs):
            out.append(Violation(LABELS, "labels must be non-empty strings", r.id))
    reversed_by: dict[int, int] = {}
    for r in rs.rules:
        if r.reverse_of is None:
            continue
        f = by_id.get(r.reverse_of)
        if f is None:
            out.append(Violation(REVERSE_OF, f"reverse_of names rule {r.reverse_of}, which does not exist", r.id))
            continue
        if f.reverse_of is not None:
            out.append(Violation(REVERSE_OF, f"reverses rule {f.id}, which is itself a reversal", r.id))
            continue
        if not is_exact_reversal(f.kind, f.lhs, f.rhs, r.kind, r.lhs, r.rhs):
            out.append(Violation(INEXACT_REVERSAL, f"is not the exact reversal of rule {f.id} ({f})", r.id))
        if f.id in reversed_by:
            out.append(Violation(REVERSE_OF, f"rule {f.id} is already reversed by rule {reversed_by[f.id]}", r.id))
        reversed_by.setdefault(f.id, r.id)
    finals = [r for r in rs.rules if r.irreversible]
    if len(finals) != 1:
        out.append(Violation(IRREVERSIBLE, f"exactly one rule must be irreversible, found {len(finals)}"))
    for r in finals:
        if r.reverse_of is not None:
            out.append(Violation(IRREVERSIBLE, "the irreversible rule is a reversal", r.id))
        if r.id in reversed_by:
            out.append(Violation(IRREVERSIBLE, f"the irreversible rule is reversed by rule {reversed_by[r.id]}", r.id))
    return out


def check_rsgp(rs: RuleSet) -> list[Violation]:
    """``check`` plus what RSGP output promises (docs/semantics.md §3).

    |V| − 1 constructions, the first ``A A => R - S``; every forward rule but the last
    (irreversible) one has its exact reversal; every label is produced by exactly one forward
    rule and consumed by at most one (the stack of a single growth point).
    """
    out = check(rs)
    forward = rs.forward_rules
    n = rs.target.size
    constructs = [r for r in forward if r.kind is RuleKind.CONSTRUCT]
    if len(constructs) != n - 1:
        out.append(Violation(CONSTRUCT_COUNT, f"{len(constructs)} construction rules for {n} modules"))
    if forward and forward[0].lhs != (rs.free_label, rs.free_label):
        out.append(Violation(SEED, "the first forward rule is not the seed-forming A A => R - S",
                             forward[0].id))
    if forward and not forward[-1].irreversible:
        out.append(Violation(IRREVERSIBLE, "the last forward rule is not the irreversible one",
                             forward[-1].id))
    reversed_ids = {r.reverse_of for r in rs.rules if r.reverse_of is not None}
    for r in forward[:-1]:
        if r.id not in reversed_ids:
            out.append(Violation(MISSING_REVERSAL, "forward rule has no reversal", r.id))
    produced: dict[str, int] = {}
    consumed: dict[str, int] = {}
    for r in forward:
        for lab in r.rhs:
            if lab == rs.free_label:
                out.append(Violation(FRESH_LABELS, "a forward rule produces the free label", r.id))
            elif lab in produced:
                out.append(Violation(FRESH_LABELS, f"label {lab} is also produced by rule {produced[lab]}", r.id))
            produced.setdefault(lab, r.id)
        for lab in r.lhs:
            if lab == rs.free_label:
                continue
            if lab not in produced or produced[lab] >= r.id:
                out.append(Violation(FRESH_LABELS, f"label {lab} is used before any rule produces it", r.id))
            if lab in consumed:
                out.append(Violation(FRESH_LABELS, f"label {lab} is also consumed by rule {consumed[lab]}", r.id))
            consumed.setdefault(lab, r.id)
    return out
