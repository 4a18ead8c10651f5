"""ggc-layout/1: the header, one module or edge a line, and the round trip through the reader."""

from __future__ import annotations

import json

from ggc import __version__
from ggc.emit import layout_json
from ggc.layout import Layout, Placement, layout_from_json

L_SHAPE = Layout("ell", (Placement("a", 0, 1, "N"), Placement("b", 0, 0, "E"), Placement("c", 1, 0, "N")),
                 (("a", "b"), ("b", "c")), (("S", "W"), ("N", "W")), rotations=True, optimal=True,
                 source="ell.gg")


def test_header_keys_come_first_and_source_is_always_written() -> None:
    text = layout_json.convert(L_SHAPE)
    lines = text.splitlines()
    assert lines[1:4] == ['  "format": "ggc-layout/1",', f'  "generator": "ggc {__version__}",',
                          '  "source": "ell.gg",']
    bare = json.loads(layout_json.convert(Layout("ell", L_SHAPE.modules, L_SHAPE.edges, L_SHAPE.ports,
                                                 True, True)))
    assert "source" in bare and bare["source"] is None


def test_one_module_or_edge_a_line_and_the_box() -> None:
    text = layout_json.convert(L_SHAPE)
    doc = json.loads(text)
    assert (doc["width"], doc["height"], doc["orientations"], doc["optimal"]) == (2, 2, "free", True)
    assert sum(line.lstrip().startswith('{"name": ') for line in text.splitlines()) == 3
    assert sum(line.lstrip().startswith('{"u": ') for line in text.splitlines()) == 2


def test_the_reader_gives_back_the_layout() -> None:
    assert layout_from_json(layout_json.convert(L_SHAPE)) == L_SHAPE
    fixed = Layout("ell", L_SHAPE.modules, L_SHAPE.edges, L_SHAPE.ports, rotations=False, optimal=False)
    assert layout_from_json(layout_json.convert(fixed)) == fixed
