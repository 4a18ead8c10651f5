"""Rigid motion of a docked structure: a quarter turn about a pivot and a translation keep the
members' relative places (so every latch stays between facing faces), and a move that would
overlap another module or leave the arena moves nothing."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from ggc.sim.kinematic.rigid import heading_of_orientation, move_rigidly, orientation_of_heading, plan_carry
from ggc.sim.kinematic.state import F64, B


def world(extra: Sequence[tuple[float, float, bool]] = ()) -> tuple[F64, F64, B, B]:
    """A line of three squares facing north at (3, 5), (4, 5), (5, 5), then ``extra`` modules."""
    pts = [(3.0, 5.0, True), (4.0, 5.0, True), (5.0, 5.0, True), *extra]
    pos = np.array([(x, y) for x, y, _ in pts], dtype=np.float64)
    box = np.array([b for _, _, b in pts])
    th = np.full(len(pts), math.pi / 2)
    return pos, th, box, np.ones(len(pts), dtype=bool)


LINE = np.array([0, 1, 2])


def test_a_translation_moves_every_member_by_the_same_step() -> None:
    pos, th, box, alive = world()
    m = move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.1, -0.25]))
    assert m is not None
    assert np.array_equal(m.pos, pos[LINE] + [0.1, -0.25])
    assert np.allclose(np.diff(m.pos, axis=0), [[1.0, 0.0], [1.0, 0.0]], atol=1e-12)
    assert np.array_equal(m.th, th[LINE])
    assert np.array_equal(pos[LINE], [[3.0, 5.0], [4.0, 5.0], [5.0, 5.0]])  # the input is not changed


@pytest.mark.parametrize(("turns", "cells", "o"), [
    (1, [[4.0, 4.0], [4.0, 5.0], [4.0, 6.0]], 3),   # counter-clockwise: N now faces west
    (2, [[5.0, 5.0], [4.0, 5.0], [3.0, 5.0]], 2),
    (3, [[4.0, 6.0], [4.0, 5.0], [4.0, 4.0]], 1),
    (-1, [[4.0, 6.0], [4.0, 5.0], [4.0, 4.0]], 1),
])
def test_a_quarter_turn_about_the_pivot_is_exact(turns: int, cells: list[list[float]], o: int) -> None:
    pos, th, box, alive = world()
    m = move_rigidly(pos, th, box, alive, LINE, 10.0, turns=turns, pivot=1)
    assert m is not None
    assert np.array_equal(m.pos, np.array(cells))
    assert orientation_of_heading(m.th).tolist() == [o] * 3
    assert np.array_equal(m.th, heading_of_orientation(np.array([o] * 3)))


def test_a_turn_then_a_shift() -> None:
    pos, th, box, alive = world()
    m = move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([1.0, 0.0]), turns=1, pivot=0)
    assert m is not None
    assert np.array_equal(m.pos, [[4.0, 5.0], [4.0, 6.0], [4.0, 7.0]])


def test_a_move_onto_another_module_moves_nothing() -> None:
    # A square north of the middle member and a disc east of the line.
    pos, th, box, alive = world([(4.0, 6.2, True), (6.5, 5.0, False)])
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.0, 0.25])) is None
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.0, 0.19])) is not None
    # Touching is not overlapping: up to the square's face.
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.0, 0.2])) is not None
    # The disc (radius sqrt(2)/2 at 6.5): the last member's face may come to 6.5 - 0.707.
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.3, 0.0])) is None
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.25, 0.0])) is not None
    # A turn that would swing a member onto the square north of the pivot.
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, turns=1, pivot=1) is None


def test_dead_modules_and_members_are_not_obstacles() -> None:
    pos, th, box, alive = world([(4.0, 6.2, True)])
    alive[3] = False
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.0, 0.5])) is not None
    # The members themselves never block the move (the line slides along itself).
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([0.5, 0.0])) is not None


def test_a_move_out_of_the_arena_moves_nothing() -> None:
    pos, th, box, alive = world()
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([-2.5, 0.0])) is not None
    assert move_rigidly(pos, th, box, alive, LINE, 10.0, shift=np.array([-2.6, 0.0])) is None
    assert move_rigidly(pos, th, box, alive, LINE, 5.4, shift=np.array([0.0, 0.0])) is None


def test_what_cannot_move_rigidly_is_refused() -> None:
    pos, th, box, alive = world([(8.0, 8.0, False)])
    with pytest.raises(ValueError, match="square"):
        move_rigidly(pos, th, box, alive, np.array([0, 3]), 10.0)
    with pytest.raises(ValueError, match="pivot"):
        move_rigidly(pos, th, box, alive, LINE, 10.0, turns=1)
    with pytest.raises(ValueError, match="pivot"):
        move_rigidly(pos, th, box, alive, LINE, 10.0, turns=1, pivot=3)
    with pytest.raises(ValueError, match="member"):
        move_rigidly(pos, th, box, alive, np.array([], dtype=np.int64), 10.0)


def test_a_carry_plan_goes_round_what_stands_in_the_way() -> None:
    # A pair (pilot 0 at (2, 5), member 1 south of it) and a wall of squares at x = 5 from
    # y = 2 to 8; the goal (8, 5) lies beyond it, docking at a module east of the goal.
    pts = [(2.0, 5.0, True), (2.0, 4.0, True), *[(5.0, float(y), True) for y in range(2, 9)], (9.0, 5.0, True)]
    pos = np.array([(x, y) for x, y, _ in pts])
    box = np.array([b for _, _, b in pts])
    th = np.full(len(pts), math.pi / 2)
    alive = np.ones(len(pts), dtype=bool)
    pair = np.array([0, 1])
    out = np.array([-1.0, 0.0])                 # the goal's face is east: the slide comes from the west
    path = plan_carry(pos, box, alive, pair, 0, np.array([8.0, 5.0]), out, 12.0)
    assert path is not None
    assert np.array_equal(path[-1], [8.0, 5.0]) and np.array_equal(path[-2], [7.0, 5.0])
    # Every stretch but the first lies on an axis, and the structure is free all along it.
    here = pos[0]
    for k, wp in enumerate(path):
        if k:
            assert np.count_nonzero(wp != path[k - 1]) == 1
        for t in np.linspace(0.0, 1.0, 21):
            at = here + t * (wp - here)
            assert move_rigidly(pos, th, box, alive, pair, 12.0, shift=at - pos[0]) is not None
        here = wp
    # The approach point beyond the wall is reached round its end (y > 8.5 or y < 1.5 for the pair).
    assert any(wp[1] >= 9.0 or wp[1] <= 1.5 for wp in path)


def test_no_carry_plan_where_no_way_is_free() -> None:
    pos, th, box, alive = world([(6.0, 5.0, True)])
    line = np.array([0, 1, 2])
    out = np.array([-1.0, 0.0])
    # The docking cell outside the arena, or taken by another module.
    assert plan_carry(pos, box, alive, line, 2, np.array([9.8, 5.0]), out, 10.0) is None
    assert plan_carry(pos, box, alive, line, 2, np.array([6.0, 5.0]), out, 10.0) is None
    # Walled in: a ring of squares round the line.
    ring = [(float(x), float(y), True) for x in range(1, 8) for y in (3, 7)] + [(1.0, 4.0, True), (1.0, 5.0, True),
                                                                              (1.0, 6.0, True), (7.0, 4.0, True),
                                                                              (7.0, 5.0, True), (7.0, 6.0, True)]
    pos, th, box, alive = world(ring)
    assert plan_carry(pos, box, alive, line, 2, np.array([5.0, 8.5]), np.array([0.0, -1.0]), 10.0) is None
    assert plan_carry(pos, box, alive, line, 2, np.array([5.0, 5.5]), np.array([0.0, -1.0]), 10.0) is not None
