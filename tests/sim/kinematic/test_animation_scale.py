"""Animations of large swarms: a frame is captured with whole-column passes and drawn as two
matplotlib artists, giving what the per-module loop and one patch per module gave; long
recordings of many modules keep fewer frames."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.patches import Rectangle
from matplotlib.transforms import Affine2D

from ggc.pipeline import compile_source
from ggc.sim.engine import ASAParams
from ggc.sim.kinematic import KinematicParams, World
from ggc.sim.kinematic.animation import (
    DECOMPOSING,
    MAX_POSES,
    MIN_FRAMES,
    STATE_COLOURS,
    STRUCTURE_COLOURS,
    Recording,
    draw_frame,
    frame_cap,
)
from ggc.sim.kinematic.state import DOCKED
from tests.conftest import GRAMMARS


def reference_row(w: World) -> list[float]:
    """A frame's poses as the per-module loop made them."""
    colour = np.where(w.sid >= 0, DOCKED, w.beh).astype(np.int64)
    for s in w.structures.values():
        colour[s.members] = -1 if s.decomposing else 5 + s.sid % len(STRUCTURE_COLOURS)
    row: list[float] = []
    for i in range(w.n):
        row.extend((round(float(w.pos[i, 0]), 3), round(float(w.pos[i, 1]), 3),
                    round(float(w.th[i]) if w.sid[i] < 0 else math.pi / 2, 3), int(colour[i])))
    return row


def test_frames_and_drawings_equal_the_per_module_ones() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    kp = KinematicParams()
    w = World(rs, 120, kp, 2, ASAParams(msi=20.0))
    rec = Recording(side=kp.arena_side(120), n=120)
    docked = False
    for _ in range(1500):
        w.step()
        if w.steps % 100 == 0:
            rec.capture(w)
            assert rec.frames[-1] == reference_row(w)
            docked |= bool(w.structures)
    assert docked
    fig, ax = plt.subplots()
    k = len(rec.frames) - 1
    draw_frame(ax, rec, k)
    f = np.array(rec.frames[k]).reshape(-1, 4)
    (squares,) = [c for c in ax.collections if len(c.get_paths()) == rec.n]
    for (x, y, th, c), path, face in zip(f, squares.get_paths(), squares.get_facecolors()):
        r = Rectangle((x - 0.45, y - 0.45), 0.9, 0.9)
        want = Affine2D().rotate_around(x, y, th - math.pi / 2).transform(r.get_verts()[:4])
        assert np.allclose(path.vertices[:4], want, atol=1e-12)
        col = DECOMPOSING if c < 0 else STATE_COLOURS[int(c)] if c < 5 else STRUCTURE_COLOURS[int(c) - 5]
        assert np.allclose(face, matplotlib.colors.to_rgba(col))
    lines = [c for c in ax.collections if c is not squares]
    assert sum(len(c.get_segments()) for c in lines) == len(rec.edges[k]) // 2 > 0
    plt.close(fig)


def test_large_swarms_keep_fewer_frames() -> None:
    assert frame_cap(600, 23) == 600 and frame_cap(600, 1000) == 600
    assert frame_cap(600, 10_000) == MAX_POSES // 10_000 < 600
    assert frame_cap(300, 10 ** 7) == MIN_FRAMES and frame_cap(16, 10 ** 7) == 16
