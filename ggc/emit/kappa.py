"""A rule set as a Kappa (KaSim 4) model.

The site graph of :mod:`ggc.emit._sites`: one agent type ``M`` with the label as the internal
state ``l`` and the docking ports as sites, one Kappa rule per ggc rule, N free modules to start
from, the observable ``'Complete'`` counting complete targets (the target as a pattern of bonds,
labels immaterial as docs/semantics.md §4.1 says), and a stop at the first one, which adds the
plot line that records its time. A construction's rate applies to module pairs in different
components only (``@ k {0}``: the ``ssa`` engine's null event within a component).
:mod:`ggc.emit.kappa_counters` writes the counter abstraction instead.
"""

from __future__ import annotations

from ggc.emit._header import comment, generator
from ggc.emit._sites import SiteGraph, site_graph, target_bonds
from ggc.emit.bngl import number
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["convert"]


def _agent(g: SiteGraph, label: str | None, bonds: dict[str, str]) -> str:
    parts = [] if label is None else [f"l{{{g.names[label]}}}"]
    parts += [f"{site}[{bond}]" for site, bond in bonds.items()]
    return f"M({', '.join(parts)})"


def _target_pattern(g: SiteGraph) -> str:
    """The complete target as a Kappa pattern: one agent per module, one bond per edge."""
    return ", ".join(_agent(g, None, b) for b in target_bonds(g))


def convert(rs: RuleSet, *, modules: int, source: str | None = None) -> str:
    """The Kappa text of the site graph of ``rs`` with ``modules`` free modules to start from and
    a stop at the first complete target (GgcError ``no-provenance`` if a rule does not name its
    target edge)."""
    g = site_graph(rs)
    n = modules
    out = comment([f"Site graph of '{rs.target.name}' written by {generator()}" + (f" from {source}" if source else ""),
                   "one agent M per module: its label is the state of l, its docking ports are sites"], "//")
    states = " ".join(g.names[lab] for lab in g.labels)
    out.append(f"%agent: M(l{{{states}}}, {', '.join(g.sites)})")
    for sr in g.rules:
        out.append(f"%var: 'k{sr.rule.id}' {number(float(sr.rule.weight))}")
    for sr in g.rules:
        r, (s0, s1) = sr.rule, sr.sites
        before = "." if r.kind is RuleKind.CONSTRUCT else "1"
        after = "1" if r.kind is not RuleKind.DESTROY else "."
        lhs = f"{_agent(g, r.lhs[0], {s0: before})}, {_agent(g, r.lhs[1], {s1: before})}"
        rhs = f"{_agent(g, r.rhs[0], {s0: after})}, {_agent(g, r.rhs[1], {s1: after})}"
        rate = f"'k{r.id}'" + (" / 2" if sr.equal_labels else "")
        if r.kind is RuleKind.CONSTRUCT:
            rate += " {0}"
        out.append(f"'r{r.id}' {lhs} -> {rhs} @ {rate}")
    out.append(f"%init: {n} M(l{{{g.names[rs.free_label]}}})")
    out.append(f"%obs: 'Complete' |{_target_pattern(g)}|")
    out.append("%mod: 'Complete' > 0 do $PLOTENTRY; $STOP;")  # the plot's last line is the completion
    return "\n".join(out) + "\n"
