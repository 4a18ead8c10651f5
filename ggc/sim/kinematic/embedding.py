"""The grid embedding the kinematic engine assembles: a cell per target module such that every
target edge joins neighbouring cells at facing ports, no two modules share a cell, and the
target's port annotations are honoured.

Every module keeps orientation N (its port ``N`` faces world north), as in ``ggc.layout``
without ``--rotate``; the edge ``u.E -- v.W`` therefore puts ``v`` one cell east of ``u``.

:func:`embed` takes the z3 layout of ``ggc.layout`` when that package imports and solves the
target within a short budget, and otherwise (always, as a fallback) :func:`embed_backtracking`,
a depth-first search over the four directions of every unannotated edge.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError
from ggc.layout.grid import STEP, direction_between
from ggc.ports import PORTS
from ggc.rules.ir import Target

__all__ = ["STEP", "Embedding", "embed", "embed_backtracking", "embedding_from_layout"]

#: Seconds the z3 layout may take before the backtracking embedding is used.
LAYOUT_BUDGET = 10.0
#: Nodes visited by the backtracking search before it gives up.
SEARCH_LIMIT = 2_000_000


@dataclass(frozen=True, slots=True)
class Embedding:
    """``cells[i]`` is the grid cell of ``target.nodes[i]``; ``source`` says which method made it
    ("layout" for ggc.layout's z3 solver, "backtracking" for ours)."""

    nodes: tuple[str, ...]
    cells: tuple[tuple[int, int], ...]
    source: str

    def cell_of(self, node: str) -> tuple[int, int]:
        return self.cells[self.nodes.index(node)]


def _bad(target: Target, message: str, code: str = "no-embedding") -> GgcError:
    return GgcError(Diagnostic(f"target '{target.name}': {message}", code,
                               hint="the kinematic engine assembles targets on a square grid with "
                                    "4 ports per module; change the port annotations or the tree"))


def _annotations(target: Target) -> list[tuple[int | None, int | None]]:
    """Per edge, the required direction from u to v (from either end's port), or None."""
    out: list[tuple[int | None, int | None]] = []
    for k, _ in enumerate(target.edges):
        pu, pv = target.edge_ports[k] if k < len(target.edge_ports) else (None, None)
        for p in (pu, pv):
            if p is not None and p not in PORTS:
                raise _bad(target, f"unknown port '{p}'", "unknown-port")
        du = PORTS.index(pu) if pu is not None else None
        dv = (PORTS.index(pv) + 2) % 4 if pv is not None else None
        out.append((du, dv))
    return out


def embed_backtracking(target: Target, limit: int = SEARCH_LIMIT) -> Embedding:
    """A collision-free grid embedding of ``target`` honouring its port annotations.

    Raises
    ------
    GgcError
        ``too-many-neighbours`` (a module with more than 4), ``port-conflict`` (one port used
        twice, or an edge's two annotations disagree), ``no-embedding`` (the search proved there
        is none, or gave up after ``limit`` nodes).
    """
    n = target.size
    nodes = target.nodes
    index = {v: i for i, v in enumerate(nodes)}
    notes = _annotations(target)
    adj: list[list[tuple[int, int, int | None]]] = [[] for _ in nodes]  # (nbr, edge, dir u->nbr)
    for k, (u, v) in enumerate(target.edges):
        du, dv = notes[k]
        if du is not None and dv is not None and du != dv:
            raise _bad(target, f"edge {u} -- {v}: its two ports do not face each other "
                               f"({PORTS[du]} of {u} needs {PORTS[(du + 2) % 4]} of {v})", "port-conflict")
        d = du if du is not None else dv
        adj[index[u]].append((index[v], k, d))
        adj[index[v]].append((index[u], k, None if d is None else (d + 2) % 4))
    for i, a in enumerate(adj):
        if len(a) > 4:
            raise _bad(target, f"module {nodes[i]} has {len(a)} neighbours; a module has 4 ports",
                       "too-many-neighbours")
        fixed = [d for _, _, d in a if d is not None]
        if len(fixed) != len(set(fixed)):
            raise _bad(target, f"module {nodes[i]} uses one port for two edges", "port-conflict")
    if n == 0:
        return Embedding((), (), "backtracking")
    # Root: the most constrained module; order: BFS, annotated edges first, so that
    # constraints prune early.
    root = max(range(n), key=lambda i: (len(adj[i]), -i))
    order: list[tuple[int, int, int | None]] = []  # (child, parent, fixed dir parent->child)
    seen = {root}
    queue = [root]
    for p in queue:
        for c, _, d in sorted(adj[p], key=lambda t: (t[2] is None, t[0])):
            if c not in seen:
                seen.add(c)
                queue.append(c)
                order.append((c, p, d))
    if len(seen) != n:
        raise _bad(target, "the target is not connected")
    cell: list[tuple[int, int] | None] = [None] * n
    cell[root] = (0, 0)
    used: dict[tuple[int, int], int] = {(0, 0): root}
    visits = 0
    parent_dir: list[int | None] = [None] * n

    def fits(c: int, pos: tuple[int, int]) -> bool:
        # Every already placed neighbour with an annotation towards c must see c there.
        for nb, _, d in adj[c]:
            pn = cell[nb]
            if pn is None or d is None:
                continue
            if (pn[0] - pos[0], pn[1] - pos[1]) != STEP[d]:
                return False
        return True

    def place(k: int) -> bool:
        nonlocal visits
        if k == len(order):
            return True
        visits += 1
        if visits > limit:
            raise _bad(target, f"no grid embedding found within {limit} search steps")
        c, p, d = order[k]
        pp = cell[p]
        assert pp is not None
        # Prefer continuing straight on from the grandparent: limbs come out straight.
        straight = parent_dir[p]
        dirs = [d] if d is not None else sorted(range(4), key=lambda q: (q != straight, q))
        for dd in dirs:
            pos = (pp[0] + STEP[dd][0], pp[1] + STEP[dd][1])
            if pos in used or not fits(c, pos):
                continue
            cell[c] = pos
            used[pos] = c
            parent_dir[c] = dd
            if place(k + 1):
                return True
            del used[pos]
            cell[c] = None
        return False

    if not place(0):
        raise _bad(target, "no collision-free grid embedding exists with these port annotations")
    return _normalised(nodes, [c for c in cell if c is not None], "backtracking")


def _normalised(nodes: Sequence[str], cells: Sequence[tuple[int, int]], source: str) -> Embedding:
    x0 = min(c[0] for c in cells)
    y0 = min(c[1] for c in cells)
    return Embedding(tuple(nodes), tuple((x - x0, y - y0) for x, y in cells), source)


def embedding_from_layout(target: Target, budget: float = LAYOUT_BUDGET) -> Embedding | None:
    """The z3 layout of ``ggc.layout`` (no rotations), or None when that package is missing,
    fails, or takes longer than ``budget`` seconds."""
    try:
        from ggc.layout import problem_from_target, solve
    except ImportError:
        return None
    try:
        lay = solve(problem_from_target(target), timeout=budget, optimise_time=0.0)
    except GgcError:
        return None
    except Exception:  # an unfinished package must not take the simulator down with it
        return None
    by_name = {p.name: (p.x, p.y) for p in lay.modules}
    if set(by_name) != set(target.nodes) or any(p.orientation != "N" for p in lay.modules):
        return None
    emb = Embedding(target.nodes, tuple(by_name[v] for v in target.nodes), "layout")
    return emb if check_embedding(target, emb) is None else None


def check_embedding(target: Target, emb: Embedding) -> str | None:
    """None if ``emb`` is a valid embedding of ``target``; else what is wrong."""
    if len(set(emb.cells)) != len(emb.cells):
        return "two modules share a cell"
    notes = _annotations(target)
    for k, (u, v) in enumerate(target.edges):
        a, b = emb.cell_of(u), emb.cell_of(v)
        if abs(a[0] - b[0]) + abs(a[1] - b[1]) != 1:
            return f"edge {u} -- {v} does not join neighbouring cells"
        d = direction_between(a, b)
        du, dv = notes[k]
        if (du is not None and du != d) or (dv is not None and dv != d):
            return f"edge {u} -- {v} is not at its annotated ports"
    return None


_CACHE: dict[tuple[Target, bool], Embedding] = {}


def embed(target: Target, use_layout: bool = True) -> Embedding:
    """The embedding the engine uses (cached per target): ggc.layout's when available, else
    :func:`embed_backtracking` (GgcError when neither finds one)."""
    key = (target, use_layout)
    if key not in _CACHE:
        emb = embedding_from_layout(target) if use_layout else None
        _CACHE[key] = emb if emb is not None else embed_backtracking(target)
    return _CACHE[key]
