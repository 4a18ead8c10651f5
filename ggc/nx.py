"""networkx interop: targets from graphs, and targets and reachable structures as graphs.

A target is a tree of modules, and networkx is where researchers build, generate and analyse
trees. Going in, a graph's nodes are modules and its edges target edges::

    g = nx.Graph(name="tee")
    g.add_edges_from([("a", "b"), ("b", "c"), ("b", "d")])
    g.edges["a", "b"]["ports"] = {"a": "E", "b": "W"}     # optional docking ports
    compiled = compile_graph(g)                            # as ggc.compile_text compiles .gg

* a node's module name is its ``name`` attribute, else the node itself as a string; it must be a
  .gg name (a letter or ``_``, then letters, digits or ``_``);
* an edge's ``ports`` attribute maps one or both of its ends to a docking port (N E S W);
* the graph's ``name``, ``frr``, ``modules`` and ``start`` attributes are the target's name and
  settings (keyword arguments override them).

The graph is written as .gg text (:func:`to_gg`) and compiled by the language itself, so a
graph that is no target — a cycle, a self-loop, two parts, a module with five neighbours, a
port used twice — is refused with the same located diagnostics (:class:`~ggc.diagnostics.
GgcError`) as a .gg file, quoting the offending line of that text. Node names and attributes
the language cannot express are refused with a ``ValueError`` that names the node or edge.

Coming out, :func:`target_graph` gives a target (of a rule set, a compiled tree or a rules.json)
as a graph with the same conventions, so that ``compile_graph(target_graph(t))`` is the same
target; :func:`reachable_structures` gives every structure the rules can build from N modules.
"""

from __future__ import annotations

import heapq
import math
import re
from collections.abc import Hashable, Mapping
from typing import Any

import networkx as nx

from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.dsl.lower import TargetTree
from ggc.errorcodes import STATE_LIMIT
from ggc.model import FREE, ComponentTypes, explore
from ggc.pipeline import Compiled, compile_text
from ggc.rules.ir import RuleSet, Target

__all__ = ["to_gg", "compile_graph", "target_graph", "reachable_structures", "DEFAULT_MAX_STATES"]

#: How many states :func:`reachable_structures` explores before it gives up.
DEFAULT_MAX_STATES = 1_000_000

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def to_gg(graph: nx.Graph[Any], name: str | None = None, *, frr: float | int | None = None,
          modules: int | None = None, start: str | None = None) -> str:
    """The .gg text of ``graph``: one target with its settings, every module on a line of its
    own (in the graph's node order), then one line per edge with its ports, in an order that
    keeps each node's neighbour order. The compiler keeps both orders, and RSGP breaks its ties
    by them, so the text compiles to the rules the graph's own order implies. The text is
    written as given: whether it is a target is for the compiler to say.

    Raises
    ------
    ValueError
        A node's name is not a .gg name, two nodes share a name, an edge's ``ports`` is not a
        mapping from its ends to port names, or a setting is of the wrong type.
    """
    names = _module_names(graph)
    target = _target_name(graph, name)
    settings = _settings(graph, frr, modules, start)
    lines = [f"target {target} {{"]
    lines += [f"    {key} = {value}" for key, value in settings]
    lines += [f"    {names[node]}" for node in graph.nodes]
    for u, v, data in _edges_in_neighbour_order(graph):
        pu, pv = _edge_ports(data.get("ports"), u, v, names)
        lines.append(f"    {_end(names[u], pu)} -- {_end(names[v], pv)}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def compile_graph(graph: nx.Graph[Any], name: str | None = None, *, frr: float | int | None = None,
                  modules: int | None = None, start: str | None = None) -> Compiled:
    """Compile the target ``graph`` describes with RSGP, as :func:`ggc.compile_text` compiles
    a .gg file (``compiled.tree`` is the checked target, ``compiled.ruleset`` its rules).

    ``name``, ``frr``, ``modules`` and ``start`` override the graph's attributes of those
    names. Diagnostics are located in the text :func:`to_gg` writes, under the path
    ``<networkx:NAME>``; the error carries that text, so rendering it quotes the offending line.

    Raises
    ------
    GgcError
        The graph is not a target: every mistake the language finds (``cycle``, ``self-loop``,
        ``disconnected``, ``too-many-neighbours``, ``port-reused``, …).
    ValueError
        As :func:`to_gg`.

    Examples
    --------
    >>> compiled = compile_graph(nx.path_graph(["a", "b", "c"]), "snake3", frr=2)
    >>> [str(r) for r in compiled.ruleset.forward_rules]
    ['r1 [construct] A   A => a:1 - b:1', 'r2 [construct] b:1   A => b:2 - c:1']
    """
    text = to_gg(graph, name, frr=frr, modules=modules, start=start)
    source = SourceFile(f"<networkx:{_target_name(graph, name)}>", text)
    try:
        return compile_text(text, source.path)
    except GgcError as exc:
        raise GgcError(exc.diagnostics, source=source) from None


