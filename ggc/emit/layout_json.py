"""A grid layout as ``ggc-layout/1`` JSON (docs/layout.md): a cell and an orientation per module,
a pair of docking ports per edge. The reader is :func:`ggc.layout.model.layout_from_json`.

The text is deterministic: fixed key order, one module or edge a line. A layout that is not
canonical (its box not proved smallest, or the tie-break out of time: docs/layout.md) records
which solver chose it, ``"chosen_by": "z3 <version>"``, since another z3 may choose another.
"""

from __future__ import annotations

import json
from typing import Any

from ggc.emit._header import header, header_lines
from ggc.layout.model import FORMAT, Layout

__all__ = ["convert"]


def convert(layout: Layout) -> str:
    """The ggc-layout/1 text of ``layout`` (its ``source`` recorded, null when unknown)."""
    def dump(x: Any) -> str:
        return json.dumps(x, ensure_ascii=False, separators=(", ", ": "))

    lines = ["{",
             *header_lines(header(FORMAT, source=layout.source, null_source=True)),
             f'  "target": {dump(layout.target)},',
             f'  "orientations": {dump("free" if layout.rotations else "fixed")},',
             f'  "width": {layout.width},',
             f'  "height": {layout.height},',
             f'  "optimal": {dump(layout.optimal)},',
             # Only a layout z3 chose names z3: a canonical one is the same from every version.
             *([f'  "chosen_by": {dump(layout.chosen_by)},'] if layout.chosen_by is not None else []),
             '  "modules": [']
    mods = [f'    {dump({"name": p.name, "x": p.x, "y": p.y, "orientation": p.orientation})}'
            for p in layout.modules]
    lines.append(",\n".join(mods))
    lines.append("  ],")
    lines.append('  "edges": [')
    eds = [f'    {dump({"u": u, "v": v, "port_u": pu, "port_v": pv})}'
           for (u, v), (pu, pv) in zip(layout.edges, layout.ports)]
    lines.append(",\n".join(eds))
    lines.append("  ]")
    lines.append("}")
    return "\n".join(lines) + "\n"
