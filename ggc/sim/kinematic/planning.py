"""Path plans of approaching modules: a breadth-first distance field on a lattice round a
structure, and the waypoint a module steers to along it (docs/kinematic.md, Docking).

The lattice has spacing :data:`PLAN_H` and is anchored at the goal (the approach point), so the
goal is a lattice point; a lattice point is blocked where a disc would come within
:data:`PLAN_CLEAR` of an obstacle's unit square. Steps go to the 8 neighbours, diagonals only
where they cut no blocked corner.
"""

from __future__ import annotations

import math

import numpy as np

from ggc.sim.kinematic.collision import R_DISC
from ggc.sim.kinematic.state import F64

__all__ = ["PLAN_H", "PLAN_CLEAR", "PLAN_MARGIN", "PLAN_WIDEST", "LOOKAHEAD", "PathField", "plan_path"]

#: Spacing of the lattice on which an approaching module plans its path round a structure,
#: and the clearance (beyond touching) the plan keeps from structure modules (units).
PLAN_H = 0.5
PLAN_CLEAR = 0.08
#: Margin of the planning window round the structure, the mover and the approach point.
PLAN_MARGIN = 2.5
#: Where a plan's window holds no way to the mover, the window grows on every side by
#: PLAN_MARGIN, then twice that, and so on up to PLAN_WIDEST (units), or until it covers the
#: arena: a way round a long structure, or round another structure that lies between, leaves
#: the first window (:meth:`SwarmWorld._plan`).
PLAN_WIDEST = 40.0
#: How far ahead along its plan an approaching module steers (units).
LOOKAHEAD = 1.0
#: Half-width (lattice steps) of the patch an obstacle can block: a blocked point is closer
#: than 0.5 + R_DISC + PLAN_CLEAR on both axes, and the patch is centred on the nearest point.
_PATCH = int(math.ceil((0.5 + R_DISC + PLAN_CLEAR) / PLAN_H)) + 1


class PathField:
    """A planned path: lattice distances (in lattice steps, inf: unreachable) to ``goal`` on
    the lattice whose point (0, 0) is at ``base``."""

    __slots__ = ("base", "dist", "goal")

    def __init__(self, base: F64, dist: F64, goal: F64) -> None:
        self.base = base
        self.dist = dist
        self.goal = goal

    def waypoint(self, at: F64) -> F64 | None:
        """Where to steer from ``at``: of the reachable lattice points within LOOKAHEAD, the
        one nearest the goal along the plan (ties: the nearest to ``at``); the goal itself
        once it is that close (None: nothing of the plan is within reach)."""
        if float(np.hypot(*(at - self.goal))) <= LOOKAHEAD:
            return np.asarray(self.goal, dtype=np.float64)
        nx, ny = self.dist.shape
        rel = (at - self.base) / PLAN_H
        r = LOOKAHEAD / PLAN_H
        lo = np.maximum(np.floor(rel - r).astype(np.int64), 0)
        hi = np.minimum(np.ceil(rel + r).astype(np.int64) + 1, (nx, ny))
        if np.any(lo >= hi):
            return None
        sub = self.dist[lo[0]:hi[0], lo[1]:hi[1]]
        ii = np.arange(lo[0], hi[0])[:, None] - rel[0]
        jj = np.arange(lo[1], hi[1])[None, :] - rel[1]
        d2 = ii * ii + jj * jj
        score = np.where(d2 <= r * r, sub, np.inf)
        if not np.isfinite(score).any():
            return None
        score = score + 1e-3 * d2  # ties: the nearest
        m = np.unravel_index(int(np.argmin(score)), score.shape)
        return np.asarray(self.base + PLAN_H * np.array([lo[0] + m[0], lo[1] + m[1]]), dtype=np.float64)


def plan_path(goal: F64, window: F64, obstacles: F64, side: float) -> PathField:
    """The distance field to ``goal`` over the lattice window that covers the points ``window``
    and the goal with PLAN_MARGIN to spare (clipped to where a disc fits in the ``side`` x
    ``side`` arena), blocked round the unit squares centred at ``obstacles``. The goal itself
    is never blocked: the caller has checked that a disc fits there."""
    pts = np.vstack([window, goal[None, :]])
    lo = np.maximum(pts.min(axis=0) - PLAN_MARGIN, R_DISC)
    hi = np.minimum(pts.max(axis=0) + PLAN_MARGIN, side - R_DISC)
    k_lo = np.ceil((lo - goal) / PLAN_H - 1e-9).astype(np.int64)
    k_hi = np.floor((hi - goal) / PLAN_H + 1e-9).astype(np.int64)
    base = goal + k_lo * PLAN_H
    nx, ny = int(k_hi[0] - k_lo[0]) + 1, int(k_hi[1] - k_lo[1]) + 1
    gx = base[0] + PLAN_H * np.arange(nx)
    gy = base[1] + PLAN_H * np.arange(ny)
    reach = 0.5 + R_DISC + PLAN_CLEAR
    inwin = np.all(obstacles >= lo - reach, axis=1) & np.all(obstacles <= hi + reach, axis=1)
    free = np.ones((nx, ny), dtype=bool)
    obs = obstacles[inwin]
    if len(obs):
        # An obstacle blocks only lattice points closer than ``reach`` on both axes: a patch of
        # (2 w + 1)^2 points round its nearest one, all obstacles' patches in one pass.
        off = np.arange(-_PATCH, _PATCH + 1)
        near = np.round((obs - base) / PLAN_H).astype(np.int64)
        ii, jj = near[:, 0, None] + off, near[:, 1, None] + off
        inside = ((ii >= 0) & (ii < nx))[:, :, None] & ((jj >= 0) & (jj < ny))[:, None, :]
        ii, jj = np.clip(ii, 0, nx - 1), np.clip(jj, 0, ny - 1)
        dx = np.maximum(np.abs(gx[ii] - obs[:, 0, None]) - 0.5, 0.0)
        dy = np.maximum(np.abs(gy[jj] - obs[:, 1, None]) - 0.5, 0.0)
        hit = inside & ((dx[:, :, None] ** 2 + dy[:, None, :] ** 2) < (R_DISC + PLAN_CLEAR) ** 2)
        k, a, b = np.nonzero(hit)
        free[ii[k, a], jj[k, b]] = False
    gi, gj = int(-k_lo[0]), int(-k_lo[1])
    free[gi, gj] = True
    dist = np.full((nx, ny), np.inf)
    dist[gi, gj] = 0.0
    front = np.zeros((nx, ny), dtype=bool)
    front[gi, gj] = True
    level = 0.0
    while front.any():
        level += 1.0
        grow = front.copy()
        grow[1:, :] |= front[:-1, :]
        grow[:-1, :] |= front[1:, :]
        grow[:, 1:] |= front[:, :-1]
        grow[:, :-1] |= front[:, 1:]
        diag = np.zeros_like(front)  # diagonal steps only where they cut no corner
        diag[1:, 1:] |= front[:-1, :-1] & free[:-1, 1:] & free[1:, :-1]
        diag[:-1, :-1] |= front[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
        diag[1:, :-1] |= front[:-1, 1:] & free[:-1, :-1] & free[1:, 1:]
        diag[:-1, 1:] |= front[1:, :-1] & free[1:, 1:] & free[:-1, :-1]
        front = (grow | diag) & free & np.isinf(dist)
        dist[front] = level
    return PathField(base, dist, goal.copy())
