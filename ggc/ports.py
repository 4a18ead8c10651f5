"""The docking ports of a module (docs/semantics.md §1): the one definition every part of ggc
uses — the language's port annotations, the rule IR's ``edge_ports``, the grid layout, the
kinematic engine and the firmware tables.

A port's index in :data:`PORTS` is also its direction index on the grid (``ggc.layout.grid``):
N = 0, E = 1, S = 2, W = 3, a quarter turn clockwise seen from above with north up; the port
facing port ``p`` is ``(p + 2) % 4``.
"""

from __future__ import annotations

__all__ = ["PORTS"]

#: The four docking ports of a module, in its own frame, clockwise from north.
PORTS: tuple[str, ...] = ("N", "E", "S", "W")
