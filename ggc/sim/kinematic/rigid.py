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
from dataclasses import dataclass

import numpy as np

from ggc.sim.kinematic.collision import NEAR, footprints_overlap
from ggc.sim.kinematic.state import F64, I64, B

__all__ = ["RigidMove", "move_rigidly", "heading_of_orientation", "orientation_of_heading"]

_EPS = 1e-9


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
