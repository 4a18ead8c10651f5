"""Footprints and collisions: no two modules ever overlap, and no module leaves the arena.

A free module that may turn is its circumscribed disc (radius :data:`R_DISC`), so that no
heading lets its square overlap anything; a module held still for a docking, sliding along a
port axis, or in a structure is its axis-aligned unit square (``box``). Every function here
reads positions and footprints only; none draws a random number except :func:`place_modules`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree  # type: ignore[import-untyped]

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import ARENA_TOO_SMALL
from ggc.sim.kinematic.neighbours import CellIndex
from ggc.sim.kinematic.state import F64, I64, B

__all__ = ["R_DISC", "NEAR", "footprints_overlap", "overlapping_pairs", "conflicts",
           "reject_overlapping_moves", "footprint_clear", "disc_touches_structure",
           "cell_occupied_by_structure", "place_modules"]

#: Radius of a turning module's footprint: the disc circumscribing its unit square.
R_DISC = math.sqrt(2.0) / 2.0
#: Centre distance below which two footprints may overlap (2 R_DISC, with a margin).
NEAR = 2.0 * R_DISC + 1e-6
_EPS = 1e-9
#: Rounds of move rejection per step; each round only reverts, so far fewer are ever needed.
_REJECTION_ROUNDS = 64


def footprints_overlap(pa: F64, ba: B, pb: F64, bb: B) -> B:
    """Whether footprints overlap, pair by pair (discs of radius R_DISC where ``ba``/``bb`` is
    false, else axis-aligned unit squares); touching is not overlapping."""
    d = np.abs(pa - pb)
    both_box = ba & bb
    both_disc = ~ba & ~bb
    box_box = (d[:, 0] < 1.0 - _EPS) & (d[:, 1] < 1.0 - _EPS)
    disc_disc = d[:, 0] ** 2 + d[:, 1] ** 2 < (2 * R_DISC) ** 2 - _EPS
    gx = np.maximum(d[:, 0] - 0.5, 0.0)
    gy = np.maximum(d[:, 1] - 0.5, 0.0)
    disc_box = gx * gx + gy * gy < R_DISC ** 2 - _EPS
    return np.where(both_box, box_box, np.where(both_disc, disc_disc, disc_box))


def overlapping_pairs(pos: F64, box: B) -> list[tuple[int, int]]:
    """Every pair (i < j) of modules whose footprints overlap, ascending (empty: the invariant
    holds)."""
    pairs = cKDTree(pos).query_pairs(NEAR, output_type="ndarray")
    if not len(pairs):
        return []
    i, j = pairs[:, 0], pairs[:, 1]
    hit = footprints_overlap(pos[i], box[i], pos[j], box[j])
    return sorted((int(a), int(b)) for a, b in zip(i[hit], j[hit]))


def conflicts(pos: F64, box: B, movers: B, side: float) -> B:
    """Modules among ``movers`` whose footprint (at ``pos``, square where ``box``) overlaps
    another's or leaves the ``side`` x ``side`` arena."""
    bad = np.zeros(len(pos), dtype=bool)
    half = np.where(box, 0.5, R_DISC)
    out = ((pos[:, 0] < half - _EPS) | (pos[:, 0] > side - half + _EPS)
           | (pos[:, 1] < half - _EPS) | (pos[:, 1] > side - half + _EPS))
    bad |= out & movers
    pairs = cKDTree(pos).query_pairs(NEAR, output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        keep = movers[i] | movers[j]
        i, j = i[keep], j[keep]
        hit = footprints_overlap(pos[i], box[i], pos[j], box[j])
        bad[i[hit & movers[i]]] = True
        bad[j[hit & movers[j]]] = True
    return bad


def reject_overlapping_moves(old_pos: F64, old_th: F64, old_box: B,
                             new_pos: F64, new_th: F64, new_box: B, side: float) -> B:
    """Revert the proposed moves (``new_*``, changed in place) that overlap or leave the arena,
    round after round, until the configuration is overlap-free; returns the modules whose move
    was rejected. Given an overlap-free ``old_*``, this terminates: reverting only ever
    restores an overlap-free footprint. A rejected module keeps its new heading unless it was
    square (a square's heading is its footprint)."""
    movers = np.any(new_pos != old_pos, axis=1) | (new_box != old_box)
    rejected = np.zeros(len(old_pos), dtype=bool)
    for _ in range(_REJECTION_ROUNDS):
        bad = conflicts(new_pos, new_box, movers, side)
        if not bad.any():
            break
        new_pos[bad] = old_pos[bad]
        new_box[bad] = old_box[bad]
        new_th[bad & old_box] = old_th[bad & old_box]
        movers &= ~bad
        rejected |= bad
    return rejected


def footprint_clear(pos: F64, box: B, side: float, k: int, at: F64, as_box: bool,
                    index: CellIndex | None = None) -> bool:
    """Whether module k's footprint at ``at`` (a square if ``as_box``) would be inside the arena
    and overlap no other module's. ``index`` (built from ``pos``) gives the candidates near
    ``at`` instead of a scan of all modules; the answer is the same."""
    half = 0.5 if as_box else R_DISC
    if not (half - _EPS <= at[0] <= side - half + _EPS and half - _EPS <= at[1] <= side - half + _EPS):
        return False
    if index is None:
        d = np.abs(pos - at)
        near = np.nonzero((d[:, 0] < NEAR) & (d[:, 1] < NEAR))[0]
    else:
        near = index.in_box(at - NEAR, at + NEAR)
        d = np.abs(pos[near] - at)
        near = near[(d[:, 0] < NEAR) & (d[:, 1] < NEAR)]
    near = near[near != k]
    if not len(near):
        return True
    hit = footprints_overlap(np.broadcast_to(at, (len(near), 2)), np.full(len(near), as_box),
                             pos[near], box[near])
    return not bool(hit.any())


def disc_touches_structure(pos: F64, sid: I64, point: F64) -> bool:
    """Whether a disc at ``point`` would overlap a structure module (``sid`` >= 0)."""
    d = np.abs(pos - point)
    gx = np.maximum(d[:, 0] - 0.5, 0.0)
    gy = np.maximum(d[:, 1] - 0.5, 0.0)
    return bool(np.any((gx * gx + gy * gy < R_DISC ** 2) & (sid >= 0)))


def cell_occupied_by_structure(pos: F64, sid: I64, cell: F64) -> bool:
    """Whether a structure module (``sid`` >= 0) overlaps the unit cell centred at ``cell``."""
    d = np.abs(pos - cell)
    return bool(np.any((d[:, 0] < 0.5) & (d[:, 1] < 0.5) & (sid >= 0)))


def place_modules(rng: np.random.Generator, n: int, side: float) -> F64:
    """Centres of ``n`` discs placed uniformly at random, one after another, in the arena with
    no two overlapping (rejection sampling on a grid of spacing NEAR).

    Raises :class:`GgcError` (``arena-too-small``) when a module finds no room in 10,000 draws.
    """
    lo, hi = R_DISC + 0.01, side - R_DISC - 0.01
    placed: list[tuple[float, float]] = []
    grid: dict[tuple[int, int], list[int]] = {}
    for i in range(n):
        for _ in range(10_000):
            x, y = rng.uniform(lo, hi, 2)
            gx, gy = int(x // NEAR), int(y // NEAR)
            ok = True
            for ax in (gx - 1, gx, gx + 1):
                for ay in (gy - 1, gy, gy + 1):
                    for j in grid.get((ax, ay), ()):
                        px, py = placed[j]
                        if (px - x) ** 2 + (py - y) ** 2 < NEAR ** 2:
                            ok = False
            if ok:
                break
        else:
            raise GgcError(Diagnostic(f"cannot place {n} modules in a {side:g} x {side:g} arena",
                                      ARENA_TOO_SMALL, hint="enlarge the arena"))
        grid.setdefault((gx, gy), []).append(i)
        placed.append((float(x), float(y)))
    return np.array(placed)
