"""The grid embedding the kinematic engine assembles: a cell per target module such that every
target edge joins neighbouring cells at facing ports, no two modules share a cell, and the
target's port annotations are honoured.

Every module keeps orientation N (its port ``N`` faces world north), as in ``ggc.layout``
without ``--rotate``; the edge ``u.E -- v.W`` therefore puts ``v`` one cell east of ``u``.

The embeddings are ``ggc.layout``'s: :func:`embed` takes the layout :func:`ggc.layout.solve`
finds within a short budget (its depth-first search, then z3), and otherwise (always, with
``embedding="backtracking"``) :func:`embed_backtracking`, which checks the target as the
kinematic engine needs it and places it with :func:`ggc.layout.search.backtracking_layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import NO_EMBEDDING, PORT_CONFLICT, TOO_MANY_NEIGHBOURS, UNKNOWN_PORT
from ggc.layout.grid import STEP
from ggc.layout.model import Layout, problem_from_target
from ggc.layout.search import BACKTRACKING_LIMIT, backtracking_layout
from ggc.layout.validate import validate
from ggc.ports import PORTS
from ggc.rules.ir import Target

# STEP is offered here too for the importers that take the geometry from this module.
__all__ = ["STEP", "Embedding", "embed", "embed_backtracking", "embedding_from_layout"]

#: Seconds the z3 layout may take before the backtracking embedding is used.
LAYOUT_BUDGET = 10.0


@dataclass(frozen=True, slots=True)
class Embedding:
    """``cells[i]`` is the grid cell of ``target.nodes[i]``; ``source`` says which method made it
    ("layout" for ggc.layout's solver, "backtracking" for its backtracking search)."""

    nodes: tuple[str, ...]
    cells: tuple[tuple[int, int], ...]
    source: str

    @staticmethod
    def of(layout: Layout, source: str) -> Embedding:
        """The cells of a layout whose modules all face north."""
        return Embedding(tuple(p.name for p in layout.modules),
                         tuple((p.x, p.y) for p in layout.modules), source)

    def cell_of(self, node: str) -> tuple[int, int]:
        return self.cells[self.nodes.index(node)]


def _bad(target: Target, message: str, code: str = NO_EMBEDDING) -> GgcError:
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
                raise _bad(target, f"unknown port '{p}'", UNKNOWN_PORT)
        du = PORTS.index(pu) if pu is not None else None
        dv = (PORTS.index(pv) + 2) % 4 if pv is not None else None
        out.append((du, dv))
    return out


def _connected(target: Target) -> bool:
    adj = target.adjacency()
    seen = {target.nodes[0]}
    stack = [target.nodes[0]]
    while stack:
        for y in adj[stack.pop()]:
            if y not in seen:
                seen.add(y)
                stack.append(y)
    return len(seen) == target.size


def embed_backtracking(target: Target, limit: int = BACKTRACKING_LIMIT) -> Embedding:
    """A collision-free grid embedding of ``target`` honouring its port annotations, by
    :func:`ggc.layout.search.backtracking_layout`.

    Raises
    ------
    GgcError
        ``too-many-neighbours`` (a module with more than 4), ``port-conflict`` (one port used
        twice, or an edge's two annotations disagree), ``unknown-port``, ``no-embedding`` (the
        target is not connected, the search proved there is none, or gave up after ``limit``
        placements).
    """
    nodes = target.nodes
    index = {v: i for i, v in enumerate(nodes)}
    notes = _annotations(target)
    fixed: list[list[int | None]] = [[] for _ in nodes]  # per module, each edge's direction
    for k, (u, v) in enumerate(target.edges):
        du, dv = notes[k]
        if du is not None and dv is not None and du != dv:
            raise _bad(target, f"edge {u} -- {v}: its two ports do not face each other "
                               f"({PORTS[du]} of {u} needs {PORTS[(du + 2) % 4]} of {v})", PORT_CONFLICT)
        d = du if du is not None else dv
        fixed[index[u]].append(d)
        fixed[index[v]].append(None if d is None else (d + 2) % 4)
    for i, dirs in enumerate(fixed):
        if len(dirs) > 4:
            raise _bad(target, f"module {nodes[i]} has {len(dirs)} neighbours; a module has 4 ports",
                       TOO_MANY_NEIGHBOURS)
        given = [d for d in dirs if d is not None]
        if len(given) != len(set(given)):
            raise _bad(target, f"module {nodes[i]} uses one port for two edges", PORT_CONFLICT)
    if target.size == 0:
        return Embedding((), (), "backtracking")
    if not _connected(target):
        raise _bad(target, "the target is not connected")
    found = backtracking_layout(problem_from_target(target), limit)
    if found.layout is not None:
        return Embedding.of(found.layout, "backtracking")
    if found.exhausted:
        raise _bad(target, "no collision-free grid embedding exists with these port annotations")
    raise _bad(target, f"no grid embedding found within {limit} search steps")


def embedding_from_layout(target: Target, budget: float = LAYOUT_BUDGET) -> Embedding | None:
    """The layout :func:`ggc.layout.solve` finds for ``target`` (no rotations, no box
    tightening), or None when it refuses the target or finds none within ``budget`` seconds.

    The layout is checked by :func:`ggc.layout.validate`; one that fails it is a bug in ggc
    (``RuntimeError``), never simulated.
    """
    # Imported here: z3 loads only when a world asks for a layout.
    from ggc.layout.solver import solve

    try:
        problem = problem_from_target(target)
        lay = solve(problem, timeout=budget, optimise_time=0.0)
    except GgcError:
        return None
    errors = validate(problem, lay)
    if errors:
        raise RuntimeError("the layout solver produced an invalid layout: " + "; ".join(errors[:5]))
    return Embedding.of(lay, "layout")


_CACHE: dict[tuple[Target, bool], Embedding] = {}


def embed(target: Target, use_layout: bool = True) -> Embedding:
    """The embedding the engine uses (cached per target): ggc.layout's solver's when it finds
    one, else :func:`embed_backtracking` (GgcError when neither finds one)."""
    key = (target, use_layout)
    if key not in _CACHE:
        emb = embedding_from_layout(target) if use_layout else None
        _CACHE[key] = emb if emb is not None else embed_backtracking(target)
    return _CACHE[key]
