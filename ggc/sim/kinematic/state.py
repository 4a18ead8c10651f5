"""The reference controller's per-module state: one numpy array per quantity, indexed by module.

Positions, headings, footprints and latches are the world's (the HAL's inputs); what is here is
what the modules decide with: behaviour, timers, labels, structure membership, port use and
the docking attempt under way. A structure's own bookkeeping lives in
:mod:`ggc.sim.kinematic.assembly`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["Modules", "BEHAVIOUR_NAMES", "X", "W", "APPROACH", "DOCKIN", "LEAVE", "DOCKED", "F64", "I64", "B"]

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
B = npt.NDArray[np.bool_]

# Behaviours: the thesis's stationary (X) and wandering (W) sub-states of a free module, the
# three phases of docking and leaving, and membership of a structure.
X, W, APPROACH, DOCKIN, LEAVE, DOCKED = 0, 1, 2, 3, 4, 5
BEHAVIOUR_NAMES = ("stationary", "wandering", "approaching", "docking", "leaving", "docked")


class Modules:
    """The controller state of ``n`` modules.

    ``beh`` (behaviour), ``timer`` (time left in X or W), ``label`` (label code), ``sid``
    (structure, -1: free), ``node`` (target node, -1: free), ``port_used`` and
    ``port_reserved`` (per port N E S W: docked, and the module offered it or -1), ``held_by``
    (the module coming to dock with this held seed module, or -1), ``asked_until`` (a docking
    request is out until then). The docking attempt offered to or made by a module:
    ``a_target``, ``a_rule``, ``a_dir`` (port of the target, world direction), ``a_cell``
    (docking cell), ``a_point`` (approach point), ``a_deadline``, ``a_sid`` (the target's
    structure, -1: a seed), ``a_hello`` (when it next says hello in contact).
    """

    __slots__ = ("n", "beh", "timer", "label", "sid", "node", "port_used", "port_reserved", "held_by",
                 "asked_until", "a_target", "a_rule", "a_dir", "a_cell", "a_point", "a_deadline", "a_sid",
                 "a_hello")

    def __init__(self, n: int, free_label: int) -> None:
        self.n = n
        self.beh: I64 = np.zeros(n, dtype=np.int64)
        self.timer: F64 = np.zeros(n)
        self.label: I64 = np.full(n, free_label, dtype=np.int64)
        self.sid: I64 = np.full(n, -1, dtype=np.int64)
        self.node: I64 = np.full(n, -1, dtype=np.int64)
        self.port_used: B = np.zeros((n, 4), dtype=bool)
        self.port_reserved: I64 = np.full((n, 4), -1, dtype=np.int64)
        self.held_by: I64 = np.full(n, -1, dtype=np.int64)
        self.asked_until: F64 = np.full(n, -np.inf)
        self.a_target: I64 = np.full(n, -1, dtype=np.int64)
        self.a_rule: I64 = np.full(n, -1, dtype=np.int64)
        self.a_dir: I64 = np.zeros(n, dtype=np.int64)
        self.a_cell: F64 = np.zeros((n, 2))
        self.a_point: F64 = np.zeros((n, 2))
        self.a_deadline: F64 = np.zeros(n)
        self.a_sid: I64 = np.full(n, -1, dtype=np.int64)
        self.a_hello: F64 = np.zeros(n)
