"""Shared by the layout tests: trees known to embed (grown on the grid) and an independent
counting check."""

from __future__ import annotations

import random

from ggc.layout.grid import STEP
from ggc.layout.model import Annotation, LayoutProblem


def grid_grown_tree(n: int, seed: int) -> tuple[list[str], list[tuple[str, str]]]:
    """A random tree grown cell by cell on the grid: it has a layout by construction."""
    rng = random.Random(seed)
    cells = {(0, 0)}
    pos = [(0, 0)]
    edges: list[tuple[str, str]] = []
    while len(pos) < n:
        i = rng.randrange(len(pos))
        dx, dy = rng.choice(STEP)
        c = (pos[i][0] + dx, pos[i][1] + dy)
        if c in cells:
            continue
        cells.add(c)
        edges.append((f"g{i}", f"g{len(pos)}"))
        pos.append(c)
    return [f"g{i}" for i in range(n)], edges


def problem(names: list[str], edges: list[tuple[str, str]],
            ports: list[tuple[str | None, str | None]] | None = None, rotations: bool = False) -> LayoutProblem:
    index = {n: i for i, n in enumerate(names)}
    notes = []
    for k, pair in enumerate(ports or []):
        for end, port in enumerate(pair):
            if port is not None:
                notes.append(Annotation(index[edges[k][end]], port, k, end))
    return LayoutProblem("t", tuple(names), tuple((index[u], index[v]) for u, v in edges), tuple(notes),
                         rotations)


def modules_at_parity(p: LayoutProblem, centre: int, radius: int) -> int:
    """Modules at tree distance ≤ radius from centre with radius's parity (recomputed here)."""
    adj: dict[int, list[int]] = {i: [] for i in range(p.size)}
    for u, v in p.edges:
        adj[u].append(v)
        adj[v].append(u)
    dist = {centre: 0}
    queue = [centre]
    for x in queue:
        for y in adj[x]:
            if y not in dist:
                dist[y] = dist[x] + 1
                queue.append(y)
    return sum(1 for d in dist.values() if d <= radius and d % 2 == radius % 2)


def cells_at_parity(radius: int) -> int:
    """Grid cells within Manhattan distance radius of (0,0) with radius's parity, by enumeration."""
    return sum(1 for x in range(-radius, radius + 1) for y in range(-radius, radius + 1)
               if abs(x) + abs(y) <= radius and (abs(x) + abs(y)) % 2 == radius % 2)


def brute_force_embeds(p: LayoutProblem, budget: int = 3_000_000) -> bool | None:
    """Whether the bare tree (annotations ignored) has a grid layout, by exhaustive backtracking
    independent of z3 (None: the budget of placements ran out first)."""
    adj: list[list[int]] = [[] for _ in range(p.size)]
    for u, v in p.edges:
        adj[u].append(v)
        adj[v].append(u)
    order = [0]
    parent = {0: -1}
    for x in order:
        for y in adj[x]:
            if y not in parent:
                parent[y] = x
                order.append(y)
    pos: dict[int, tuple[int, int]] = {0: (0, 0)}
    taken = {(0, 0)}
    steps = 0

    def place(i: int) -> bool | None:
        nonlocal steps
        if i == len(order):
            return True
        v = order[i]
        px, py = pos[parent[v]]
        # Symmetry: the whole layout may be turned, so the first edge may point east.
        for dx, dy in (STEP[1:2] if i == 1 else STEP):
            c = (px + dx, py + dy)
            if c in taken:
                continue
            steps += 1
            if steps > budget:
                return None
            pos[v] = c
            taken.add(c)
            r = place(i + 1)
            taken.discard(c)
            if r is None or r:
                return r
        return False

    return place(1) if p.size > 1 else True
