"""A rule set as a *site graph*, the model the Kappa and BNGL writers (:mod:`ggc.emit.kappa`,
:mod:`ggc.emit.bngl`) write by default: one agent (molecule) type ``M`` for the module, its label
as the internal state ``l``, its docking ports as sites, and a docked pair of ports as a bond, so
that the tool simulates the modules themselves rather than a list of precomputed structures.

Sites (a choice of these exports): every agent has the four ports ``N E S W`` of
docs/semantics.md §1. A target edge whose ends name their ports (docs/semantics.md §3.4) bonds
those ports; an end without a port bonds a site ``b1``, ``b2``, … instead, the module's first,
second, … port-less edge in the target's order, so a module has as many extra sites as its
most port-less edges (the well-mixed model has no geometry and no degree limit: ports only name
the bond). Each rule acts on the edge its provenance names (docs/semantics.md §3.3): a
construction bonds that edge's two sites, a destruction breaks the bond, a communication
relabels both ends of it.

The rates are those of the ``ssa`` engine (docs/semantics.md §4.2): a construction fires at the
rule's weight per matching pair of modules in *different* components (a pair in the same
component is the engine's null event), an edge rule at the weight per matching bond. A
construction between two equal labels matches every unordered module pair twice, once per
orientation, where the engine counts it once, so its rate constant is halved
(:attr:`SiteRule.equal_labels`): KaSim counts every embedding of a left-hand side, and
BioNetGen's and NFsim's symmetry factor on two equal reactant patterns is undone by the two
ways the products map onto them (measured on the snake, whose seed pairs ``b1`` with ``b1``: a
mean completion time of 2.27 and 2.1 against the exact 1.45 without the halving; and on a chain
docked E to W, 0.62 against 0.75).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import NO_PROVENANCE
from ggc.ports import PORTS
from ggc.rules.ir import Rule, RuleKind, RuleSet

__all__ = ["SiteGraph", "SiteRule", "site_graph", "target_bonds"]


@dataclass(frozen=True, slots=True)
class SiteRule:
    """A rule with the sites of the bond it makes, breaks or talks over (side 0's, side 1's)."""

    rule: Rule
    sites: tuple[str, str]

    @property
    def equal_labels(self) -> bool:
        """A construction between two equal labels: matched twice per module pair."""
        r = self.rule
        return r.kind is RuleKind.CONSTRUCT and r.lhs[0] == r.lhs[1]


@dataclass(frozen=True, slots=True)
class SiteGraph:
    """The agent's sites, every label with its state name (the free label first), the rules
    with their sites, and the target's edges with their sites (a pattern of the complete
    target)."""

    ruleset: RuleSet
    sites: tuple[str, ...]
    labels: tuple[str, ...]
    names: Mapping[str, str]
    rules: tuple[SiteRule, ...]
    target_sites: tuple[tuple[str, str], ...]


def _names(labels: list[str]) -> dict[str, str]:
    """State names the tools accept (a letter, then letters, digits and ``_``), one per label:
    ``l1_hip:2`` is ``l1_hip_2``; a name already taken gets a suffix."""
    out: dict[str, str] = {}
    taken: set[str] = set()
    for lab in labels:
        base = re.sub(r"[^A-Za-z0-9_]", "_", lab)
        if not base[:1].isalpha():
            base = "x" + base
        name, k = base, 1
        while name in taken:
            k += 1
            name = f"{base}_{k}"
        taken.add(name)
        out[lab] = name
    return out


def site_graph(rs: RuleSet) -> SiteGraph:
    """The site graph of ``rs`` (GgcError ``no-provenance`` if a rule does not name its target
    edge, as rules.json files written by other programs may not)."""
    t = rs.target
    ports = t.edge_ports or tuple((None, None) for _ in t.edges)
    count: dict[str, int] = {v: 0 for v in t.nodes}
    target_sites: list[tuple[str, str]] = []
    by_edge: dict[tuple[str, str], tuple[str, str]] = {}
    for (u, v), named in zip(t.edges, ports, strict=True):
        ends = []
        for node, port in ((u, named[0]), (v, named[1])):
            if port is None:
                count[node] += 1
                port = f"b{count[node]}"
            ends.append(port)
        target_sites.append((ends[0], ends[1]))
        by_edge[(u, v)] = (ends[0], ends[1])
        by_edge[(v, u)] = (ends[1], ends[0])
    extra = max(count.values(), default=0)
    rules = []
    for r in rs.rules:
        edge = r.provenance.edge
        if edge is None or edge not in by_edge:
            raise GgcError(Diagnostic(
                f"rule {r.id} does not name the target edge it acts on; the site-graph export "
                "needs it to bond the right ports", NO_PROVENANCE,
                hint="export the counter abstraction with --counters, or compile the rule set with ggc"))
        rules.append(SiteRule(r, by_edge[edge]))
    labels = list(dict.fromkeys([rs.free_label] + [lab for r in rs.rules for lab in (*r.lhs, *r.rhs)]))
    return SiteGraph(rs, tuple(PORTS) + tuple(f"b{k}" for k in range(1, extra + 1)), tuple(labels),
                     _names(labels), tuple(rules), tuple(target_sites))


def target_bonds(g: SiteGraph) -> list[dict[str, str]]:
    """The complete target's bonds, per module in target order: site → bond number (the k-th
    target edge is bond k), for the writers' patterns of a complete target."""
    nodes = g.ruleset.target.nodes
    bonds: list[dict[str, str]] = [{} for _ in nodes]
    for k, ((u, v), (su, sv)) in enumerate(zip(g.ruleset.target.edges, g.target_sites, strict=True), 1):
        bonds[nodes.index(u)][su] = str(k)
        bonds[nodes.index(v)][sv] = str(k)
    return bonds
