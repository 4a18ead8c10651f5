"""The drive primitives' constants of the firmware world (docs/kinematic.md, "The firmware
world"), shared by its Python methods (:mod:`ggc.sim.kinematic.swarm`) and its native step
(:mod:`ggc.sim.kinematic.native_world`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["wander", "wander_turns", "APPROACH_OFFSET", "APPROACH_STEP", "APPROACH_FAR", "APPROACH_TOL", "TOUCH_TOL", "REPLAN_BLOCKED",
           "PLAN_AROUND", "GOTO_STUCK", "LEAVE_DIST", "LEAVE_STUCK", "LINE_FAR", "LINE_LEGS", "LINE_TRIES"]

#: The approach point lies at least this far from the docking cell (units); where a disc does
#: not fit there, it moves out in steps of APPROACH_STEP, to at most APPROACH_FAR (the last
#: stretch is slid as a square, which fits beside structure modules where a turning disc does
#: not; :meth:`SwarmWorld._line_up`).
APPROACH_OFFSET = 1.25
APPROACH_STEP = 0.25
APPROACH_FAR = 4.0
#: Where no straight line-up exists (a docking cell at the end of a corridor one module wide,
#: which a compact layout makes), the slide follows the corridor: a polyline of at most
#: LINE_LEGS axis moves on a lattice of spacing APPROACH_STEP within LINE_FAR (units, per
#: axis) of the docking cell, to a point where a disc fits and from where a disc can leave;
#: at most LINE_TRIES such points are checked against a path plan, nearest first
#: (:meth:`SwarmWorld._corridor`).
LINE_FAR = 8.0
LINE_LEGS = 4
LINE_TRIES = 8
#: How close to the approach point counts as there (units).
APPROACH_TOL = 0.2
#: Faces this close count as touching (units).
TOUCH_TOL = 0.02
#: Steps a GOTO may be blocked before it plans again; seconds it may be blocked in all.
REPLAN_BLOCKED = 15
#: A path plan's window covers the square modules this close to the goal (units, per axis).
PLAN_AROUND = 6.0
GOTO_STUCK = 20.0
#: A LEAVE slides this far (units) and gives up after this long blocked (s).
LEAVE_DIST = 1.0
LEAVE_STUCK = 3.0


def wander_turns(rng: np.random.Generator, p: Any, bounced: npt.NDArray[np.bool_]) -> npt.NDArray[np.float64]:
    """The wanderers' turns this step (``bounced``: which of them bounced at the last one;
    ``p``: the world's KinematicParams): a random walk of the heading, and a fresh random
    heading after a bounce. Both the Python and the native world draw them here, in one call
    for each kind and for every wanderer, so that they draw from ``rng`` in the same order."""
    k = len(bounced)
    turn = rng.normal(0.0, p.turn_noise * math.sqrt(p.dt), k)
    return np.where(bounced, rng.uniform(-math.pi, math.pi, k), turn)


def wander(rng: np.random.Generator, p: Any, wand: npt.NDArray[np.bool_], th0: npt.NDArray[np.float64],
           bounced: npt.NDArray[np.bool_], pos: npt.NDArray[np.float64], th: npt.NDArray[np.float64],
           box: npt.NDArray[np.bool_]) -> None:
    """The wanderers' (``wand``) step into ``pos``, ``th``, ``box``: each turns from its heading
    ``th0`` (:func:`wander_turns`) and steps forward as a disc at ``p.speed``, with libm's cos and
    sin (math's; numpy's vector code may differ in the last bit), as the native world does."""
    th[wand] = th0[wand] + wander_turns(rng, p, bounced[wand])
    box[wand] = False
    heading = th[wand].tolist()
    step = p.speed * p.dt
    pos[wand, 0] += step * np.array([math.cos(t) for t in heading], dtype=np.float64)
    pos[wand, 1] += step * np.array([math.sin(t) for t in heading], dtype=np.float64)