def target_graph(target: Target | TargetTree | RuleSet) -> nx.Graph[str]:
    """A target as a graph: nodes are module names (in the target's order), edges carry a
    ``ports`` attribute when the target names docking ports, and the graph's attributes are
    the target's ``name`` and the settings it was compiled with (``frr``, and ``modules`` and
    ``start`` when set) — so that :func:`compile_graph` compiles it to the same rules. For a
    rule set whose target records final labels, each node has a ``label`` attribute: its
    label once assembly is complete.

    >>> g = target_graph(compile_graph(nx.path_graph(["a", "b", "c"])).ruleset)
    >>> sorted(g.nodes(data="label"))
    [('a', 'a:1'), ('b', 'b:2'), ('c', 'c:1')]
    >>> g.graph
    {'name': 'target', 'frr': 6, 'start': 'a'}
    """
    settings: dict[str, float | int | str | None]
    if isinstance(target, RuleSet):
        settings = {"frr": target.frr, "modules": target.modules, "start": target.start}
        target = target.target
    elif isinstance(target, TargetTree):
        s = target.settings
        settings = {"frr": s.frr, "modules": s.modules, "start": s.start}
    else:
        settings = {}
    g: nx.Graph[str] = nx.Graph(name=target.name)
    g.graph.update((k, v) for k, v in settings.items() if v is not None)
    g.add_nodes_from(target.nodes)
    if isinstance(target, TargetTree):
        for e in target.edges:
            g.add_edge(e.u, e.v, **_ports_attribute(e.u, e.v, e.port_u, e.port_v))
        return g
    ports = target.edge_ports or ((None, None),) * len(target.edges)
    for (u, v), (pu, pv) in zip(target.edges, ports):
        g.add_edge(u, v, **_ports_attribute(u, v, pu, pv))
    if target.final_labels is not None:
        nx.set_node_attributes(g, dict(zip(target.nodes, target.final_labels)), "label")
    return g


def reachable_structures(ruleset: RuleSet, modules: int | None = None, *,
                         max_states: int = DEFAULT_MAX_STATES) -> list[nx.Graph[int]]:
    """Every structure the rules can build from ``modules`` free modules (default: the rule
    set's ``modules`` setting, else the target's size), each once up to isomorphism.

    A structure is a connected component other than a free module — a component type of
    :class:`ggc.model.ComponentTypes` — as a graph on nodes ``0…k-1`` with a ``label``
    attribute per node; its graph attribute ``complete`` says whether it has the target's shape. Structures come in the order the exploration
    first meets them (breadth-first from the all-free state), so the first is the seed.

    Raises
    ------
    GgcError
        ``state-limit``: the modules reach more than ``max_states`` states.

    >>> rs = compile_graph(nx.path_graph(["a", "b", "c"])).ruleset
    >>> [(sorted(s.nodes(data="label")), s.graph["complete"]) for s in reachable_structures(rs)]
    [([(0, 'a:1'), (1, 'b:1')], False), ([(0, 'c:1'), (1, 'a:1'), (2, 'b:2')], True)]
    """
    n = modules if modules is not None else ruleset.modules or ruleset.target.size
    if n < 1:
        raise ValueError(f"modules={n}: at least one module is needed")
    types = ComponentTypes(ruleset)
    ex = explore(types, n, max_states=max_states)
    if ex.truncated:
        raise GgcError(Diagnostic(
            f"N = {n}: more than {max_states:,} reachable states; raise max_states or use fewer "
            "modules", STATE_LIMIT))
    seen: dict[int, None] = {}
    for state in ex.states:
        for t in state[1:]:
            if t != FREE:
                seen.setdefault(t, None)
    out: list[nx.Graph[int]] = []
    for t in seen:
        g: nx.Graph[int] = nx.Graph(complete=types.complete[t])
        for i, code in enumerate(types.labels[t]):
            g.add_node(i, label=types.label(code))
        g.add_edges_from((i, j) for i, nbrs in enumerate(types.adj[t]) for j in nbrs if i < j)
        out.append(g)
    return out


def _module_names(graph: nx.Graph[Any]) -> dict[Hashable, str]:
    names: dict[Hashable, str] = {}
    owner: dict[str, Hashable] = {}
    for node, data in graph.nodes(data=True):
        name = data.get("name", node if isinstance(node, str) else None)
        if name is None:
            raise ValueError(f"node {node!r} has no module name: give it a 'name' attribute, e.g. "
                             f"nx.relabel_nodes(g, {{n: f'm{{n}}' for n in g}})")
        _check_name(name, f"node {node!r}'s module name")
        if name in owner:
            raise ValueError(f"nodes {owner[name]!r} and {node!r} are both called {name!r}")
        owner[name] = node
        names[node] = name
    return names


