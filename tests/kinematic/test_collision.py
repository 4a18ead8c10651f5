"""Footprints and collisions on their own."""

from __future__ import annotations

import numpy as np

from ggc.sim.kinematic.collision import R_DISC, footprints_overlap


def test_footprint_overlap() -> None:
    p = np.array([[0.0, 0.0]] * 6)
    q = np.array([[1.0, 0.0], [0.99, 0.0], [2 * R_DISC - 1e-3, 0.0], [2 * R_DISC + 1e-3, 0.0],
                  [0.5 + R_DISC - 1e-3, 0.0], [0.5 + R_DISC + 1e-3, 0.0]])
    box_a = np.array([True, True, False, False, True, True])
    box_b = np.array([True, True, False, False, False, False])
    assert footprints_overlap(p, box_a, q, box_b).tolist() == [False, True, True, False, True, False]
