"""What is checked of a rule set without exploring it.

Well-formedness (:func:`well_formed`) is what every tool needs: a target tree and rules with
unique ids, positive weights and labels. Everything else is a *finding* about a property the
verifier judges, never a reason to refuse a rule set: what the declared reversals get wrong
(:func:`reversal_findings`, the ``single-irreversible`` property) and labels that no rule
produces (:func:`unproduced_labels`, part of the ``lint`` property). For RSGP output, :func:`check_rsgp` adds the
stronger stack discipline of a single growth point (docs/semantics.md §3).
"""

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
    UNPRODUCED_LABEL,
    WEIGHT,
)
from ggc.rules.ir import Rule, RuleKind, RuleSet, Target

__all__ = ["DisjointSets", "Violation", "target_violations", "well_formed", "reversal_findings", "check", "unproduced_labels",
           "check_rsgp", "is_exact_reversal"]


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


def well_formed(rs: RuleSet) -> list[Violation]:
    """What every tool needs of a rule set (empty: it is well formed).

    The target is a tree of at least two modules whose per-node and per-edge records line up;
    rule ids are positive and unique (they need not be contiguous or in order); weights are
    positive and finite; labels are non-empty strings. The rules.json reader guarantees all of
    this for a file, with located errors; this is the same contract for a rule set built in
    Python. Everything else about the rules is a property the verifier judges
    (:func:`reversal_findings`, :func:`unproduced_labels`).
    """
    out = target_violations(rs.target)
    seen: set[int] = set()
    for r in rs.rules:
        if r.id < 1 or r.id in seen:
            out.append(Violation(RULE_IDS, f"rule id {r.id} is used twice" if r.id in seen
                                 else f"rule id {r.id} is not a positive whole number", r.id))
        seen.add(r.id)
        if not (r.weight > 0 and math.isfinite(r.weight)):
            out.append(Violation(WEIGHT, f"weight {r.weight} is not a positive number", r.id))
        if not all(isinstance(x, str) and x for x in r.lhs + r.rhs):
            out.append(Violation(LABELS, "labels must be non-empty strings", r.id))
    return out


def _rule_list(ids: list[int], limit: int = 8) -> str:
    shown = ", ".join(f"r{x}" for x in ids[:limit])
    return shown + (f" and {len(ids) - limit} more" if len(ids) > limit else "")


def reversal_findings(rs: RuleSet) -> list[Violation]:
    """What the declared reversals get wrong — the declared half of the single irreversible
    rule (the verifier's ``single-irreversible`` property; empty: nothing).

    Found: a ``reverse_of`` that names no rule, or a reversal; a reversal that does not undo
    its rule exactly; a forward rule reversed twice; not exactly one rule marked irreversible
    (each one named), an irreversible rule that is a reversal or is reversed. That forward
    rules other than the irreversible one have no reversal is the verifier's own count.
    """
    out: list[Violation] = []
    by_id = {r.id: r for r in rs.rules}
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
    # A forward rule that undoes another exactly is most likely a reversal whose reverse_of was
    # left out: say so, beside the verifier's count of forward rules without a reversal.
    forward = [r for r in rs.rules if r.reverse_of is None]
    undone: dict[tuple[RuleKind, tuple[str, str], tuple[str, str]], Rule] = {}
    for f in forward:
        if f.id not in reversed_by:
            undone.setdefault((_INVERSE[f.kind], f.rhs, f.lhs), f)
            undone.setdefault((_INVERSE[f.kind], f.rhs[::-1], f.lhs[::-1]), f)
    for r in forward:
        f = undone.get((r.kind, r.lhs, r.rhs))
        if f is not None and f.id < r.id and not r.irreversible:
            out.append(Violation(REVERSE_OF, f"undoes rule {f.id} exactly but does not say so "
                                             f"(reverse_of is null)", r.id))
    finals = [r for r in rs.rules if r.irreversible]
    if not finals:
        out.append(Violation(IRREVERSIBLE, "no rule is marked irreversible; exactly one, the rule that "
                                           "completes the target, must be"))
    elif len(finals) > 1:
        out.append(Violation(IRREVERSIBLE, f"{len(finals)} rules are marked irreversible "
                                           f"({_rule_list([r.id for r in finals])}); exactly one, the rule "
                                           f"that completes the target, may be"))
    for r in finals:
        if r.reverse_of is not None:
            out.append(Violation(IRREVERSIBLE, "the irreversible rule is a reversal", r.id))
        if r.id in reversed_by:
            out.append(Violation(IRREVERSIBLE, f"the irreversible rule is reversed by rule {reversed_by[r.id]}", r.id))
    return out


def check(rs: RuleSet) -> list[Violation]:
    """Every violated invariant of a rule set: :func:`well_formed` and
    :func:`reversal_findings` (empty: a well-formed set whose declared reversals are right).
    A forward-only set passes: missing reversals are RSGP's concern (:func:`check_rsgp`)."""
    return well_formed(rs) + reversal_findings(rs)


def unproduced_labels(rs: RuleSet) -> list[Violation]:
    """Labels some rule needs on its left-hand side but no rule produces (a lint finding of
    the verifier, one per label, naming the first rule that needs it; empty: none). Those rules
    can never apply, whatever the number of modules."""
    out: list[Violation] = []
    made = {rs.free_label}
    for r in rs.rules:
        made.update(r.rhs)
    needed: dict[str, list[int]] = {}
    for r in rs.rules:
        for lab in dict.fromkeys(r.lhs):
            if lab not in made:
                needed.setdefault(lab, []).append(r.id)
    for lab, ids in needed.items():
        out.append(Violation(UNPRODUCED_LABEL, f"label {lab} is on the left-hand side of {_rule_list(ids)} but "
                                               f"no rule produces it, so {'that rule' if len(ids) == 1 else 'those rules'} "
                                               f"can never apply", ids[0]))
    return out


def check_rsgp(rs: RuleSet) -> list[Violation]:
    """``check`` plus what RSGP output promises (SEMANTICS.md §3).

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
