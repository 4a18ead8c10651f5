"""The rule IR shared by every part of ggc: the compiler writes it, the verifier, simulators,
firmware emitter and analyser read it. All values are frozen and hashable.

A rule is a binary graph-grammar rule on induced subgraphs (docs/semantics.md §2)::

    construct     X   Y  =>  X' - Y'    (two modules of different components; adds the edge)
    destroy       X - Y  =>  X'   Y'    (an edge; removes it)
    communicate   X - Y  =>  X' - Y'    (an edge; changes labels only)

``lhs[0]``/``rhs[0]`` belong to the same module, as do ``lhs[1]``/``rhs[1]``. A rule and its
mirror (both sides swapped) are the same relation on module pairs.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from ggc.diagnostics import Span

__all__ = [
    "FREE_LABEL",
    "RuleKind",
    "Step",
    "Provenance",
    "Rule",
    "Target",
    "RuleSet",
]

#: The label of a free module (docs/semantics.md §1).
FREE_LABEL = "A"


class RuleKind(str, enum.Enum):
    CONSTRUCT = "construct"
    DESTROY = "destroy"
    COMMUNICATE = "communicate"

    # A member is its value as a string; hashing it as one keeps dict look-ups in C.
    __hash__ = str.__hash__

    @property
    def connected(self) -> tuple[bool, bool]:
        """The (lhs_connected, rhs_connected) flags this kind requires."""
        return _KIND_FLAGS[self]

    @staticmethod
    def of(lhs_connected: bool, rhs_connected: bool) -> RuleKind | None:
        """The kind with these connection flags (None: ``X Y => X' Y'``, which is no kind)."""
        for kind, flags in _KIND_FLAGS.items():
            if flags == (lhs_connected, rhs_connected):
                return kind
        return None


_KIND_FLAGS = {
    RuleKind.CONSTRUCT: (False, True),
    RuleKind.DESTROY: (True, False),
    RuleKind.COMMUNICATE: (True, True),
}


class Step(str, enum.Enum):
    """Which step of RSGP produced a rule (docs/semantics.md §3), or that it came from elsewhere."""

    CONSTRUCT = "construct"  # attaching a child along a target edge
    WALK_BACK = "walk-back"  # moving the growth point back towards a branch node
    REVERSAL = "reversal"  # the exact reversal of a forward rule
    GIVEN = "given"  # read from a rules.json that records no provenance

    __hash__ = str.__hash__


@dataclass(frozen=True, slots=True)
class Provenance:
    """What produced a rule: the RSGP step, the target edge it concerns (module names, in the
    order of the rule's sides) and where that edge is written in the source."""

    step: Step
    edge: tuple[str, str] | None = None
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class Rule:
    """One graph-grammar rule. ``id`` is 1-based and unique within its rule set."""

    id: int
    kind: RuleKind
    lhs: tuple[str, str]
    rhs: tuple[str, str]
    weight: float | int
    reverse_of: int | None = None
    irreversible: bool = False
    #: Docking ports of the two modules (same order as the sides), when the target names them;
    #: meaningful for rules that connect or disconnect.
    ports: tuple[str | None, str | None] = (None, None)
    provenance: Provenance = field(default_factory=lambda: Provenance(Step.GIVEN))

    @property
    def lhs_connected(self) -> bool:
        return self.kind.connected[0]

    @property
    def rhs_connected(self) -> bool:
        return self.kind.connected[1]

    @property
    def is_forward(self) -> bool:
        """Forward rules propel assembly: every rule that is not a reversal."""
        return self.reverse_of is None

    def __str__(self) -> str:
        left = f"{self.lhs[0]} {'-' if self.lhs_connected else ' '} {self.lhs[1]}"
        right = f"{self.rhs[0]} {'-' if self.rhs_connected else ' '} {self.rhs[1]}"
        return f"r{self.id} [{self.kind.value}] {left} => {right}"


@dataclass(frozen=True, slots=True)
class Target:
    """The target tree a rule set assembles, as recorded in rules.json, and where the source
    writes it.

    The spans are known for a target compiled from a .gg file and empty for one read from a
    rules.json (which does not record them). They say where things are, not what the target
    is: they take no part in equality or hashing, so the same tree compares equal however it
    was read.
    """

    name: str
    nodes: tuple[str, ...]
    edges: tuple[tuple[str, str], ...]
    #: Per edge (same order), the docking ports (of edges[i][0], of edges[i][1]) or None.
    edge_ports: tuple[tuple[str | None, str | None], ...] = ()
    #: Per node (same order), its label once the target is complete (None: not recorded).
    final_labels: tuple[str, ...] | None = None
    #: The target's definition in the source (None: not known).
    span: Span | None = field(default=None, compare=False, repr=False)
    #: Per node (same order), where it is first mentioned; () when not known.
    node_spans: tuple[Span, ...] = field(default=(), compare=False, repr=False)
    #: Per edge (same order), where it is written; () when not known.
    edge_spans: tuple[Span, ...] = field(default=(), compare=False, repr=False)
    #: Per edge (same order, like ``edge_ports``), where each end's port annotation is written
    #: (None: that end has none); () when no port is annotated or the places are not known.
    port_spans: tuple[tuple[Span | None, Span | None], ...] = field(default=(), compare=False,
                                                                    repr=False)

    def adjacency(self) -> dict[str, list[str]]:
        adj: dict[str, list[str]] = {n: [] for n in self.nodes}
        for u, v in self.edges:
            adj[u].append(v)
            adj[v].append(u)
        return adj

    @property
    def size(self) -> int:
        return len(self.nodes)


@dataclass(frozen=True, slots=True)
class RuleSet:
    """A target and the rules that assemble it.

    ``settings`` keeps what the source asked for (``frr``, ``modules``, ``start``) so that
    verify and simulate can default to it; ``meta`` is free-form, sorted key/value text pairs.
    """

    target: Target
    rules: tuple[Rule, ...]
    free_label: str = FREE_LABEL
    frr: float | int = 1
    modules: int | None = None
    start: str | None = None
    meta: tuple[tuple[str, str], ...] = ()

    def rule(self, rule_id: int) -> Rule:
        r = self.rules[rule_id - 1] if 0 < rule_id <= len(self.rules) else None
        if r is not None and r.id == rule_id:
            return r
        for r in self.rules:
            if r.id == rule_id:
                return r
        raise KeyError(rule_id)

    @property
    def forward_rules(self) -> tuple[Rule, ...]:
        """Rules that are not reversals, in id order (for RSGP output: the growth order)."""
        return tuple(r for r in self.rules if r.reverse_of is None)

    @property
    def reversal_rules(self) -> tuple[Rule, ...]:
        return tuple(r for r in self.rules if r.reverse_of is not None)

    @property
    def labels(self) -> tuple[str, ...]:
        """Every label the rules mention, the free label first, then in order of appearance."""
        seen: dict[str, None] = {self.free_label: None}
        for r in self.rules:
            for lab in r.lhs + r.rhs:
                seen.setdefault(lab, None)
        return tuple(seen)

    @property
    def final_rule(self) -> Rule | None:
        """The rule marked irreversible (None if there is not exactly one)."""
        finals = [r for r in self.rules if r.irreversible]
        return finals[0] if len(finals) == 1 else None

    def reweighed(self, frr: float | int) -> RuleSet:
        """The same rules with FRR = ``frr``: forward rules weigh ``frr``, reversals 1."""
        rules = tuple(replace(r, weight=frr if r.reverse_of is None else 1) for r in self.rules)
        return replace(self, rules=rules, frr=frr)

    def with_edge_ports(self, ports: Mapping[tuple[str, str], tuple[str | None, str | None]]) -> RuleSet:
        """The same rules with docking ports from a layout: ``ports[(u, v)]`` is (port of u,
        port of v) for every target edge, both ways round. Each rule takes the ports of the
        target edge its provenance names (a rule without one keeps its own)."""
        t = self.target
        edge_ports = tuple(ports[e] for e in t.edges)
        rules = []
        for r in self.rules:
            edge = r.provenance.edge
            rules.append(replace(r, ports=ports[edge]) if edge is not None and edge in ports else r)
        return replace(self, target=replace(t, edge_ports=edge_ports), rules=tuple(rules))

    def without_reversals(self) -> RuleSet:
        """The forward-only variant (reversals dropped, as in Klavins et al.'s grammars)."""
        kept = [r for r in self.rules if r.reverse_of is None]
        renumber = {r.id: i + 1 for i, r in enumerate(kept)}
        rules = tuple(replace(r, id=renumber[r.id]) for r in kept)
        return replace(self, rules=rules, meta=self.meta + (("variant", "forward-only"),))
