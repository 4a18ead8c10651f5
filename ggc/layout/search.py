"""The depth-first search for a grid layout with every module facing north: ggc's one
constructive embedding search, tried by :func:`ggc.layout.solver.solve` before z3 and used by
the kinematic engine for its ``backtracking`` embedding.

z3 finds layouts of bushy trees quickly but can take minutes on long thin ones (a 100-module
chain timed out at 60 s: its CDCL search keeps curling the chain into itself), which a
depth-first placement lays out at once. The search places the modules one at a time, each on a
free cell next to its parent, in a fixed placement order; an annotated port fixes its edge's
direction (the form every module facing north can honour), any other edge tries the direction
that continues straight on first. It backtracks when a module has no free cell, and gives up
after a budget of placements. Having tried every placement it has proved that no layout with
every module facing north exists.

Two placement orders, each kept because outputs are built from its answers:

* :func:`greedy_layout` (the solver's first try, so ``ggc layout``, ``ggc firmware`` and the
  kinematic engine's ``auto`` embedding): rooted at the first module, depth first, each
  module's children largest subtree first; straight on, then a right turn, a left turn, back;
  a few restarts with the directions shuffled by a seeded generator.
* :func:`backtracking_layout` (the kinematic engine's ``backtracking`` embedding): rooted at the
  module with most neighbours, breadth first, annotated edges first; straight on, then the
  directions in the order N E S W; one run, reporting whether it proved there is none.

Every answer is a :class:`~ggc.layout.model.Layout`, checked by
:func:`ggc.layout.validate.validate` like any other.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ggc.layout.grid import STEP, direction_between
from ggc.layout.model import Layout, LayoutProblem, Placement
from ggc.ports import PORTS

__all__ = ["BACKTRACKING_LIMIT", "SearchResult", "backtracking_layout", "greedy_layout"]

#: Placements :func:`backtracking_layout` may try before it gives up.
BACKTRACKING_LIMIT = 2_000_000

#: A placement order: (module, its parent, the edge between them), the root first with parent
#: and edge -1.
_Order = Sequence[tuple[int, int, int]]
#: The directions to try for an unannotated edge, given the direction the parent was reached
#: in (None: the parent is the root).
_Preference = Callable[[int | None], list[int]]


@dataclass(frozen=True, slots=True)
class SearchResult:
    """What one search found: a ``layout`` (every module facing north), or None and whether
    the search was ``exhausted`` (it tried every placement: there is no such layout) rather
    than stopped by its budget."""

    layout: Layout | None
    exhausted: bool = False


def _edge_directions(problem: LayoutProblem) -> dict[int, int] | None:
    """The direction (from u to v) each annotated edge needs with every module facing north,
    or None when no such layout can honour the annotations (an orientation other than N, or an
    edge whose two ports do not face each other)."""
    if any(a.edge is None and a.value != "N" for a in problem.annotations):
        return None
    need: dict[int, int] = {}
    for a in problem.annotations:
        if a.edge is None:
            continue
        d = PORTS.index(a.value) if a.end == 0 else (PORTS.index(a.value) + 2) % 4
        if need.setdefault(a.edge, d) != d:
            return None
    return need


def _search(problem: LayoutProblem, order: _Order, need: dict[int, int], prefer: _Preference,
            budget: int, rng: random.Random | None = None) -> SearchResult:
    """Place the modules in ``order`` (a spanning order of the tree), backtracking; at most
    ``budget`` modules are placed with others still to place."""
    n = problem.size
    if len(order) != n:
        raise ValueError(f"target '{problem.name}': the layout problem is not a connected tree")
    edges = problem.edges
    module = [v for v, _, _ in order]
    parent = [p for _, p, _ in order]
    # Level i's directions when its edge is annotated, else None (then by preference).
    fixed: list[list[int] | None] = [None] * n
    for i, (_, p, k) in enumerate(order):
        if k in need:
            fixed[i] = [need[k] if edges[k][0] == p else (need[k] + 2) % 4]
    preference = {s: prefer(s) for s in (None, 0, 1, 2, 3)}
    dx = [step[0] for step in STEP]
    dy = [step[1] for step in STEP]
    cell: list[tuple[int, int]] = [(0, 0)] * n
    arrive: list[int | None] = [None] * n  # the direction each module was reached in
    taken = {(0, 0)}
    options: list[list[int]] = [[] for _ in range(n)]
    tried = [0] * n
    placed = 0
    # An explicit stack of levels rather than recursion: a chain of n modules is n levels deep.
    i, forward = 1, True
    while True:
        if forward:
            if i == n:
                return SearchResult(_layout(problem, cell))
            placed += 1
            if placed > budget:
                return SearchResult(None)
            mine = fixed[i]
            if mine is None:
                mine = preference[arrive[parent[i]]]
                if rng is not None:
                    mine = mine.copy()
                    rng.shuffle(mine)
            options[i] = mine
            j = 0
        else:
            # Every direction of level i + 1 is tried: take back level i's placement.
            if i == 0:
                return SearchResult(None, exhausted=True)
            taken.discard(cell[module[i]])
            mine, j = options[i], tried[i]
        px, py = cell[parent[i]]
        forward = False
        while j < len(mine):
            d = mine[j]
            j += 1
            c = (px + dx[d], py + dy[d])
            if c not in taken:
                v = module[i]
                cell[v], arrive[v] = c, d
                taken.add(c)
                tried[i] = j
                forward = True
                break
        i += 1 if forward else -1


def _layout(problem: LayoutProblem, cell: Sequence[tuple[int, int]]) -> Layout:
    x0 = min(c[0] for c in cell)
    y0 = min(c[1] for c in cell)
    mods = tuple(Placement(name, x - x0, y - y0, "N") for name, (x, y) in zip(problem.names, cell))
    ports = []
    for u, v in problem.edges:
        d = direction_between(cell[u], cell[v])
        ports.append((PORTS[d], PORTS[(d + 2) % 4]))
    names = problem.names
    edges = tuple((names[u], names[v]) for u, v in problem.edges)
    return Layout(problem.name, mods, edges, tuple(ports), problem.rotations, False, problem.source)


def _turns_first(straight: int | None) -> list[int]:
    s = 0 if straight is None else straight
    return [s, (s + 1) % 4, (s + 3) % 4, (s + 2) % 4]


def greedy_layout(problem: LayoutProblem, budget: int = 200_000, restarts: int = 4) -> Layout | None:
    """A layout with every module facing north, or None (none found within ``restarts`` runs
    of at most ``budget`` placements each, or none honours the annotations this way)."""
    need = _edge_directions(problem)
    if need is None or problem.size == 0:
        return None
    adj = problem.adjacency()
    n = problem.size
    # Subtree sizes for the child order (rooted at 0).
    parent = [-1] * n
    bfs = [0]
    seen = [False] * n
    seen[0] = True
    for x in bfs:
        for y, _ in adj[x]:
            if not seen[y]:
                seen[y] = True
                parent[y] = x
                bfs.append(y)
    size = [1] * n
    for v in reversed(bfs[1:]):
        size[parent[v]] += size[v]
    children: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for v in range(n):
        for y, k in adj[v]:
            if parent[y] == v:
                children[v].append((y, k))
        children[v].sort(key=lambda c: -size[c[0]])
    # Depth first, largest subtree first.
    order: list[tuple[int, int, int]] = []
    stack = [(0, -1, -1)]
    while stack:
        v, p, k = stack.pop()
        order.append((v, p, k))
        for y, e in reversed(children[v]):
            stack.append((y, v, e))
    for attempt in range(restarts):
        found = _search(problem, order, need, _turns_first, budget,
                        random.Random(attempt) if attempt else None).layout
        if found is not None:
            return found
    return None


def _straight_then_compass(straight: int | None) -> list[int]:
    return sorted(range(4), key=lambda q: (q != straight, q))


def backtracking_layout(problem: LayoutProblem, limit: int = BACKTRACKING_LIMIT) -> SearchResult:
    """A layout with every module facing north from one exhaustive run of at most ``limit``
    placements (see the module docstring for its order), or why there is none: ``exhausted``
    when it has proved that none exists, else the limit was reached."""
    need = _edge_directions(problem)
    if need is None:
        return SearchResult(None, exhausted=True)
    n = problem.size
    if n == 0:
        return SearchResult(Layout(problem.name, (), (), (), problem.rotations, False, problem.source))
    adj = problem.adjacency()
    # The most constrained module as the root, and annotated edges first, so that the
    # annotations prune early.
    root = max(range(n), key=lambda i: (len(adj[i]), -i))
    order = [(root, -1, -1)]
    seen = {root}
    for p, _, _ in order:
        for c, k in sorted(adj[p], key=lambda t: (t[1] not in need, t[0])):
            if c not in seen:
                seen.add(c)
                order.append((c, p, k))
    return _search(problem, order, need, _straight_then_compass, limit)
