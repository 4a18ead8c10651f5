"""The square grid's geometry (docs/layout.md, "What a layout is"): x grows to the east, y to
the north, and the world directions are indexed like :data:`ggc.ports.PORTS` (N = 0, E = 1,
S = 2, W = 3). A module facing north docks through port ``d`` the neighbouring cell one
:data:`STEP` ``[d]`` away. The layout solver, its validator and drawing, the depth-first search
and the kinematic engine all take their geometry from here.
"""

from __future__ import annotations

__all__ = ["STEP", "direction_between"]

#: Unit step (dx, dy) of each world direction, indexed as :data:`ggc.ports.PORTS`.
STEP: tuple[tuple[int, int], ...] = ((0, 1), (1, 0), (0, -1), (-1, 0))


def direction_between(a: tuple[int, int], b: tuple[int, int]) -> int:
    """The index of the world direction from cell ``a`` to its neighbouring cell ``b``
    (``ValueError`` when the two cells are not neighbours)."""
    return STEP.index((b[0] - a[0], b[1] - a[1]))
