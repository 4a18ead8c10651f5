"""Footprints and collisions on their own: overlap tests, the rejection of moves until the
configuration is overlap-free, and the initial placement."""

from __future__ import annotations

import numpy as np
import pytest

from ggc.diagnostics import GgcError
from ggc.sim.kinematic.collision import (
    NEAR,
    R_DISC,
    footprint_clear,
    footprints_overlap,
    overlapping_pairs,
    place_modules,
    reject_overlapping_moves,
)


def test_footprint_overlap() -> None:
    p = np.array([[0.0, 0.0]] * 6)
    q = np.array([[1.0, 0.0], [0.99, 0.0], [2 * R_DISC - 1e-3, 0.0], [2 * R_DISC + 1e-3, 0.0],
                  [0.5 + R_DISC - 1e-3, 0.0], [0.5 + R_DISC + 1e-3, 0.0]])
    box_a = np.array([True, True, False, False, True, True])
    box_b = np.array([True, True, False, False, False, False])
    assert footprints_overlap(p, box_a, q, box_b).tolist() == [False, True, True, False, True, False]


def test_rejection_reverts_until_overlap_free() -> None:
    side = 10.0
    # 0 moves towards 1's old place, 1 into stationary 2, 3 out of the arena, 4 freely.
    old_pos = np.array([[2.5, 2.0], [4.5, 2.0], [6.0, 2.0], [1.0, 8.0], [8.0, 8.0]])
    new_pos = np.array([[3.6, 2.0], [5.2, 2.0], [6.0, 2.0], [0.5, 8.0], [8.1, 8.0]])
    old_box = np.array([False, True, True, False, False])
    new_box = old_box.copy()
    old_th = np.zeros(5)
    new_th = np.full(5, 0.3)
    assert overlapping_pairs(old_pos, old_box) == []
    rejected = reject_overlapping_moves(old_pos, old_th, old_box, new_pos, new_th, new_box, side)
    # 1's move overlaps 2; once it is reverted, 0's move overlaps 1 (a second round).
    assert rejected.tolist() == [True, True, False, True, False]
    assert new_pos.tolist() == [[2.5, 2.0], [4.5, 2.0], [6.0, 2.0], [1.0, 8.0], [8.1, 8.0]]
    assert overlapping_pairs(new_pos, new_box) == []
    # A rejected square gets its heading back (its footprint); a rejected disc keeps the turn.
    assert new_th.tolist() == [0.3, 0.0, 0.3, 0.3, 0.3]


def test_rejection_reverts_a_footprint_change() -> None:
    # A square turning back into a disc next to another square would overlap it.
    old_pos = np.array([[3.0, 3.0], [4.0, 3.0]])
    old_box = np.array([True, True])
    new_pos, new_box, new_th = old_pos.copy(), np.array([False, True]), np.zeros(2)
    rejected = reject_overlapping_moves(old_pos, np.zeros(2), old_box, new_pos, new_th, new_box, 10.0)
    assert rejected.tolist() == [True, False] and new_box.tolist() == [True, True]


def test_footprint_clear() -> None:
    pos = np.array([[3.0, 3.0], [4.0, 3.0]])
    box = np.array([True, True])
    assert footprint_clear(pos, box, 10.0, 1, pos[1], True)  # itself does not count
    assert not footprint_clear(pos, box, 10.0, 1, pos[1], False)  # as a disc it overlaps 0
    # Module 1 as a disc next to square 0, just clear of it and just not.
    assert footprint_clear(pos, box, 10.0, 1, pos[0] + (0.5 + R_DISC + 1e-3, 0.0), False)
    assert not footprint_clear(pos, box, 10.0, 1, pos[0] + (0.5 + R_DISC - 1e-3, 0.0), False)
    assert not footprint_clear(pos, box, 10.0, 1, np.array([9.5, 3.0]), False)  # a wall
    assert footprint_clear(pos, box, 10.0, 1, np.array([9.5, 3.0]), True)


def test_placement_is_overlap_free_inside_the_arena_and_seeded() -> None:
    side = 10.0
    a = place_modules(np.random.Generator(np.random.PCG64(1)), 20, side)
    assert a.shape == (20, 2)
    assert np.all((a >= R_DISC) & (a <= side - R_DISC))
    d = np.hypot(*(a[:, None, :] - a[None, :, :]).transpose(2, 0, 1))
    assert np.all(d[np.triu_indices(20, 1)] >= NEAR)
    assert np.array_equal(a, place_modules(np.random.Generator(np.random.PCG64(1)), 20, side))
    assert not np.array_equal(a, place_modules(np.random.Generator(np.random.PCG64(2)), 20, side))
    with pytest.raises(GgcError, match="cannot place"):
        place_modules(np.random.Generator(np.random.PCG64(1)), 40, 5.0)
