"""The physical reading of a component whose edges carry docking ports (docs/semantics.md §1).

A module has four ports ``N E S W`` in its own frame, clockwise (:data:`ggc.ports.PORTS`; a
port's code is its index). An edge joins port ``p`` of module u to port ``q`` of module v.
Put u on a cell of the square lattice turned by ``r`` quarter turns: its port p faces the
world direction ``d = (r + p) % 4``, v sits on the neighbouring cell in direction d, and v is
turned so that its port q faces back, ``(r_v + q) % 4 == (d + 2) % 4``. The ports of a tree
therefore fix where every module sits, up to moving and turning the whole component, so a
component is physically possible only when

* no module uses one port for two edges, and
* no two modules land on one cell (the component would overlap itself: a collision).

A component is a *port-respecting subtree* of a target whose edges carry ports when some map
of its modules to the target's modules takes every edge, with its two ports, to a target edge
with the same ports. Ports fix the map once the image of one module is chosen, so the search
tries each target module in turn.

Trees are given as adjacency lists with a parallel list of ports: ``ports[u][i]`` is the port of
u on its edge to ``adj[u][i]``.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["STEP", "PortIndex", "physical_problem", "lattice_cells", "port_index", "port_embedding"]

#: The cell one step away in each world direction N, E, S, W (y grows northwards).
STEP: tuple[tuple[int, int], ...] = ((0, 1), (1, 0), (0, -1), (-1, 0))

Adjacency = Sequence[Sequence[int]]
#: Per module: its port -> every (neighbour, the neighbour's port) on an edge at that port.
PortIndex = list[dict[int, list[tuple[int, int]]]]


def port_index(adj: Adjacency, ports: Adjacency) -> PortIndex:
    """Per module, the edges at each of its ports (more than one: the port is used twice)."""
    out: PortIndex = [{} for _ in adj]
    for u, nbrs in enumerate(adj):
        for i, v in enumerate(nbrs):
            out[u].setdefault(ports[u][i], []).append((v, ports[v][list(adj[v]).index(u)]))
    return out


def lattice_cells(adj: Adjacency, ports: Adjacency) -> list[tuple[int, int]]:
    """The cell of every module when module 0 sits at (0, 0) facing north (see the module
    docstring); modules of an edge without ports (code < 0) are not placed and keep (0, 0)."""
    n = len(adj)
    cell = [(0, 0)] * n
    turn = [0] * n
    seen = [False] * n
    if n:
        seen[0] = True
    order = [0] if n else []
    for u in order:
        for i, v in enumerate(adj[u]):
            if seen[v]:
                continue
            seen[v] = True
            order.append(v)
            p, q = ports[u][i], ports[v][list(adj[v]).index(u)]
            if p < 0 or q < 0:
                continue
            d = (turn[u] + p) % 4
            cell[v] = (cell[u][0] + STEP[d][0], cell[u][1] + STEP[d][1])
            turn[v] = (d + 2 - q) % 4
    return cell


def physical_problem(adj: Adjacency, ports: Adjacency) -> str | None:
    """Why a component with ported edges cannot exist on the lattice (None: it can): a port
    used for two edges, or two modules on one cell."""
    for mine in map(list, ports):
        for p in set(mine):
            if p >= 0 and mine.count(p) > 1:
                return "uses one port of a module for two edges"
    cells = lattice_cells(adj, ports)
    if len(set(cells)) < len(cells):
        return "overlaps itself on the lattice (two modules on one cell)"
    return None


def port_embedding(adj: Adjacency, ports: Adjacency, target: PortIndex) -> list[int] | None:
    """A map of the component's modules to target modules that keeps every edge and its ports
    and is one-to-one (None: there is none). ``target`` is :func:`port_index` of the target."""
    n = len(adj)
    if n > len(target):
        return None
    if n == 1:
        return [0]
    for start in range(len(target)):
        got = _walk(adj, ports, target, start)
        if got is not None:
            return got
    return None


def _walk(adj: Adjacency, ports: Adjacency, target: PortIndex, start: int) -> list[int] | None:
    """The port-respecting map that sends module 0 to ``start``, if there is one. When the
    target uses a port twice the map is not forced; then every choice is tried."""
    n = len(adj)
    image = [-1] * n
    used: set[int] = set()
    # Depth-first over (module, its image) with explicit choice points.
    edges: list[tuple[int, int, int, int]] = []  # (u, v, port of u, port of v) in BFS order
    order = [0]
    seen = [False] * n
    seen[0] = True
    for u in order:
        for i, v in enumerate(adj[u]):
            if not seen[v]:
                seen[v] = True
                order.append(v)
                edges.append((u, v, ports[u][i], ports[v][list(adj[v]).index(u)]))
    image[0] = start
    used.add(start)
    choice = [0] * len(edges)
    k = 0
    while 0 <= k < len(edges):
        u, v, p, q = edges[k]
        options = [y for y, yq in target[image[u]].get(p, ()) if yq == q]
        placed = False
        while choice[k] < len(options):
            y = options[choice[k]]
            choice[k] += 1
            if y not in used:
                image[v] = y
                used.add(y)
                placed = True
                break
        if placed:
            k += 1
            continue
        # Back up: undo the previous edge's choice and try its next option.
        choice[k] = 0
        k -= 1
        if k >= 0:
            pv = edges[k][1]
            used.discard(image[pv])
            image[pv] = -1
    return image if k == len(edges) else None
