"""Grid layout of a target with z3: cells, orientations and facing docking ports.

``problem_from_target`` makes a
:class:`LayoutProblem`, :func:`solve` returns a :class:`Layout` (or raises a located
``GgcError`` saying why there is none), :func:`validate` checks one independently;
:mod:`ggc.emit.layout_json` and :mod:`ggc.emit.layout_svg` write it. The grid's geometry is
:mod:`ggc.layout.grid`.

The solver's names load on first use: the kinematic engine takes the grid geometry and the
depth-first search from this package without paying for z3 unless it solves a layout.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ggc._lazy import lazy_getattr
from ggc.layout.model import (
    FORMAT,
    Annotation,
    Layout,
    LayoutProblem,
    Placement,
    layout_from_json,
    problem_from_target,
)
from ggc.layout.validate import validate

if TYPE_CHECKING:
    from ggc.layout.solver import packing_witness, solve

__all__ = [
    "FORMAT",
    "Annotation",
    "Layout",
    "LayoutProblem",
    "Placement",
    "layout_from_json",
    "packing_witness",
    "problem_from_target",
    "solve",
    "validate",
]

__getattr__ = lazy_getattr("ggc.layout", {"packing_witness": "ggc.layout.solver",
                                          "solve": "ggc.layout.solver"})