def _edges_in_neighbour_order(graph: nx.Graph[Any]) -> list[tuple[Any, Any, dict[str, Any]]]:
    """The graph's edges in an order in which every node meets its neighbours in the order of
    ``graph.adj``: a topological order of "this node's edge to its i-th neighbour comes before
    its edge to the (i+1)-th", ties (and any contradiction) broken by ``graph.edges``' order.
    A graph built by adding edges has one order that satisfies every node (the order they were
    added in), so this finds one; ``graph.edges`` itself lists edges node by node, not so."""
    edges = list(graph.edges(data=True))
    rank: dict[frozenset[Any], int] = {}
    for i, (u, v, _) in enumerate(edges):
        rank.setdefault(frozenset((u, v)), i)
    after: dict[frozenset[Any], set[frozenset[Any]]] = {k: set() for k in rank}
    for x in graph.nodes:
        previous = None
        for y in graph.adj[x]:
            k = frozenset((x, y))
            if previous is not None and k != previous and k not in after[previous] and k in rank:
                after[previous].add(k)
            previous = k if k in rank else previous
    waiting = {k: 0 for k in rank}
    for ks in after.values():
        for k in ks:
            waiting[k] += 1
    ready = [rank[k] for k, w in waiting.items() if w == 0]
    heapq.heapify(ready)
    by_rank = {i: k for k, i in rank.items()}
    order: list[int] = []
    while ready:
        i = heapq.heappop(ready)
        order.append(i)
        for k in after[by_rank[i]]:
            waiting[k] -= 1
            if waiting[k] == 0:
                heapq.heappush(ready, rank[k])
    placed = set(order)
    order += sorted(i for i in by_rank if i not in placed)  # neighbour orders that contradict
    position = {by_rank[i]: n for n, i in enumerate(order)}
    return sorted(edges, key=lambda e: position[frozenset((e[0], e[1]))])


def _target_name(graph: nx.Graph[Any], name: str | None) -> str:
    """``name``, else the graph's ``name`` attribute, else ``target``."""
    target = name if name is not None else graph.graph.get("name") or "target"
    _check_name(target, "the target's name (the graph's 'name' attribute, or name=…)")
    return str(target)


def _check_name(name: object, what: str) -> None:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(f"{what} is {name!r}, not a .gg name (a letter or '_', then letters, "
                         "digits or '_')")


def _edge_ports(ports: object, u: Hashable, v: Hashable,
                names: Mapping[Hashable, str]) -> tuple[str | None, str | None]:
    if ports is None:
        return None, None
    if not isinstance(ports, Mapping) or not set(ports) <= {u, v}:
        raise ValueError(f"edge {names[u]} -- {names[v]}: 'ports' must map the edge's ends "
                         f"({u!r}, {v!r}) to docking ports, e.g. {{{u!r}: 'E', {v!r}: 'W'}}; got {ports!r}")
    out: list[str | None] = []
    for end in (u, v):
        port = ports.get(end)
        if port is not None and not (isinstance(port, str) and _NAME.fullmatch(port)):
            raise ValueError(f"edge {names[u]} -- {names[v]}: the port of {names[end]} is {port!r}, "
                             "not a port name (N, E, S or W)")
        out.append(port)
    return out[0], out[1]


def _end(name: str, port: str | None) -> str:
    return f"{name}.{port}" if port is not None else name


def _ports_attribute(u: str, v: str, pu: str | None, pv: str | None) -> dict[str, dict[str, str]]:
    ports = {end: port for end, port in ((u, pu), (v, pv)) if port is not None}
    return {"ports": ports} if ports else {}


def _settings(graph: nx.Graph[Any], frr: float | int | None, modules: int | None,
              start: str | None) -> list[tuple[str, str]]:
    """The settings to write, in the language's order, from the keywords or else the graph's
    attributes. Values the language's lexer cannot read are refused here."""
    given = {"frr": frr, "modules": modules, "start": start}
    out: list[tuple[str, str]] = []
    for key, value in given.items():
        if value is None:
            value = graph.graph.get(key)
        if value is None:
            continue
        if key == "frr" and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                 and math.isfinite(value)):
            raise ValueError(f"frr is {value!r}, not a finite number")
        if key == "modules" and not (isinstance(value, int) and not isinstance(value, bool)):
            raise ValueError(f"modules is {value!r}, not a whole number")
        if key == "start":
            _check_name(value, "start")
        out.append((key, str(value)))
    return out
