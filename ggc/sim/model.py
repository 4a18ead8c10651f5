"""A rule set compiled for the simulators: the shared rule tables as the kernels' arrays.

Both well-mixed engines (docs/semantics.md §4 and the CTMC) work on these tables; nothing here
assumes RSGP structure beyond the ggc-rules/1 format. Completion is "some component is
isomorphic to the target tree" (module labels immaterial, as the thesis's Fig. 5.1 says); the
kernels only report components whose size equals the target's, and :func:`is_target_shape`
decides with a canonical tree encoding.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ggc.model.canon import Canon
from ggc.model.tables import FREE_CODE, rule_tables
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["KIND_CODE", "SimModel", "build_model", "tree_canonical", "is_target_shape"]

#: Kind codes used inside the kernels.
KIND_CODE = {RuleKind.CONSTRUCT: 0, RuleKind.DESTROY: 1, RuleKind.COMMUNICATE: 2}

I32 = npt.NDArray[np.int32]
F64 = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SimModel:
    """Integer tables of one rule set.

    ``cand_*`` lists, for each label, the (rule, side) pairs whose left-hand side holds that
    label on that side (a rule ``A A`` is listed twice for ``A``: "each side counts", §4), in
    rule order. Rows ``cand_start[l] : cand_start[l] + cand_count[l]`` belong to label ``l``;
    the same layout restricted to reversal rules is ``rev_start``/``rev_count`` (a decomposing
    structure, §5). ``cand_cum`` holds cumulative weights within each label's block.
    """

    labels: tuple[str, ...]
    free: int
    rule_ids: tuple[int, ...]
    kinds: tuple[RuleKind, ...]
    target_size: int
    target_canonical: int
    # Per rule (index = position in ruleset.rules).
    r_kind: I32
    r_lhs0: I32
    r_lhs1: I32
    r_rhs0: I32
    r_rhs1: I32
    r_reversal: I32
    r_weight: F64
    # Per (rule, side) candidate, grouped by label.
    cand_start: I32
    cand_count: I32
    rev_start: I32
    rev_count: I32
    cand_rule: I32
    cand_side: I32
    cand_cum: F64
    cand_total: F64
    rev_total: F64
    #: Rules whose left-hand side holds label ``l``: ``lab_rules[lab_rule_start[l]:lab_rule_start[l+1]]``.
    lab_rule_start: I32
    lab_rules: I32

    @property
    def n_labels(self) -> int:
        return len(self.labels)

    @property
    def n_rules(self) -> int:
        return len(self.rule_ids)


def build_model(rs: RuleSet) -> SimModel:
    """Compile ``rs`` into :class:`SimModel` tables (deterministic: rule order, label order):
    the arrays of the shared rule tables (:func:`ggc.model.tables.rule_tables`)."""
    tables = rule_tables(rs)
    i32 = np.int32
    weights = [float(w) for w in tables.weights]

    def block(only_reversals: bool) -> tuple[list[int], list[int], list[int], list[int], list[float], list[float]]:
        # Per label, its (rule, side) candidates with cumulative weights within the label.
        start: list[int] = []
        count: list[int] = []
        c_rule: list[int] = []
        c_side: list[int] = []
        c_cum: list[float] = []
        totals: list[float] = []
        for rows in tables.sides:
            start.append(len(c_rule))
            acc = 0.0
            for s in rows:
                if only_reversals and not tables.reversal[s.rule]:
                    continue
                acc += weights[s.rule]
                c_rule.append(s.rule)
                c_side.append(s.side)
                c_cum.append(acc)
            count.append(len(c_rule) - start[-1])
            totals.append(acc)
        return start, count, c_rule, c_side, c_cum, totals

    s1, n1, rule1, side1, cum1, tot1 = block(False)
    s2, n2, rule2, side2, cum2, tot2 = block(True)
    offset = len(rule1)
    lab_rule_start = [0]
    lab_rules: list[int] = []
    for rows in tables.sides:
        # A rule whose two sides both hold the label is listed once (its sides are adjacent).
        lab_rules.extend(dict.fromkeys(s.rule for s in rows))
        lab_rule_start.append(len(lab_rules))
    return SimModel(
        labels=tables.labels,
        free=FREE_CODE,
        rule_ids=tables.rule_ids,
        kinds=tables.kinds,
        target_size=rs.target.size,
        target_canonical=tree_canonical(list(range(rs.target.size)), _target_edges(rs)),
        r_kind=np.array([KIND_CODE[k] for k in tables.kinds], dtype=i32),
        r_lhs0=np.array([a for a, _b in tables.lhs], dtype=i32),
        r_lhs1=np.array([b for _a, b in tables.lhs], dtype=i32),
        r_rhs0=np.array([a for a, _b in tables.rhs], dtype=i32),
        r_rhs1=np.array([b for _a, b in tables.rhs], dtype=i32),
        r_reversal=np.array(tables.reversal, dtype=i32), r_weight=np.array(weights, dtype=np.float64),
        cand_start=np.array(s1, dtype=i32), cand_count=np.array(n1, dtype=i32),
        rev_start=np.array([s + offset for s in s2], dtype=i32), rev_count=np.array(n2, dtype=i32),
        cand_rule=np.array(rule1 + rule2, dtype=i32), cand_side=np.array(side1 + side2, dtype=i32),
        cand_cum=np.array(cum1 + cum2, dtype=np.float64),
        cand_total=np.array(tot1, dtype=np.float64), rev_total=np.array(tot2, dtype=np.float64),
        lab_rule_start=np.array(lab_rule_start, dtype=i32),
        lab_rules=np.array(lab_rules if lab_rules else [0], dtype=i32),
    )


def _target_edges(rs: RuleSet) -> list[tuple[int, int]]:
    index = {n: i for i, n in enumerate(rs.target.nodes)}
    return [(index[u], index[v]) for u, v in rs.target.edges]


#: Shapes seen by this process, interned once (the sizes checked are the targets' only).
_SHAPES = Canon()


def tree_canonical(nodes: Sequence[int], edges: Sequence[tuple[int, int]]) -> int:
    """The canonical id of an unlabelled tree (AHU rooted at its centre(s), ggc.model.canon).

    Two trees get the same id exactly when they are isomorphic. A graph that is not a tree
    (wrong edge count or disconnected) gets -1, which no tree has.
    """
    n = len(nodes)
    if n == 0 or len(edges) != n - 1:
        return -1
    index = {v: i for i, v in enumerate(nodes)}
    adj: list[list[int]] = [[] for _ in range(n)]
    for u, v in edges:
        adj[index[u]].append(index[v])
        adj[index[v]].append(index[u])
    seen = [False] * n
    seen[0] = True
    todo = [0]
    for x in todo:
        for y in adj[x]:
            if not seen[y]:
                seen[y] = True
                todo.append(y)
    if len(todo) != n:
        return -1
    return _SHAPES.shape(adj)


def is_target_shape(model: SimModel, members: Sequence[int], edges: Sequence[tuple[int, int]]) -> bool:
    """Whether a component (its modules and edges) is isomorphic to the model's target."""
    if len(members) != model.target_size:
        return False
    return tree_canonical(members, edges) == model.target_canonical
