"""A rule set as a BioNetGen (BNGL) model, run by BioNetGen's SSA or by the network-free NFsim.

By default the site graph of :mod:`ggc.emit._sites`: one molecule type ``M`` with the label as
the component ``l`` and the docking ports as components, one BNGL rule per ggc rule, N free
modules as the seed species, the observable ``Complete`` counting complete targets (the target
as a pattern of bonds, labels immaterial as docs/semantics.md §4.1 says), and one ``simulate``
action:

* ``ssa`` (default): BioNetGen's SSA on the network it generates, up to ``t_end``, stopping at
  the first complete target (``stop_if``, with the stopping instant printed as the last line of
  the ``.gdat`` file);
* ``nf``: NFsim up to ``t_end`` (NFsim has no stop condition), with ``-bscb`` so that a
  construction never joins two modules of one complex (docs/semantics.md §2).

A construction's reactant patterns are joined by ``+``: BioNetGen applies it to molecules of
different complexes only, as the ``ssa`` engine's null event within a component requires.

:mod:`ggc.emit.bngl_counters` writes the counter abstraction instead.
"""

from __future__ import annotations

from ggc.emit._header import comment, generator
from ggc.emit._sites import SiteGraph, site_graph, target_bonds
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["METHODS", "action", "convert", "number"]

#: The simulation methods of the action a model ends with.
METHODS = ("ssa", "nf")


def number(x: float) -> str:
    """A rate constant, multiplicity or time as BNGL and Kappa write it (whole numbers without a
    fraction)."""
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def _molecule(g: SiteGraph, label: str | None, bonds: dict[str, str], every_site: bool = False) -> str:
    parts = [] if label is None else [f"l~{g.names[label]}"]
    if every_site:
        parts += list(g.sites)
    else:
        parts += [site + ("" if bond == "." else f"!{bond}") for site, bond in bonds.items()]
    return f"M({','.join(parts)})"


def _target_pattern(g: SiteGraph) -> str:
    return ".".join(_molecule(g, None, b) for b in target_bonds(g))


def action(method: str, t_end: float, n_steps: int, stop: bool = True) -> str:
    """The ``simulate`` action of ``method`` (one of :data:`METHODS`) to ``t_end``; with
    ``stop``, the SSA stops at the first complete target (the observable ``Complete``)."""
    if method == "ssa":
        until = ',stop_if=>"Complete>0.5",print_on_stop=>1' if stop else ""
        return f'simulate({{method=>"ssa",t_end=>{number(t_end)},n_steps=>{n_steps}{until}}})'
    return f'simulate({{method=>"nf",t_end=>{number(t_end)},n_steps=>{n_steps},param=>"-bscb"}})'


def convert(rs: RuleSet, *, modules: int, t_end: float, method: str = "ssa", n_steps: int = 1000,
            source: str | None = None) -> str:
    """The BNGL text of the site graph of ``rs`` with ``modules`` free modules, ending with a
    ``simulate`` action of ``method`` to time ``t_end`` with ``n_steps`` output steps (GgcError
    ``no-provenance`` if a rule does not name its target edge)."""
    g = site_graph(rs)
    out = comment([f"Site graph of '{rs.target.name}' written by {generator()}" + (f" from {source}" if source else ""),
                   "one molecule M per module: its label is the state of l, its docking ports are components",
                   f"{len(g.rules)} rules, N = {modules}."], "#")
    out += ["begin model", "begin parameters"]
    for sr in g.rules:
        out.append(f"  k{sr.rule.id} {number(float(sr.rule.weight))}  # {sr.rule}")
    out += ["end parameters", "begin molecule types"]
    states = "".join(f"~{g.names[lab]}" for lab in g.labels)
    out.append(f"  M(l{states},{','.join(g.sites)})")
    out += ["end molecule types", "begin seed species"]
    out.append(f"  {_molecule(g, rs.free_label, {}, every_site=True)} {modules}")
    out += ["end seed species", "begin observables"]
    out.append(f"  Molecules Free {_molecule(g, rs.free_label, {})}")
    out.append(f"  Species Complete {_target_pattern(g)}")
    out += ["end observables", "begin reaction rules"]
    for sr in g.rules:
        r, (s0, s1) = sr.rule, sr.sites
        before = "." if r.kind is RuleKind.CONSTRUCT else "1"
        after = "1" if r.kind is not RuleKind.DESTROY else "."
        join_before = " + " if before == "." else "."
        join_after = " + " if after == "." else "."
        lhs = join_before.join((_molecule(g, r.lhs[0], {s0: before}), _molecule(g, r.lhs[1], {s1: before})))
        rhs = join_after.join((_molecule(g, r.rhs[0], {s0: after}), _molecule(g, r.rhs[1], {s1: after})))
        rate = f"0.5*k{r.id}" if sr.equal_labels else f"k{r.id}"
        out.append(f"  r{r.id}: {lhs} -> {rhs} {rate}")
    out += ["end reaction rules", "end model", "", action(method, t_end, n_steps)]
    return "\n".join(out) + "\n"
