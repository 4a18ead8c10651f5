"""Docking approaches on their own, in both the Python and the native world (byte-identical):
a docking cell at the end of a corridor one module wide is reached along the corridor (a
polyline of axis moves), from outside the structure and from inside its pocket; a path plan
whose first window holds no way round a wall grows until it does. Invariants (no overlap) are
checked every step."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from ggc.pipeline import compile_source
from ggc.sim.kinematic.controller import DRIVE_GOTO, STATUS_BUSY, STATUS_DONE, Controller, load_controller
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.planning import plan_path
from ggc.sim.kinematic.swarm import SwarmWorld
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files

#: snake20's first 13 cells as ``ggc firmware`` lays them out (a 4 x 5 box folded inwards):
#: the next cell, (2, 1), lies at the end of a corridor one module wide that bends once
#: (the column x = 1 open at the bottom, then one step east).
SNAKE13 = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4), (3, 4), (3, 3), (3, 2), (3, 1), (3, 0), (2, 0)]


@pytest.fixture(scope="module")
def controller(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw")
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    for name, text in firmware_files(rs, "snake5.gg").items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


def _world(ctl: Controller, squares: list[tuple[float, float]], mover: tuple[float, float], side: float,
           native: bool) -> SwarmWorld:
    """Square modules standing still at ``squares`` and one disc (the last module) at ``mover``."""
    w = SwarmWorld(ctl, len(squares) + 1, KinematicParams(arena=side), 1, check="raise")
    if not native:
        w.native = None
    w.pos[:] = [*squares, mover]
    w.th[:] = math.pi / 2
    w.box[:] = True
    w.box[-1] = False
    return w


def _goto(w: SwarmWorld, goal: tuple[float, float], port: int, limit: int) -> npt.NDArray[np.float64]:
    """The last module drives to ``goal``, facing north, docking with own port ``port``; the
    path it took (one point a step)."""
    i = w.n - 1
    out = w.hal_out
    out["drive_new"] = 0
    out["drive_new"][i] = 1
    out["drive"][i] = DRIVE_GOTO
    out["goal_x"][i], out["goal_y"][i] = round(goal[0] * 1000), round(goal[1] * 1000)
    out["goal_o"][i] = 0
    out["port"][i] = port
    w._drive_commands()
    path = [w.pos[i].copy()]
    for _ in range(limit):
        if w.d_status[i] != STATUS_BUSY:
            break
        w._move()
        w._check_world(w.link.copy())
        path.append(w.pos[i].copy())
    return np.array(path)


def _both(ctl: Controller, squares: list[tuple[float, float]], mover: tuple[float, float], side: float,
          goal: tuple[float, float], port: int, limit: int) -> tuple[SwarmWorld, npt.NDArray[np.float64]]:
    runs = []
    for native in (True, False):
        w = _world(ctl, squares, mover, side, native)
        runs.append((w, _goto(w, goal, port, limit)))
    (a, pa), (b, pb) = runs
    assert np.array_equal(pa, pb)
    for name in ("pos", "th", "box", "d_status", "d_phase", "d_from", "d_reach", "d_bends", "d_leg", "d_bend_dir",
                 "d_bend_len", "d_goal", "bounced"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    return b, pb


@pytest.mark.parametrize("mover", [(6.5, 1.0), (6.5, 10.5)], ids=["from below", "from above"])
def test_a_cell_at_the_end_of_a_corridor_is_reached_along_it(controller, mover) -> None:
    o = np.array([5.0, 4.0])
    squares = [tuple(o + c) for c in SNAKE13]
    goal = tuple(o + (2.0, 1.0))
    probe = _world(controller, squares, mover, 16.0, False)
    probe.d_goal[-1], probe.d_port[-1], probe.d_o[-1] = goal, 2, 0
    assert probe._line_up(probe.n - 1) is None  # no straight line-up: the corridor bends
    w, path = _both(controller, squares, mover, 16.0, goal, 2, 2000)
    i = w.n - 1
    assert w.d_status[i] == STATUS_DONE and np.abs(w.pos[i] - goal).max() < 1e-9 and w.box[i]
    assert w.d_bends[i] == 1 and w.d_leg[i] == 0 and w.violations == []
    # Up the column x = 1 as a square (between the squares of x = 0 and x = 2), then east.
    assert np.any(np.all(np.abs(path - (o + (1.0, 1.0))) < 1e-9, axis=1))


def test_a_module_inside_the_pocket_docks_from_there(controller) -> None:
    """Before the cell at (2, 0) closed it, the pocket was open two wide: a module that came
    in stays inside (its disc cannot pass the column one wide); it lines up inside."""
    o = np.array([5.0, 4.0])
    squares = [tuple(o + c) for c in SNAKE13]
    goal = tuple(o + (2.0, 1.0))
    w, path = _both(controller, squares, tuple(o + (1.5, 2.6)), 16.0, goal, 2, 2000)
    i = w.n - 1
    assert w.d_status[i] == STATUS_DONE and np.abs(w.pos[i] - goal).max() < 1e-9
    assert w.d_bends[i] == 1 and path[:, 1].min() >= o[1] + 1.0 - 1e-9  # it never left the pocket


def test_the_plan_goes_round_a_wall_beyond_its_first_window(controller) -> None:
    """A wall of 30 modules between the mover and its docking cell: the first window (the
    mover, the approach point and what lies within PLAN_AROUND of it, with PLAN_MARGIN to spare)
    holds no way round; the grown one does, and the module docks."""
    wall = [(10.0, 1.0 + y) for y in range(30)]
    partner = (21.0, 15.0)
    mover = (5.0, 15.0)
    goal = (20.0, 15.0)
    ap = np.array([18.75, 15.0])  # the straight line-up's approach point, away from the partner
    obstacles = np.array([*wall, partner])
    first = plan_path(ap, np.vstack([mover, partner]), obstacles, 40.0)
    assert first.waypoint(np.array(mover)) is None
    w, path = _both(controller, [*wall, partner], mover, 40.0, goal, 1, 6000)
    i = w.n - 1
    assert w.d_status[i] == STATUS_DONE and np.abs(w.pos[i] - goal).max() < 1e-9
    assert path[:, 1].max() > 30.5  # round the top of the wall
    assert w.d_bends[i] == 0 and float(w.d_reach[i]) == 1.25
