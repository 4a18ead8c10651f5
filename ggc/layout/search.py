"""A fast constructive search for a first layout, tried before z3.

z3 finds layouts of bushy trees quickly but can take minutes on long thin ones (a 100-module
chain timed out at 60 s: its CDCL search keeps curling the chain into itself), which a
depth-first placement lays out at once. So :func:`greedy_layout` places the tree depth first,
each module's children largest subtree first, trying for each edge the direction that continues
straight first, with backtracking under a budget of placements and a few seeded restarts. It
honours port annotations only in the form every module facing north can (a port fixes the
direction of its edge); when the problem has anything else (orientations fixed to other than
N) it does not try. Its answer is checked by :func:`ggc.layout.validate.validate` like any other;
when it fails, z3 decides.
"""

from __future__ import annotations

import random
import sys

from ggc.layout.grid import STEP
from ggc.layout.model import Layout, LayoutProblem, Placement
from ggc.ports import PORTS

__all__ = ["greedy_layout"]


def greedy_layout(problem: LayoutProblem, budget: int = 200_000, restarts: int = 4) -> Layout | None:
    """A layout with every module facing north, or None (not found within the budget)."""
    n = problem.size
    if any(a.edge is None and a.value != "N" for a in problem.annotations):
        return None
    # Required direction (from u to v) of each annotated edge; conflicting ends: give up.
    need: dict[int, int] = {}
    for a in problem.annotations:
        if a.edge is None:
            continue
        d = PORTS.index(a.value) if a.end == 0 else (PORTS.index(a.value) + 2) % 4
        if need.setdefault(a.edge, d) != d:
            return None
    adj = problem.adjacency()
    # Subtree sizes for the child order (rooted at 0).
    parent = [-1] * n
    order = [0]
    seen = [False] * n
    seen[0] = True
    for x in order:
        for y, _ in adj[x]:
            if not seen[y]:
                seen[y] = True
                parent[y] = x
                order.append(y)
    size = [1] * n
    for v in reversed(order[1:]):
        size[parent[v]] += size[v]
    children: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for v in range(n):
        for y, k in adj[v]:
            if parent[y] == v:
                children[v].append((y, k))
        children[v].sort(key=lambda c: -size[c[0]])
    # The placement sequence: depth first, largest subtree first.
    seq: list[tuple[int, int, int]] = []  # (module, parent, edge)
    stack = [(0, -1, -1)]
    while stack:
        v, p, k = stack.pop()
        seq.append((v, p, k))
        for y, e in reversed(children[v]):
            stack.append((y, v, e))
    limit = sys.getrecursionlimit()
    if len(seq) + 100 > limit:
        sys.setrecursionlimit(len(seq) + 1000)
    try:
        for attempt in range(restarts):
            found = _search(problem, seq, need, budget, random.Random(attempt) if attempt else None)
            if found is not None:
                return found
    finally:
        sys.setrecursionlimit(limit)
    return None


def _search(problem: LayoutProblem, seq: list[tuple[int, int, int]], need: dict[int, int],
            budget: int, rng: random.Random | None) -> Layout | None:
    n = problem.size
    cell: list[tuple[int, int]] = [(0, 0)] * n
    arrive = [0] * n  # the direction each module was reached in (to continue straight)
    taken = {(0, 0)}
    steps = 0

    def place(i: int) -> bool | None:
        nonlocal steps
        if i == len(seq):
            return True
        v, p, k = seq[i]
        px, py = cell[p]
        if k in need:
            options = [need[k] if problem.edges[k][0] == p else (need[k] + 2) % 4]
        else:
            straight = arrive[p]
            options = [straight, (straight + 1) % 4, (straight + 3) % 4, (straight + 2) % 4]
            if rng is not None:
                rng.shuffle(options)
        for d in options:
            c = (px + STEP[d][0], py + STEP[d][1])
            if c in taken:
                continue
            steps += 1
            if steps > budget:
                return None
            cell[v] = c
            arrive[v] = d
            taken.add(c)
            r = place(i + 1)
            if r is None or r:
                return r
            taken.discard(c)
        return False

    if place(1) is not True:
        return None
    x0 = min(c[0] for c in cell)
    y0 = min(c[1] for c in cell)
    mods = tuple(Placement(problem.names[v], cell[v][0] - x0, cell[v][1] - y0, "N") for v in range(n))
    ports = []
    for u, v in problem.edges:
        d = STEP.index((cell[v][0] - cell[u][0], cell[v][1] - cell[u][1]))
        ports.append((PORTS[d], PORTS[(d + 2) % 4]))
    edges = tuple((problem.names[u], problem.names[v]) for u, v in problem.edges)
    return Layout(problem.name, mods, edges, tuple(ports), problem.rotations, False, problem.source)
