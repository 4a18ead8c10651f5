"""Grid layout of a target with z3: cells, orientations and facing docking ports.

``problem_from_tree``/``problem_from_target`` make a :class:`LayoutProblem`, :func:`solve`
returns a :class:`Layout` (or raises a located ``GgcError`` saying why there is none),
:func:`validate` checks one independently, :func:`to_svg` draws it.
"""

from ggc.layout.draw import to_svg
from ggc.layout.model import (
    FORMAT,
    Annotation,
    Layout,
    LayoutProblem,
    Placement,
    layout_from_json,
    layout_to_json,
    problem_from_target,
    problem_from_tree,
)
from ggc.layout.solver import packing_witness, solve
from ggc.layout.validate import validate

__all__ = [
    "FORMAT",
    "Annotation",
    "Layout",
    "LayoutProblem",
    "Placement",
    "layout_from_json",
    "layout_to_json",
    "packing_witness",
    "problem_from_target",
    "problem_from_tree",
    "solve",
    "to_svg",
    "validate",
]
