"""Path plans on their own: the distance field leads round obstacles to the goal, and reports
when nothing of it is within reach."""

from __future__ import annotations

import numpy as np

from ggc.sim.kinematic.collision import R_DISC
from ggc.sim.kinematic.planning import LOOKAHEAD, PLAN_CLEAR, plan_path


def _gap(point: np.ndarray, squares: np.ndarray) -> float:
    """Distance from ``point`` to the nearest of the unit squares centred at ``squares``."""
    d = np.maximum(np.abs(squares - point) - 0.5, 0.0)
    return float(np.min(np.hypot(d[:, 0], d[:, 1])))


def test_the_plan_leads_round_a_wall() -> None:
    side = 10.0
    goal, start = np.array([5.0, 2.0]), np.array([1.0, 2.0])
    # Squares from the bottom wall to y = 5.25, placed so that lattice points next to them are
    # 0.75 from their edges: clear for a disc (R_DISC), not with the plan's clearance.
    wall = np.array([[3.25, y + 0.75] for y in range(5)])
    f = plan_path(goal, np.vstack([wall, start[None, :]]), wall, side)
    at, path = start, [start]
    for _ in range(100):
        wp = f.waypoint(at)
        assert wp is not None
        assert _gap(wp, wall) >= R_DISC + PLAN_CLEAR - 1e-9  # a disc there keeps its clearance
        assert float(np.hypot(*(wp - at))) <= LOOKAHEAD + 1e-9
        at = wp
        path.append(at)
        if np.array_equal(at, goal):
            break
    assert np.array_equal(at, goal)
    # Round the top of the wall, not through it: the way is longer than the straight line.
    assert max(p[1] for p in path) > 5.25 + R_DISC + PLAN_CLEAR
    assert sum(float(np.hypot(*(b - a))) for a, b in zip(path, path[1:])) > 2 * 4.0


def test_no_waypoint_when_the_mover_is_walled_in() -> None:
    goal, start = np.array([7.0, 5.0]), np.array([2.5, 5.0])
    ring = np.array([start + (dx, dy) for dx in (-1.5, -0.5, 0.5, 1.5) for dy in (-1.5, -0.5, 0.5, 1.5)
                     if max(abs(dx), abs(dy)) == 1.5])
    f = plan_path(goal, np.vstack([ring, start[None, :]]), ring, 10.0)
    assert f.waypoint(start) is None
    assert f.waypoint(goal + (2.0, 0.0)) is not None
