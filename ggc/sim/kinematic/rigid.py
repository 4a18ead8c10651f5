"""Rigid motion of a docked structure: the whole structure turns a quarter turn about one of its
modules and/or slides by a translation, every latch kept (the members keep their places
relative to each other), or nothing moves.

The firmware world carries out a join with it (docs/kinematic.md, "Joins"): the pilot of a
structure drives it to the docking pose a module of another structure offered. Members are
axis-aligned unit squares; a move is rejected where a member would overlap a module outside
the structure (the overlap test of :func:`~ggc.sim.kinematic.collision.footprints_overlap`,
touching allowed) or leave the arena. Only the end pose is tested: a step is short (a
translation of at most ``speed * dt``; a quarter turn waits until the structure could have
turned that far at the turn rate, :meth:`~ggc.sim.kinematic.swarm.SwarmWorld._move_structures`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree  # type: ignore[import-untyped]

from ggc.sim.kinematic.collision import NEAR, footprints_overlap
from ggc.sim.kinematic.state import F64, I64, B

__all__ = ["RigidMove", "move_rigidly", "plan_carry", "heading_of_orientation", "orientation_of_heading",
           "PLAN_RES", "PLAN_NODES"]

_EPS = 1e-9
#: The lattice of a carry's plan (units): a step along an axis of at most one unit sweeps only
#: what the footprints at its two ends cover, so a path of free lattice points is free.
PLAN_RES = 0.5
#: At most this many lattice points in a plan: the whole arena where it has no more, else a
#: window round the start and the goal, else that window on a lattice of 1 unit, else no plan.
PLAN_NODES = 40_000
#: The window's margin round the start and the goal, beyond the structure's own extent (units).
_PLAN_MARGIN = 6.0


@dataclass(frozen=True, slots=True)
class RigidMove:
    """The members' new centres (``pos``, one row per member, in the order given) and headings
    (``th``, the exact heading of each member's new orientation)."""

    pos: F64
    th: F64


def orientation_of_heading(th: F64) -> I64:
    """The world direction (0-3 = N E S W) of the N port of a module with heading ``th`` (rad)."""
    return np.asarray(np.round((math.pi / 2 - th) / (math.pi / 2)).astype(np.int64) % 4)


def heading_of_orientation(o: I64) -> F64:
    """The heading (rad) of a square module whose N port faces world direction ``o``."""
    return np.asarray(math.pi / 2 - (o % 4) * (math.pi / 2), dtype=np.float64)


def move_rigidly(pos: F64, th: F64, box: B, alive: B, members: I64, side: float, shift: F64 | None = None,
                 turns: int = 0, pivot: int | None = None) -> RigidMove | None:
    """The poses of ``members`` (module indices, every one square) after ``turns`` quarter turns
    counter-clockwise about the centre of module ``pivot`` (a member; needed when ``turns`` is
    not a multiple of 4), then the translation ``shift``; None (nothing moves) where a member
    would leave the ``side`` x ``side`` arena or overlap a live module that is not a member.
    ``pos``, ``th``, ``box`` and ``alive`` are the world's arrays (not changed)."""
    members = np.asarray(members, dtype=np.int64)
    if not len(members):
        raise ValueError("a rigid move needs at least one member")
    if not bool(np.all(box[members])):
        raise ValueError("every member of a structure that moves rigidly is square")
    k = turns % 4
    new = pos[members].copy()
    o = orientation_of_heading(th[members])
    if k:
        if pivot is None or pivot not in set(members.tolist()):
            raise ValueError("a turn needs a pivot among the members")
        rel = new - pos[pivot]
        for _ in range(k):
            # A quarter turn counter-clockwise, exact in floating point: (x, y) -> (-y, x).
            rel = np.stack([-rel[:, 1], rel[:, 0]], axis=1)
        new = pos[pivot] + rel
        # The N port turns counter-clockwise: one world direction less per turn (N E S W).
        o = (o - k) % 4
    if shift is not None:
        new = new + np.asarray(shift, dtype=np.float64)
    if bool(np.any((new < 0.5 - _EPS) | (new > side - 0.5 + _EPS))):
        return None
    outside = alive.copy()
    outside[members] = False
    others = np.nonzero(outside)[0]
    if len(others):
        lo, hi = new.min(axis=0) - NEAR, new.max(axis=0) + NEAR
        near = others[np.all((pos[others] > lo) & (pos[others] < hi), axis=1)]
        if len(near):
            a = np.repeat(np.arange(len(members)), len(near))
            b = np.tile(near, len(members))
            hit = footprints_overlap(new[a], np.ones(len(a), dtype=bool), pos[b], box[b])
            if bool(hit.any()):
                return None
    return RigidMove(np.asarray(new, dtype=np.float64), heading_of_orientation(o))


def plan_carry(pos: F64, box: B, obstacles: B, members: I64, pilot: int, goal: F64, out: F64,
               side: float) -> list[F64] | None:
    """Waypoints for carrying the structure ``members`` (its pilot ``pilot``, at ``pos``) by
    translation until the pilot stands at ``goal``, the last stretch slid along the direction
    ``-out`` (a unit axis vector: ``out`` points from the goal away from the module docked
    there): a shortest path over a lattice anchored at the goal, whose points place the whole
    structure inside the arena and clear of the modules ``obstacles`` (the square ones as
    squares, the others as discs; members are never obstacles), ending at the approach point
    one unit (else half a unit) out from the goal, then at the goal itself. Consecutive
    waypoints lie on one axis, but for the first, the lattice point next to the start. The
    lattice covers the whole arena where that has at most PLAN_NODES points, else a window
    round the start and the goal. None when no path is free (or the window is too large)."""
    members = np.asarray(members, dtype=np.int64)
    rel = pos[members] - pos[pilot]
    start = pos[pilot]
    ends = np.vstack([start, goal])
    extent = float(np.abs(rel).max()) if len(rel) else 0.0
    whole = (np.zeros(2), np.full(2, side))
    window = (np.maximum(ends.min(axis=0) - extent - _PLAN_MARGIN, 0.0),
              np.minimum(ends.max(axis=0) + extent + _PLAN_MARGIN, side))
    for (lo, hi), res in ((whole, PLAN_RES), (window, PLAN_RES), (window, 1.0)):
        i0 = np.ceil((lo - goal) / res).astype(np.int64)
        i1 = np.floor((hi - goal) / res).astype(np.int64)
        shape = (int(i1[0] - i0[0] + 1), int(i1[1] - i0[1] + 1))
        if shape[0] * shape[1] <= PLAN_NODES:
            break
    else:
        return None
    if shape[0] <= 0 or shape[1] <= 0:
        return None
    gx, gy = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    nodes = goal + res * (np.stack([gx.ravel(), gy.ravel()], axis=1) + i0)
    free = np.all(nodes + rel.min(axis=0) >= 0.5 - _EPS, axis=1) & np.all(nodes + rel.max(axis=0) <= side - 0.5 + _EPS,
                                                                          axis=1)
    obs = obstacles.copy()
    obs[members] = False
    others = np.nonzero(obs & np.all((pos > lo - extent - NEAR) & (pos < hi + extent + NEAR), axis=1))[0]
    if len(others) and free.any():
        centres = (nodes[:, None, :] + rel[None, :, :]).reshape(-1, 2)
        hits = cKDTree(centres).query_ball_point(pos[others], NEAR)
        counts = [len(h) for h in hits]
        if sum(counts):
            c = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])
            o = np.repeat(others, counts)
            bad = footprints_overlap(centres[c], np.ones(len(c), dtype=bool), pos[o], box[o])
            free[c[bad] // len(members)] = False

    def index(pt: F64) -> int | None:
        k = np.round((pt - goal) / res).astype(np.int64) - i0
        if np.any(k < 0) or k[0] >= shape[0] or k[1] >= shape[1]:
            return None
        return int(k[0] * shape[1] + k[1])

    near_start = [index(start + d) for d in (np.zeros(2), np.array([res, 0.0]), np.array([-res, 0.0]),
                                                 np.array([0.0, res]), np.array([0.0, -res]))]
    begin = [k for k in near_start if k is not None and free[k]]
    goal_k = index(goal)
    if not begin or goal_k is None or not free[goal_k]:
        return None
    ends_k = [k for k in (index(goal + out), index(goal + 0.5 * out)) if k is not None and free[k]]
    prev = np.full(len(nodes), -1, dtype=np.int64)
    prev[begin[0]] = begin[0]
    todo = deque([begin[0]])
    found = None
    targets = set(ends_k) if ends_k else {goal_k}
    while todo:
        k = todo.popleft()
        if k in targets:
            found = k
            break
        x, y = divmod(k, shape[1])
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < shape[0] and 0 <= ny < shape[1]:
                nk = nx * shape[1] + ny
                if prev[nk] < 0 and free[nk]:
                    prev[nk] = k
                    todo.append(nk)
    if found is None:
        return None
    path = [found]
    while prev[path[-1]] != path[-1]:
        path.append(int(prev[path[-1]]))
    path.reverse()
    if found != goal_k:
        path.append(goal_k)
    # Only the corners: consecutive waypoints then lie on one axis.
    keep = [path[0]] + [b for a, b, c in zip(path, path[1:], path[2:])
                        if (c - b) != (b - a)] + [path[-1]] if len(path) > 1 else path
    return [np.asarray(nodes[k], dtype=np.float64) for k in keep]
