"""A uniform grid of the modules' centres (a cell list), so that a query about the few modules
near a point costs the modules in a few cells, not a scan of all of them.

Modules are unit squares or discs of radius R_DISC, so everything that can touch, overlap or
dock with a module lies within a few cells of side 1. A :class:`CellIndex` is built from one
snapshot of the centres (one counting sort, linear in the modules) and answers box queries
with a superset of the modules whose centre lies in the box, in ascending module order; every
caller applies its exact test to those candidates, so its answer is the one a scan of all
modules gives.
"""

from __future__ import annotations

import numpy as np

from ggc.layout.grid import STEP
from ggc.sim.kinematic.state import F64, I64, B

__all__ = ["CellIndex", "ALIGN_TOL", "align_target"]

#: How close (per axis, units) a square module's centre must be to the cell a docking goal
#: names for the connectors' guides to line the goal up with it.
ALIGN_TOL = 0.01

_STEP = np.array(STEP, dtype=np.float64)


class CellIndex:
    """The modules at ``pos`` binned in square cells of side ``h`` (units)."""

    __slots__ = ("h", "lo", "ny", "nx", "order", "start")

    def __init__(self, pos: F64, h: float = 1.0) -> None:
        self.h = h
        n = len(pos)
        cell = np.floor(pos / h).astype(np.int64) if n else np.zeros((0, 2), dtype=np.int64)
        self.lo = cell.min(axis=0) if n else np.zeros(2, dtype=np.int64)
        cell -= self.lo
        size = cell.max(axis=0) + 1 if n else np.ones(2, dtype=np.int64)
        self.nx, self.ny = int(size[0]), int(size[1])
        key = cell[:, 0] * self.ny + cell[:, 1]
        #: Modules by cell (stable: ascending within a cell); cell c holds order[start[c]:start[c + 1]].
        self.order: I64 = np.argsort(key, kind="stable")
        self.start: I64 = np.concatenate([[0], np.cumsum(np.bincount(key, minlength=self.nx * self.ny))])

    def in_box(self, lo: F64, hi: F64) -> I64:
        """The modules whose cell meets the box [lo, hi] (a superset of those whose centre lies
        in it), in ascending order."""
        c0 = np.floor(np.asarray(lo) / self.h).astype(np.int64) - self.lo
        c1 = np.floor(np.asarray(hi) / self.h).astype(np.int64) - self.lo
        x0, x1 = max(int(c0[0]), 0), min(int(c1[0]), self.nx - 1)
        y0, y1 = max(int(c0[1]), 0), min(int(c1[1]), self.ny - 1)
        if x0 > x1 or y0 > y1:
            return np.zeros(0, dtype=np.int64)
        # The cells of one column x are consecutive keys: one slice per column.
        parts = [self.order[self.start[x * self.ny + y0]:self.start[x * self.ny + y1 + 1]]
                 for x in range(x0, x1 + 1)]
        return np.sort(np.concatenate(parts))


def align_target(index: CellIndex, pos: F64, box: B, alive: B, i: int, cell: F64) -> int:
    """The live square module (not ``i``) of lowest index whose centre is within ALIGN_TOL of
    ``cell`` on both axes, or -1: the answer of ``np.nonzero(box & alive & (|pos - cell|_inf <
    ALIGN_TOL))``'s first entry other than ``i``, from the candidates of ``index`` (built from
    ``pos``)."""
    near = index.in_box(cell - ALIGN_TOL, cell + ALIGN_TOL)
    near = near[box[near] & alive[near] & (np.abs(pos[near] - cell).max(axis=1) < ALIGN_TOL)]
    near = near[near != i]
    return int(near[0]) if len(near) else -1
