"""A rule set's species network (:mod:`ggc.model.species`) as a BioNetGen (BNGL) model: plain
molecule types (one per species), one reaction per line, the N free modules as seed species,
and a short SSA run to start from.
"""

from __future__ import annotations

from ggc.emit._header import comment, generator
from ggc.model.species import Network, Species

__all__ = ["convert", "number"]


def number(x: float) -> str:
    """A rate constant or multiplicity as BNGL and Kappa write it (whole numbers without a
    fraction)."""
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def _describe(sp: Species) -> str:
    return " ".join(sp.labels[:6]) + (" ..." if sp.size > 6 else "")


def convert(net: Network, *, source: str | None = None, t_end: float = 100.0) -> str:
    """The BNGL text of ``net``; the simulation it ends with runs to time ``t_end``."""
    rs, n_modules = net.ruleset, net.modules
    out = comment([f"Counter abstraction of '{rs.target.name}' written by {generator()}"
                   + (f" from {source}" if source else ""),
                   f"{len(net.species)} species, {len(net.reactions)} reactions, N = {n_modules}."], "#")
    out += ["begin model", "begin parameters"]
    for r in rs.rules:
        out.append(f"  k{r.id} {number(float(r.weight))}  # {r}")
    out.append("end parameters")
    out.append("begin molecule types")
    for k, sp in enumerate(net.species):
        out.append(f"  S{k}()  # size {sp.size}: {_describe(sp)}")
    out.append("end molecule types")
    out.append("begin seed species")
    out.append(f"  S{net.free}() {n_modules}")
    out.append("end seed species")
    out.append("begin observables")
    out.append(f"  Molecules Free S{net.free}()")
    if net.complete:
        out.append("  Molecules Complete " + " ".join(f"S{k}()" for k in net.complete))
    out.append("end observables")
    out.append("begin reaction rules")
    for i, rx in enumerate(net.reactions):
        lhs = " + ".join(f"S{k}()" for k in rx.reactants)
        rhs = " + ".join(f"S{k}()" for k in rx.products)
        rate = f"k{rx.rule_id}" if rx.multiplicity == 1.0 else f"k{rx.rule_id}*{number(rx.multiplicity)}"
        out.append(f"  R{i + 1}: {lhs} -> {rhs} {rate}")
    out.append("end reaction rules")
    out.append("end model")
    out.append("")
    out.append("generate_network({overwrite=>1})")
    out.append(f'simulate({{method=>"ssa",t_end=>{number(t_end)},n_steps=>100}})')
    return "\n".join(out) + "\n"
