"""A rule set's species network (:mod:`ggc.model.species`) as a Kappa (KaSim) model: one
site-less agent per species, one rule per reaction. KaSim divides a rule with two equal agents
by its automorphisms, which matches BNGL's and the simulators' 1/2 on ``S + S``.
"""

from __future__ import annotations

from ggc.emit._header import comment, generator
from ggc.emit.bngl import number
from ggc.model.species import Network

__all__ = ["convert"]


def convert(net: Network, *, source: str | None = None, t_end: float = 100.0) -> str:
    """The Kappa text of ``net``; the simulation stops at time ``t_end``."""
    rs = net.ruleset
    out = comment([f"Counter abstraction of '{rs.target.name}' written by {generator()}"
                   + (f" from {source}" if source else "")], "//")
    for k in range(len(net.species)):
        out.append(f"%agent: S{k}()")
    for r in rs.rules:
        out.append(f"%var: 'k{r.id}' {number(float(r.weight))}")
    for i, rx in enumerate(net.reactions):
        lhs = [f"S{k}()" for k in rx.reactants]
        rhs = [f"S{k}()" for k in rx.products]
        width = max(len(lhs), len(rhs))
        lhs += ["."] * (width - len(lhs))
        rhs += ["."] * (width - len(rhs))
        rate = f"'k{rx.rule_id}'" if rx.multiplicity == 1.0 else f"'k{rx.rule_id}' * {number(rx.multiplicity)}"
        out.append(f"'R{i + 1}' {', '.join(lhs)} -> {', '.join(rhs)} @ {rate}")
    out.append(f"%init: {net.modules} S{net.free}()")
    if net.complete:
        out.append("%obs: 'Complete' " + " + ".join(f"|S{k}()|" for k in net.complete))
    out.append(f"%mod: [T] > {number(t_end)} do $STOP;")
    return "\n".join(out) + "\n"
