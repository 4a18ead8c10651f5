"""The per-module state of a kinematic world: one numpy array per quantity, indexed by module.

Every part of the world (motion, docking, structures, ASA) reads and writes these arrays; a
structure's own bookkeeping lives in :mod:`ggc.sim.kinematic.assembly`. The arrays ``pos``,
``th`` and ``box`` are replaced (not updated in place) once per step, after the moves are
resolved, so a part keeps the :class:`Modules` object, never one of its arrays.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ggc.layout.grid import STEP

__all__ = ["Modules", "BEHAVIOUR_NAMES", "X", "W", "APPROACH", "DOCKIN", "LEAVE", "DOCKED"]

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
B = npt.NDArray[np.bool_]

# Behaviours: the thesis's stationary (X) and wandering (W) sub-states of a free module, the
# three phases of docking and leaving, and membership of a structure.
X, W, APPROACH, DOCKIN, LEAVE, DOCKED = 0, 1, 2, 3, 4, 5
BEHAVIOUR_NAMES = ("stationary", "wandering", "approaching", "docking", "leaving", "docked")


class Modules:
    """The state arrays of ``n`` modules.

    ``pos`` (centres), ``th`` (headings), ``box`` (footprint: the axis-aligned unit square if
    set, else the circumscribed disc), ``beh`` (behaviour), ``timer`` (time left in X or W),
    ``label`` (label code), ``sid`` (structure, -1: free), ``node`` (target node, -1: free),
    ``port_used`` and ``port_reserved`` (per port N E S W: docked, and the module approaching
    it or -1), ``held_by`` (the module approaching this held seed module, or -1), ``distance``
    (driven so far) and ``bounced`` (a move was rejected last step). The docking attempt of an
    approaching module: ``a_target``, ``a_rule``, ``a_dir`` (port of the target, world
    direction), ``a_cell`` (docking cell), ``a_point`` (approach point), ``a_deadline``,
    ``a_sid`` (the target's structure, -1: a seed), ``a_blocked`` (consecutive steps blocked).
    A leaving module: ``l_dir`` (direction it slides out), ``l_slid`` (distance slid so far),
    ``l_stuck`` (time blocked).
    """

    __slots__ = ("n", "pos", "th", "box", "beh", "timer", "label", "sid", "node", "port_used",
                 "port_reserved", "held_by", "distance", "bounced", "a_target", "a_rule", "a_dir",
                 "a_cell", "a_point", "a_deadline", "a_sid", "a_blocked", "l_dir", "l_slid", "l_stuck")

    def __init__(self, n: int, heading: F64, free_label: int) -> None:
        self.n = n
        self.pos: F64 = np.zeros((n, 2))
        self.th: F64 = heading
        self.box: B = np.zeros(n, dtype=bool)
        self.beh: I64 = np.zeros(n, dtype=np.int64)
        self.timer: F64 = np.zeros(n)
        self.label: I64 = np.full(n, free_label, dtype=np.int64)
        self.sid: I64 = np.full(n, -1, dtype=np.int64)
        self.node: I64 = np.full(n, -1, dtype=np.int64)
        self.port_used: B = np.zeros((n, 4), dtype=bool)
        self.port_reserved: I64 = np.full((n, 4), -1, dtype=np.int64)
        self.held_by: I64 = np.full(n, -1, dtype=np.int64)
        self.distance: F64 = np.zeros(n)
        self.bounced: B = np.zeros(n, dtype=bool)
        self.a_target: I64 = np.full(n, -1, dtype=np.int64)
        self.a_rule: I64 = np.full(n, -1, dtype=np.int64)
        self.a_dir: I64 = np.zeros(n, dtype=np.int64)
        self.a_cell: F64 = np.zeros((n, 2))
        self.a_point: F64 = np.zeros((n, 2))
        self.a_deadline: F64 = np.zeros(n)
        self.a_sid: I64 = np.full(n, -1, dtype=np.int64)
        self.a_blocked: I64 = np.zeros(n, dtype=np.int64)
        self.l_dir: I64 = np.zeros(n, dtype=np.int64)
        self.l_slid: F64 = np.zeros(n)
        self.l_stuck: F64 = np.zeros(n)

    def start_leaving(self, i: int, d: int) -> None:
        """Module i starts sliding out along world direction d, square to that axis."""
        self.beh[i] = LEAVE
        self.box[i] = True
        self.th[i] = math.atan2(STEP[d][1], STEP[d][0])
        self.l_dir[i] = d
        self.l_slid[i] = 0.0
        self.l_stuck[i] = 0.0
