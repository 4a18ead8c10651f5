"""The grid geometry and the port set: one definition each, pinned to the documented convention
(docs/layout.md: x east, y north, directions indexed N E S W) and shared by every user."""

from __future__ import annotations

import importlib
from typing import Any

import pytest

from ggc.layout.grid import STEP, direction_between
from ggc.ports import PORTS


def test_ports_and_steps_follow_the_documented_convention() -> None:
    assert PORTS == ("N", "E", "S", "W")
    assert dict(zip(PORTS, STEP)) == {"N": (0, 1), "E": (1, 0), "S": (0, -1), "W": (-1, 0)}
    # A quarter turn clockwise (seen from above, north up) adds 1; facing directions differ by 2.
    for d, (dx, dy) in enumerate(STEP):
        assert STEP[(d + 1) % 4] == (dy, -dx)
        assert STEP[(d + 2) % 4] == (-dx, -dy)


def test_direction_between_neighbours() -> None:
    for d, (dx, dy) in enumerate(STEP):
        assert direction_between((3, -2), (3 + dx, -2 + dy)) == d
    with pytest.raises(ValueError):
        direction_between((0, 0), (1, 1))


def test_every_user_shares_the_one_definition() -> None:
    def module(name: str) -> Any:
        return importlib.import_module(name)

    for name in ("ggc.dsl.lower", "ggc.layout.model", "ggc.layout.search", "ggc.layout.solver",
                 "ggc.layout.validate", "ggc.emit.layout_svg", "ggc.sim.kinematic.embedding"):
        assert module(name).PORTS is PORTS, name
    for name in ("ggc.layout.search", "ggc.layout.validate", "ggc.emit.layout_svg",
                 "ggc.sim.kinematic.docking", "ggc.sim.kinematic.motion", "ggc.sim.kinematic.state",
                 "ggc.sim.kinematic.embedding"):
        assert module(name).STEP is STEP, name
