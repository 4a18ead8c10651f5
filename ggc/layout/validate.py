"""An independent check of a layout: written without the solver's encoding, from the definition.

A layout of a tree is valid when every module has one cell and one orientation, no two modules
share a cell, and every edge joins neighbouring cells through ports that face each other (the
port of each end, turned by its module's orientation, points at the other module), no port of a
module is used twice, and every annotation holds.
"""

from __future__ import annotations

from ggc.layout.grid import STEP
from ggc.layout.model import Layout, LayoutProblem
from ggc.ports import PORTS

__all__ = ["validate"]


def validate(problem: LayoutProblem, layout: Layout) -> list[str]:
    """Every way ``layout`` fails to be a layout of ``problem`` (empty: it is one)."""
    errors: list[str] = []
    if tuple(p.name for p in layout.modules) != problem.names:
        return ["the layout does not place exactly the problem's modules, in order"]
    names = problem.names
    if len(layout.ports) != len(problem.edges):
        return ["the layout does not give ports for exactly the problem's edges"]
    cells: dict[tuple[int, int], str] = {}
    for p in layout.modules:
        if p.orientation not in PORTS:
            errors.append(f"{p.name}: orientation {p.orientation!r} is not one of {PORTS}")
        elif not problem.rotations and p.orientation != "N":
            errors.append(f"{p.name}: turned to {p.orientation} although rotations are off")
        if p.x < 0 or p.y < 0:
            errors.append(f"{p.name}: cell ({p.x}, {p.y}) lies outside the bounding box")
        other = cells.setdefault((p.x, p.y), p.name)
        if other != p.name:
            errors.append(f"{p.name} and {other} share cell ({p.x}, {p.y})")
    used: dict[tuple[str, str], int] = {}
    for k, ((u, v), (pu, pv)) in enumerate(zip(problem.edges, layout.ports)):
        a, b = layout.modules[u], layout.modules[v]
        if pu not in PORTS or pv not in PORTS:
            errors.append(f"edge {names[u]} -- {names[v]}: ports {pu!r}, {pv!r}")
            continue
        for mod, port in ((a.name, pu), (b.name, pv)):
            if (mod, port) in used:
                errors.append(f"{mod}: port {port} is used by two edges")
            used[(mod, port)] = k
        if a.orientation not in PORTS or b.orientation not in PORTS:
            continue
        world_u = (PORTS.index(pu) + PORTS.index(a.orientation)) % 4
        world_v = (PORTS.index(pv) + PORTS.index(b.orientation)) % 4
        if (world_u - world_v) % 4 != 2:
            errors.append(f"edge {a.name} -- {b.name}: ports {a.name}.{pu} and {b.name}.{pv} do not face each other")
        dx, dy = STEP[world_u]
        if (a.x + dx, a.y + dy) != (b.x, b.y):
            errors.append(f"edge {a.name} -- {b.name}: {b.name} at ({b.x}, {b.y}) is not next to "
                          f"{a.name} at ({a.x}, {a.y}) through port {pu}")
    for note in problem.annotations:
        if note.edge is None:
            got = layout.modules[note.module].orientation
        else:
            got = layout.ports[note.edge][note.end]
        if got != note.value:
            errors.append(f"annotation not honoured: {note.describe(names, problem.edges)} (got {got})")
    return errors
