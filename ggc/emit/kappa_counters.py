"""A rule set's species network (:mod:`ggc.model.species`) as a Kappa (KaSim 4) model, the
counter abstraction (``ggc export --kappa --counters``): one site-less agent type per species,
one rule per reaction, the agents a reaction consumes deleted and those it makes created at
positions of their own (KaSim ignores a rule in which an agent changes type at a position).
KaSim counts both orientations of a rule with two equal agents (``S + S``), so the simulators'
1/2 on it is written into the rate (``/ 2``). :mod:`ggc.emit.kappa` writes the site graph instead.
"""

from __future__ import annotations

from ggc.emit._header import comment, generator
from ggc.emit.bngl import number
from ggc.model.species import Network

__all__ = ["convert"]


def convert(net: Network, *, source: str | None = None, t_end: float | None = None) -> str:
    """The Kappa text of the species network ``net``; the simulation stops at the first complete
    target, or at time ``t_end`` when it is given."""
    rs = net.ruleset
    out = comment([f"Counter abstraction of '{rs.target.name}' written by {generator()}"
                   + (f" from {source}" if source else "")], "//")
    for k in range(len(net.species)):
        out.append(f"%agent: S{k}()")
    for r in rs.rules:
        out.append(f"%var: 'k{r.id}' {number(float(r.weight))}")
    for i, rx in enumerate(net.reactions):
        lhs = [f"S{k}()" for k in rx.reactants] + ["."] * len(rx.products)
        rhs = ["."] * len(rx.reactants) + [f"S{k}()" for k in rx.products]
        rate = f"'k{rx.rule_id}'" if rx.multiplicity == 1.0 else f"'k{rx.rule_id}' * {number(rx.multiplicity)}"
        if len(rx.reactants) == 2 and rx.reactants[0] == rx.reactants[1]:
            rate += " / 2"
        out.append(f"'R{i + 1}' {', '.join(lhs)} -> {', '.join(rhs)} @ {rate}")
    out.append(f"%init: {net.modules} S{net.free}()")
    if net.complete:
        complete = " + ".join(f"|S{k}()|" for k in net.complete)
        out.append(f"%obs: 'Complete' {complete}")
        out.append(f"%mod: {complete} > 0 do $PLOTENTRY; $STOP;")  # the plot's last line is the completion
    if t_end is not None:
        out.append(f"%mod: [T] > {number(t_end)} do $STOP;")
    return "\n".join(out) + "\n"
