"""Ports and geometry in the verifier (docs/verify.md, "Ports and geometry").

A rule set is *ported* when every rule names the docking ports of both its modules and every
target edge has both its ports (:func:`ggc.model.types.is_ported`; ``ggc compile --layout``
output is). The verifier then reads the target exactly (:func:`verifier_types`): every edge
records the ports of the rule that made it, an edge rule applies only to an edge with its
ports, a component is complete when it is the target with its final labels and ports, and a
component is safe when :func:`component_fault` finds nothing wrong with it:

* no module uses one port for two edges (a construct docked at a port already in use);
* no two modules land on one cell of the square lattice its ports imply (a collision,
  :func:`ggc.model.geometry.lattice_cells`);
* it is a port-respecting subtree of the target (what :func:`ggc.model.geometry.port_embedding`
  decides, with the edges listed once and fewer starts tried).

A rule set that is not ported is read as before: a component is compared as a labelled shape,
complete when its shape is the target's and safe when its shape is a subtree of the target.
:func:`checks` says which reading applies, for the reports.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from ggc.model.geometry import PortIndex, lattice_cells, port_index
from ggc.model.tables import rule_tables
from ggc.model.types import ComponentTypes, is_ported
from ggc.ports import PORTS
from ggc.rules.ir import RuleSet, Target

__all__ = ["Checks", "checks", "verifier_types", "component_fault"]


@dataclass(frozen=True, slots=True)
class Checks:
    """Which readings of the target a verification uses: ``ported`` (port-respecting subtrees,
    no port used twice, no overlap on the lattice, completeness with ports) and
    ``final_labels`` (completeness with the target's final labels); ``why_not`` says why the
    ports are not checked (None when they are)."""

    ported: bool
    final_labels: bool
    why_not: str | None

    def text(self) -> str:
        """One line for the text report."""
        if self.ported:
            labels = " final labels and" if self.final_labels else ""
            return ("ports and geometry: checked (every rule names its ports): port-respecting subtrees "
                    "of the target, no port used twice, no overlap on the lattice; complete means the "
                    f"target with its{labels} ports")
        return (f"ports and geometry: not applicable ({self.why_not}); complete means the target's "
                f"shape")

    def to_json(self) -> dict[str, Any]:
        state = "checked" if self.ported else "not applicable"
        return {"ports": state, "geometry": state, "final_labels": self.final_labels,
                "not_applicable_because": self.why_not}


def _why_not_ported(rs: RuleSet) -> str | None:
    """Why ``rs`` is not ported (None: it is), naming the first rule or edge at fault."""
    missing = [r for r in rs.rules if not all(p in PORTS for p in r.ports)]
    if len(missing) == len(rs.rules):
        return "the rules carry no ports"
    if missing:
        return f"rule r{missing[0].id} names no port on one of its sides"
    t = rs.target
    for i, (u, v) in enumerate(t.edges):
        pair = t.edge_ports[i] if i < len(t.edge_ports) else (None, None)
        if not all(p in PORTS for p in pair):
            return f"the target's edge {u} -- {v} has no ports"
    return None


def verifier_types(rs: RuleSet) -> ComponentTypes:
    """The component types the verifier explores ``rs`` with: the exact reading (ports, final
    labels) when ``rs`` is ported, else the shape reading — unchanged, and as fast as before,
    for rule sets without ports."""
    tables = rule_tables(rs)
    return ComponentTypes(rs, tables, exact=is_ported(rs, tables))


def checks(types: ComponentTypes) -> Checks:
    """Which readings of the target ``types`` uses (see :class:`Checks`)."""
    if types.ported:
        return Checks(True, types.final_labels, None)
    return Checks(False, False, _why_not_ported(types.ruleset) or "the rules' ports are not checked")


def component_fault(types: ComponentTypes, t: int) -> str | None:
    """Why component type ``t`` must never form (None: it may): for a ported rule set, a port
    used twice, a collision on the lattice or a component that is no port-respecting subtree of
    the target, each naming the modules concerned by their labels; otherwise a shape that is no
    subtree of the target. The text completes "the component …"."""
    if not types.ported:
        return None if types.safe[t] else "is not a subtree of the target"
    labels, adj, ports = types.labels[t], types.adj[t], types.ports[t]
    name = types.label
    for u, mine in enumerate(ports):
        for i, p in enumerate(mine):
            j = mine.index(p)
            if j < i:
                return (f"uses port {PORTS[p]} of module {name(labels[u])} for two edges (to "
                        f"{name(labels[adj[u][j]])} and {name(labels[adj[u][i]])})")
    cells = lattice_cells(adj, ports)
    first: dict[tuple[int, int], int] = {}
    for u, c in enumerate(cells):
        v = first.setdefault(c, u)
        if v != u:
            return (f"overlaps itself on the lattice: modules {name(labels[v])} and {name(labels[u])} "
                    f"land on one cell (a collision)")
    if not _embeds(adj, ports, _target_ports(types.ruleset.target)):
        return "is not a port-respecting subtree of the target"
    return None


def _embeds(adj: tuple[tuple[int, ...], ...], ports: tuple[tuple[int, ...], ...], target: PortIndex) -> bool:
    """Whether some one-to-one map of the component's modules to the target's keeps every edge
    and its ports (what :func:`ggc.model.geometry.port_embedding` decides). The component's
    edges are listed once, breadth-first from module 0, and only target modules offering
    module 0's ports are tried as its image: each try is then a forced walk (with choices only
    where the target uses a port twice), so the whole check is about linear in practice."""
    n = len(adj)
    if n > len(target):
        return False
    if n == 1:
        return True
    edges: list[tuple[int, int, int, int]] = []  # (u, v, port of u, port of v), parents first
    seen = [False] * n
    seen[0] = True
    order = [0]
    for u in order:
        for i, v in enumerate(adj[u]):
            if not seen[v]:
                seen[v] = True
                order.append(v)
                edges.append((u, v, ports[u][i], ports[v][adj[v].index(u)]))
    need = [(p, q) for u, _v, p, q in edges if u == 0]
    for start, at in enumerate(target):
        if all(any(yq == q for _y, yq in at.get(p, ())) for p, q in need) and _walk(edges, n, target, start):
            return True
    return False


def _walk(edges: list[tuple[int, int, int, int]], n: int, target: PortIndex, start: int) -> bool:
    """Whether the edges, parents first, map into the target with module 0 on ``start``:
    depth-first over the edges with a choice point wherever the target offers several."""
    image = [-1] * n
    image[0] = start
    used = {start}
    choice = [0] * len(edges)
    k = 0
    while 0 <= k < len(edges):
        u, v, p, q = edges[k]
        options = [y for y, yq in target[image[u]].get(p, ()) if yq == q]
        while choice[k] < len(options) and options[choice[k]] in used:
            choice[k] += 1
        if choice[k] < len(options):
            image[v] = options[choice[k]]
            used.add(image[v])
            choice[k] += 1
            k += 1
            continue
        # No option left here: undo the previous edge's choice and try its next one.
        choice[k] = 0
        k -= 1
        if k >= 0:
            used.discard(image[edges[k][1]])
            image[edges[k][1]] = -1
    return k == len(edges)


@functools.lru_cache(maxsize=8)
def _target_ports(target: Target) -> PortIndex:
    """The target's edges at each port of each module (:func:`ggc.model.geometry.port_index`)."""
    index = {n: i for i, n in enumerate(target.nodes)}
    adj: list[list[int]] = [[] for _ in target.nodes]
    ports: list[list[int]] = [[] for _ in target.nodes]
    for (u, v), (pu, pv) in zip(target.edges, target.edge_ports):
        assert pu is not None and pv is not None  # a ported target has every port
        adj[index[u]].append(index[v])
        adj[index[v]].append(index[u])
        ports[index[u]].append(PORTS.index(pu))
        ports[index[v]].append(PORTS.index(pv))
    return port_index(adj, ports)
