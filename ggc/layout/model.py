"""The values of grid layout: the problem (a tree, its port annotations, where they are written)
and a layout (a cell and an orientation per module, a pair of docking ports per edge).

Geometry (:mod:`ggc.layout.grid`, documented in docs/layout.md): the grid's x axis points east
and its y axis north; cell (0, 0) is the south-west corner of the bounding box. The four world
directions are indexed like :data:`ggc.ports.PORTS`, N=0, E=1, S=2, W=3 (a quarter turn
clockwise adds 1). A module's *orientation* is the world direction its own N port faces; its
port of index p then faces world direction (p + orientation) mod 4. Two modules dock when their
cells are neighbours and the ports they use face each other (world directions differ by 2).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.errorcodes import BAD_LAYOUT_FILE, BAD_ORIENTATION, UNKNOWN_MODULE, UNKNOWN_PORT
from ggc.ports import PORTS
from ggc.rules.ir import Target

__all__ = [
    "FORMAT",
    "DEFAULT_TIMEOUT",
    "DEFAULT_OPTIMISE_TIME",
    "Annotation",
    "LayoutProblem",
    "Placement",
    "Layout",
    "problem_from_target",
    "layout_from_json",
]

FORMAT = "ggc-layout/1"

#: Seconds z3 may search for a first layout (``ggc layout --timeout``).
DEFAULT_TIMEOUT = 60.0
#: Seconds the bounding-box tightening may take after the first layout.
DEFAULT_OPTIMISE_TIME = 10.0

@dataclass(frozen=True, slots=True)
class Annotation:
    """One thing the user asked for: a port on one end of an edge, or a module's orientation.

    ``edge`` is the index of the edge and ``end`` 0/1 its u/v end; for an orientation,
    ``edge`` is None and ``module`` names the module. ``span`` is where it was written (None:
    on the command line or in a rules.json).
    """

    module: int
    value: str
    edge: int | None = None
    end: int = 0
    span: Span | None = None

    def describe(self, names: Sequence[str], edges: Sequence[tuple[int, int]]) -> str:
        if self.edge is None:
            return f"module {names[self.module]} is oriented {self.value} (--orient)"
        u, v = edges[self.edge]
        here, there = (u, v) if self.end == 0 else (v, u)
        return f"{names[here]} docks {names[there]} at its port {self.value}"


@dataclass(frozen=True, slots=True)
class LayoutProblem:
    """A tree to lay out. ``edges`` are index pairs into ``names``; ``annotations`` the ports and
    orientations the user fixed. With ``rotations`` a module may be turned by quarter turns;
    without, every module has orientation N (port names are compass directions)."""

    name: str
    names: tuple[str, ...]
    edges: tuple[tuple[int, int], ...]
    annotations: tuple[Annotation, ...] = ()
    rotations: bool = False
    node_spans: tuple[Span | None, ...] = ()
    edge_spans: tuple[Span | None, ...] = ()
    target_span: Span | None = None
    source: str | None = None

    @property
    def size(self) -> int:
        return len(self.names)

    def adjacency(self) -> list[list[tuple[int, int]]]:
        """Per module, its (neighbour, edge index) pairs in edge order."""
        adj: list[list[tuple[int, int]]] = [[] for _ in self.names]
        for k, (u, v) in enumerate(self.edges):
            adj[u].append((v, k))
            adj[v].append((u, k))
        return adj

    def node_span(self, i: int) -> Span | None:
        return self.node_spans[i] if i < len(self.node_spans) else None

    def edge_span(self, k: int) -> Span | None:
        return self.edge_spans[k] if k < len(self.edge_spans) else None


def _orientations(names: Sequence[str], orient: dict[str, str] | None) -> list[Annotation]:
    out: list[Annotation] = []
    index = {n: i for i, n in enumerate(names)}
    for mod, value in sorted((orient or {}).items()):
        if mod not in index:
            raise GgcError(Diagnostic(f"--orient {mod}={value}: the target has no module '{mod}'",
                                      UNKNOWN_MODULE))
        if value not in PORTS:
            raise GgcError(Diagnostic(f"--orient {mod}={value}: an orientation is one of "
                                      + " ".join(PORTS), BAD_ORIENTATION))
        out.append(Annotation(index[mod], value))
    return out


def problem_from_target(target: Target, rotations: bool = False,
                        orient: dict[str, str] | None = None, source: str | None = None) -> LayoutProblem:
    """The layout problem of a target: its port annotations, ``orient`` as orientation
    annotations (only with ``rotations``).

    A target compiled from a .gg file keeps its spans, so the diagnostics of the problem are
    located (each port annotation at the edge that carries it) and ``source`` defaults to that
    file; a target read from a rules.json has none.
    """
    index = {n: i for i, n in enumerate(target.nodes)}
    edges = [(index[u], index[v]) for u, v in target.edges]
    edge_spans = target.edge_spans
    notes: list[Annotation] = []
    for k, ports in enumerate(target.edge_ports):
        span = edge_spans[k] if k < len(edge_spans) else None
        for end, port in enumerate(ports):
            if port is not None:
                if port not in PORTS:
                    raise GgcError(Diagnostic(f"unknown port '{port}' in the target's edge_ports",
                                              UNKNOWN_PORT, path=source))
                notes.append(Annotation(edges[k][end], port, k, end, span))
    if orient and not rotations:
        raise GgcError(Diagnostic("--orient needs --rotate: without it every module faces N",
                                  BAD_ORIENTATION))
    notes.extend(_orientations(target.nodes, orient))
    if source is None and target.span is not None:
        source = target.span.file
    return LayoutProblem(target.name, target.nodes, tuple(edges), tuple(notes), rotations,
                         target.node_spans, edge_spans, target.span, source)


@dataclass(frozen=True, slots=True)
class Placement:
    name: str
    x: int
    y: int
    orientation: str


@dataclass(frozen=True, slots=True)
class Layout:
    """A solution: ``modules[i]`` places ``problem.names[i]``; ``ports[k]`` are the ports of
    edge k's two ends (own-frame names). ``optimal`` says the bounding box is proved the
    smallest semi-perimeter (False: the search stopped at its time budget). ``chosen_by`` names
    the solver whose choice among equally good layouts this one is (``"z3 4.12.0"``), None when
    ggc alone chose it: the canonical tie-break or the depth-first search."""

    target: str
    modules: tuple[Placement, ...]
    edges: tuple[tuple[str, str], ...]
    ports: tuple[tuple[str, str], ...]
    rotations: bool
    optimal: bool
    source: str | None = None
    chosen_by: str | None = None

    @property
    def width(self) -> int:
        return max(p.x for p in self.modules) + 1 if self.modules else 0

    @property
    def height(self) -> int:
        return max(p.y for p in self.modules) + 1 if self.modules else 0

    def edge_ports(self) -> dict[tuple[str, str], tuple[str, str]]:
        """(u, v) -> (port of u, port of v), listed both ways round."""
        out: dict[tuple[str, str], tuple[str, str]] = {}
        for (u, v), (pu, pv) in zip(self.edges, self.ports):
            out[(u, v)] = (pu, pv)
            out[(v, u)] = (pv, pu)
        return out


def layout_from_json(text: str, path: str = "<layout.json>") -> Layout:
    """Read a ``ggc-layout/1`` file (structure only; check it with :func:`ggc.layout.validate`)."""
    try:
        d = json.loads(text)
        if d.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} file")
        mods = tuple(Placement(str(m["name"]), int(m["x"]), int(m["y"]), str(m["orientation"]))
                     for m in d["modules"])
        edges = tuple((str(e["u"]), str(e["v"])) for e in d["edges"])
        ports = tuple((str(e["port_u"]), str(e["port_v"])) for e in d["edges"])
        chosen_by = d.get("chosen_by")
        return Layout(str(d["target"]), mods, edges, ports, d["orientations"] == "free",
                      bool(d["optimal"]), d.get("source"),
                      None if chosen_by is None else str(chosen_by))
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
        raise GgcError(Diagnostic(f"cannot read layout: {exc}", BAD_LAYOUT_FILE, path=path)) from None
