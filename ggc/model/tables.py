"""The one compilation of a rule set into per-label rule tables.

Labels are interned to ints in the order of :attr:`RuleSet.labels`, so the free label is 0.
A rule is a relation on module pairs (docs/semantics.md §2): a module whose label is ``lhs[side]``
may take part in it as that side, whatever its partner's side. :class:`RuleTables` lists, for
every label, each (rule, side) its module may play — in rule order, side 0 before side 1,
which is the order of the thesis scheduler's candidate list (docs/semantics.md §4: "each side
counts") — with the partner's label and the two new labels. Every client derives its view from
these rows: the component types' transition keys, the simulators' arrays, the analyser's
weighted transitions, the firmware's tables and the kinematic engine's docking tables.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["FREE_CODE", "Side", "RuleTables", "rule_tables"]

#: The code of the free label.
FREE_CODE = 0


@dataclass(frozen=True, slots=True)
class Side:
    """Rule ``rule`` (its position in the rule set) played by a module labelled ``own`` as
    side ``side`` of the left-hand side: its partner is labelled ``partner``; afterwards the
    module is labelled ``new_own`` and its partner ``new_partner``."""

    rule: int
    side: int
    kind: RuleKind
    own: int
    partner: int
    new_own: int
    new_partner: int

    @property
    def keeps_edge(self) -> bool:
        """Whether the two modules are connected after the rule (construct, communicate)."""
        return self.kind is not RuleKind.DESTROY


@dataclass(frozen=True, slots=True)
class RuleTables:
    """A rule set with interned labels: per-rule columns (index = position in
    ``RuleSet.rules``) and per-label rows of :class:`Side`."""

    #: Label names; the index of a name is its code, and the free label's code is 0.
    labels: tuple[str, ...]
    rule_ids: tuple[int, ...]
    kinds: tuple[RuleKind, ...]
    lhs: tuple[tuple[int, int], ...]
    rhs: tuple[tuple[int, int], ...]
    weights: tuple[float | int, ...]
    #: Whether each rule is a reversal (``reverse_of`` set); the others are forward rules.
    reversal: tuple[bool, ...]
    irreversible: tuple[bool, ...]
    #: Per label: every (rule, side) a module with that label may play, in rule order, side 0
    #: before side 1 (a rule ``A A => …`` is listed twice for ``A``).
    sides: tuple[tuple[Side, ...], ...]
    codes: dict[str, int] = field(compare=False, repr=False)

    @property
    def n_labels(self) -> int:
        return len(self.labels)

    @property
    def n_rules(self) -> int:
        return len(self.rule_ids)

    def code(self, label: str) -> int:
        """The code of a label name (KeyError: no rule mentions it)."""
        return self.codes[label]

    def all_sides(self) -> Iterator[Side]:
        """Every row, label by label."""
        for rows in self.sides:
            yield from rows

    def by_pair(self, construct: bool) -> dict[tuple[int, int], tuple[Side, ...]]:
        """The rows of construct rules (``construct``) or of edge rules (destroy and
        communicate), keyed by (own label, partner label), each key's rows in row order."""
        out: dict[tuple[int, int], list[Side]] = {}
        for s in self.all_sides():
            if (s.kind is RuleKind.CONSTRUCT) is construct:
                out.setdefault((s.own, s.partner), []).append(s)
        return {k: tuple(v) for k, v in out.items()}


def rule_tables(rs: RuleSet) -> RuleTables:
    """Compile ``rs`` into :class:`RuleTables` (deterministic: label order, rule order)."""
    labels = rs.labels
    codes = {lab: i for i, lab in enumerate(labels)}
    rules = rs.rules
    lhs = tuple((codes[r.lhs[0]], codes[r.lhs[1]]) for r in rules)
    rhs = tuple((codes[r.rhs[0]], codes[r.rhs[1]]) for r in rules)
    rows: list[list[Side]] = [[] for _ in labels]
    for i, r in enumerate(rules):
        for side in (0, 1):
            other = 1 - side
            rows[lhs[i][side]].append(Side(i, side, r.kind, lhs[i][side], lhs[i][other],
                                           rhs[i][side], rhs[i][other]))
    return RuleTables(
        labels=labels, rule_ids=tuple(r.id for r in rules), kinds=tuple(r.kind for r in rules),
        lhs=lhs, rhs=rhs, weights=tuple(r.weight for r in rules),
        reversal=tuple(r.reverse_of is not None for r in rules),
        irreversible=tuple(r.irreversible for r in rules),
        sides=tuple(tuple(x) for x in rows), codes=codes)
