"""Lower the AST of a target to a checked tree: expand ranges and part instances, resolve
ports and settings, and report every structural mistake as a located diagnostic.
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.dsl import ast
from ggc.errorcodes import (
    BAD_RANGE,
    BAD_SETTING,
    CYCLE,
    DISCONNECTED,
    DUPLICATE_EDGE,
    DUPLICATE_INSTANCE,
    DUPLICATE_PART,
    DUPLICATE_SETTING,
    DUPLICATE_TARGET,
    EMPTY_FILE,
    EMPTY_TARGET,
    ONE_MODULE,
    PART_ARGUMENTS,
    PORT_ON_RANGE,
    PORT_REUSED,
    RECURSIVE_PART,
    SELF_LOOP,
    SETTING_IN_PART,
    TARGET_AMBIGUOUS,
    TOO_LARGE,
    TOO_MANY_NEIGHBOURS,
    UNKNOWN_PARAMETER,
    UNKNOWN_PART,
    UNKNOWN_PORT,
    UNKNOWN_SETTING,
    UNKNOWN_TARGET,
)
from ggc.ports import PORTS
from ggc.rules.check import DisjointSets

__all__ = [
    "MAX_MODULES",
    "Edge",
    "Settings",
    "TargetTree",
    "lower",
    "select_target",
    "target_names",
]

#: A guard against runaway ranges: no target may expand to more modules than this.
MAX_MODULES = 2_000_000

_SETTINGS = ("frr", "modules", "start")


@dataclass(frozen=True, slots=True)
class Edge:
    """A target edge ``u -- v`` with the docking port each end uses (None: not specified),
    where the edge is written and where each end's port is written (None: no port)."""

    u: str
    v: str
    port_u: str | None
    port_v: str | None
    span: Span
    port_spans: tuple[Span | None, Span | None] = (None, None)


@dataclass(frozen=True, slots=True)
class Settings:
    frr: float | int | None = None
    modules: int | None = None
    start: str | None = None
    modules_span: Span | None = None
    start_span: Span | None = None


@dataclass(frozen=True, slots=True)
class TargetTree:
    """A checked target: a tree on ``nodes`` (first-mention order) with ``edges`` (source order)."""

    name: str
    nodes: tuple[str, ...]
    edges: tuple[Edge, ...]
    settings: Settings
    span: Span
    node_spans: tuple[Span, ...]

    def adjacency(self) -> dict[str, list[str]]:
        adj: dict[str, list[str]] = {n: [] for n in self.nodes}
        for e in self.edges:
            adj[e.u].append(e.v)
            adj[e.v].append(e.u)
        return adj

    def leaves(self) -> list[str]:
        adj = self.adjacency()
        return [n for n in self.nodes if len(adj[n]) == 1]


def target_names(file: ast.File) -> list[str]:
    return [d.name.text for d in file.definitions if isinstance(d, ast.Target)]


def select_target(file: ast.File, name: str | None) -> ast.Target:
    """The target called ``name``, or the only target of the file.

    Raises ``GgcError`` (exit code 2, a usage error) when the choice is missing or unknown,
    and a located ``duplicate-target`` error when two targets share a name.
    """
    targets = [d for d in file.definitions if isinstance(d, ast.Target)]
    seen: dict[str, ast.Target] = {}
    dups: list[Diagnostic] = []
    for t in targets:
        first = seen.get(t.name.text)
        if first is not None:
            dups.append(Diagnostic(
                f"a target named '{t.name.text}' is already defined", DUPLICATE_TARGET,
                span=t.name.span, notes=(("the first definition is here", first.name.span),),
                hint="give each target of a file its own name"))
        else:
            seen[t.name.text] = t
    parts: dict[str, ast.Part] = {}
    for d in file.definitions:
        if isinstance(d, ast.Part):
            if d.name.text in parts:
                dups.append(Diagnostic(
                    f"a part named '{d.name.text}' is already defined", DUPLICATE_PART,
                    span=d.name.span, notes=(("the first definition is here", parts[d.name.text].name.span),)))
            else:
                parts[d.name.text] = d
    if dups:
        raise GgcError(dups)
    if not targets:
        raise GgcError(Diagnostic("the file defines parts but no target", EMPTY_FILE,
                                  span=file.definitions[0].span,
                                  hint="add 'target NAME { … }' that uses the parts"))
    if name is None:
        if len(targets) > 1:
            names = ", ".join(t.name.text for t in targets)
            raise GgcError(Diagnostic(
                f"the file defines {len(targets)} targets ({names}); choose one with --target NAME",
                TARGET_AMBIGUOUS, path=file.path))
        return targets[0]
    if name not in seen:
        names = ", ".join(t.name.text for t in targets)
        raise GgcError(Diagnostic(f"no target named '{name}' (the file defines: {names})",
                                  UNKNOWN_TARGET, path=file.path))
    return seen[name]


def _fmt_names(names: list[str], limit: int = 6) -> str:
    shown = ", ".join(names[:limit])
    if len(names) > limit:
        shown += f", … ({len(names) - limit} more)"
    return "{" + shown + "}"


class _Expander:
    """Turns statements into raw edges and mentions, expanding ranges and part instances."""

    def __init__(self, parts: dict[str, ast.Part]) -> None:
        self.parts = parts
        self.diags: list[Diagnostic] = []
        # Output: node mentions (name, span) and edges (u, pu, v, pv, span, port spans).
        self.mentions: list[tuple[str, Span]] = []
        self.edges: list[tuple[str, str | None, str, str | None, Span, Span | None, Span | None]] = []
        self.instances: dict[str, Span] = {}
        self.count = 0

    def bound(self, b: ast.Bound, env: dict[str, int]) -> int | None:
        if isinstance(b.value, int):
            return b.value
        if b.value.text in env:
            return env[b.value.text]
        self.diags.append(Diagnostic(
            f"unknown parameter '{b.value.text}'", UNKNOWN_PARAMETER, span=b.span,
            hint="range bounds are whole numbers or parameters of the enclosing part"))
        return None

    def mention(self, name: str, span: Span) -> None:
        self.count += 1
        self.mentions.append((name, span))

    def statements(self, body: tuple[ast.Statement, ...], prefix: str, env: dict[str, int],
                   stack: tuple[str, ...]) -> str | None:
        """Expand a body; returns the first module it mentions (a part's root)."""
        root: str | None = None
        for st in body:
            if isinstance(st, ast.Setting):
                continue  # handled by the caller (targets) or rejected (parts)
            # Edges in the order they are written: the edge into an element comes before the
            # edges inside it (a range's links, a part's body).
            prev: tuple[ast.Element, tuple[str, str, Span, Span | None]] | None = None
            for el in st.elements:
                if self.count > MAX_MODULES:
                    return root
                mark = len(self.edges)
                ends = self.element(el, prefix, env, stack)
                inner = self.edges[mark:]
                del self.edges[mark:]
                if ends is not None and root is None:
                    root = ends[0]
                if ends is not None and prev is not None:
                    left_el, left = prev
                    span = Span(left_el.span.file, left_el.span.line, left_el.span.column,
                                el.span.end_line, el.span.end_column)
                    self.edges.append((left[1], left_el.port.name.text if left_el.port else None,
                                       ends[0], el.port.name.text if el.port else None, span,
                                       left_el.port.span if left_el.port else None,
                                       el.port.span if el.port else None))
                self.edges.extend(inner)
                prev = (el, ends) if ends is not None else None
        return root

    def element(self, el: ast.Element, prefix: str, env: dict[str, int],
                stack: tuple[str, ...]) -> tuple[str, str, Span, Span | None] | None:
        """Expand one chain element; returns (left end, right end, span, port span)."""
        if isinstance(el, ast.ModuleRef):
            name = prefix + el.name.text
            self.mention(name, el.name.span)
            return name, name, el.span, el.port.span if el.port else None
        if isinstance(el, ast.RangeRef):
            if el.port is not None:
                self.diags.append(Diagnostic(
                    "a range cannot carry a docking port", PORT_ON_RANGE, span=el.port.span,
                    hint=f"write the end module on its own, e.g. '{el.stem.text}{_lit(el.high)}.{el.port.name.text}'"))
            lo, hi = self.bound(el.low, env), self.bound(el.high, env)
            if lo is None or hi is None:
                return None
            if lo > hi:
                self.diags.append(Diagnostic(
                    f"empty range {el.stem.text}[{lo}..{hi}]: the low bound is above the high bound",
                    BAD_RANGE, span=el.span, hint="write the bounds low..high"))
                return None
            if hi - lo + 1 > MAX_MODULES:
                self.diags.append(Diagnostic(
                    f"range {el.stem.text}[{lo}..{hi}] has more than {MAX_MODULES} modules",
                    TOO_LARGE, span=el.span))
                self.count = MAX_MODULES + 1
                return None
            names = [f"{prefix}{el.stem.text}{i}" for i in range(lo, hi + 1)]
            for n in names:
                self.mention(n, el.span)
            for a, b in zip(names, names[1:]):
                self.edges.append((a, None, b, None, el.span, None, None))
            return names[0], names[-1], el.span, None
        # A part instance.
        part = self.parts.get(el.part.text)
        if part is None:
            known = ", ".join(sorted(self.parts)) or "none defined"
            self.diags.append(Diagnostic(f"unknown part '{el.part.text}'", UNKNOWN_PART,
                                         span=el.part.span, hint=f"parts in this file: {known}"))
            return None
        if el.part.text in stack:
            cycle = " -> ".join(stack[stack.index(el.part.text):] + (el.part.text,))
            self.diags.append(Diagnostic(f"part '{el.part.text}' uses itself ({cycle})",
                                         RECURSIVE_PART, span=el.part.span,
                                         hint="a part cannot contain an instance of itself"))
            return None
        inst = prefix + el.instance.text
        if inst in self.instances:
            self.diags.append(Diagnostic(
                f"an instance named '{inst}' already exists", DUPLICATE_INSTANCE,
                span=el.instance.span, notes=(("the first one is here", self.instances[inst]),),
                hint="give every instance its own name; its modules are named INSTANCE_MODULE"))
            return None
        self.instances[inst] = el.instance.span
        if len(el.args) > len(part.params):
            self.diags.append(Diagnostic(
                f"part '{part.name.text}' takes {len(part.params)} argument(s), {len(el.args)} given",
                PART_ARGUMENTS, span=el.span, notes=(("the part is defined here", part.name.span),)))
            return None
        new_env: dict[str, int] = {}
        for i, param in enumerate(part.params):
            if i < len(el.args):
                value = self.bound(el.args[i], env)
                if value is None:
                    return None
                new_env[param.name.text] = value
            elif param.default is not None:
                new_env[param.name.text] = param.default
            else:
                self.diags.append(Diagnostic(
                    f"part '{part.name.text}' needs a value for its parameter '{param.name.text}'",
                    PART_ARGUMENTS, span=el.span,
                    notes=(("the parameter is declared here", param.span),),
                    hint=f"write e.g. '{el.instance.text}:{part.name.text}(3)'"))
                return None
        root = self.statements(part.body, inst + "_", new_env, stack + (part.name.text,))
        if root is None:
            return None
        return root, root, el.span, el.port.span if el.port else None


def _lit(b: ast.Bound) -> str:
    return str(b.value) if isinstance(b.value, int) else b.value.text


def _settings(target: ast.Target, diags: list[Diagnostic]) -> Settings:
    values: dict[str, ast.Setting] = {}
    for st in target.body:
        if not isinstance(st, ast.Setting):
            continue
        key = st.key.text
        if key not in _SETTINGS:
            diags.append(Diagnostic(f"unknown setting '{key}'", UNKNOWN_SETTING, span=st.key.span,
                                    hint="the settings are " + ", ".join(_SETTINGS)))
            continue
        if key in values:
            diags.append(Diagnostic(f"setting '{key}' is given twice", DUPLICATE_SETTING,
                                    span=st.key.span,
                                    notes=(("the first value is here", values[key].span),)))
            continue
        values[key] = st
    frr: float | int | None = None
    modules: int | None = None
    start: str | None = None
    if "frr" in values:
        v = values["frr"].value
        if isinstance(v, ast.Name) or not v > 0 or v != v or v == float("inf"):
            diags.append(Diagnostic("frr must be a positive number", BAD_SETTING,
                                    span=values["frr"].value_span,
                                    hint="the Forward Reaction Rate weighs forward rules against "
                                         "reversals, e.g. 'frr = 6'"))
        else:
            frr = v
    if "modules" in values:
        v = values["modules"].value
        if not isinstance(v, int) or isinstance(v, bool):
            diags.append(Diagnostic("modules must be a whole number", BAD_SETTING,
                                    span=values["modules"].value_span))
        else:
            modules = v  # checked against the target's size once it is known
    if "start" in values:
        v = values["start"].value
        if not isinstance(v, ast.Name):
            diags.append(Diagnostic("start must name a leaf module of the target", BAD_SETTING,
                                    span=values["start"].value_span))
        else:
            start = v.text
    sp = {k: values[k].value_span for k in values}
    return Settings(frr, modules, start, sp.get("modules"), sp.get("start"))


def lower(file: ast.File, target: ast.Target) -> TargetTree:
    """Check a target and return it as a tree.

    Raises
    ------
    GgcError
        With every structural mistake found, in source order.
    """
    diags: list[Diagnostic] = []
    parts = {d.name.text: d for d in file.definitions if isinstance(d, ast.Part)}
    for part in parts.values():
        for st in part.body:
            if isinstance(st, ast.Setting):
                diags.append(Diagnostic("settings belong in a target, not in a part",
                                        SETTING_IN_PART, span=st.span))
    settings = _settings(target, diags)
    exp = _Expander(parts)
    exp.statements(target.body, "", {}, ())
    diags.extend(exp.diags)
    if exp.count > MAX_MODULES:
        diags.append(Diagnostic(f"the target has more than {MAX_MODULES} modules", TOO_LARGE,
                                span=target.name.span))
        raise GgcError(_sorted(diags))

    # Nodes in first-mention order.
    index: dict[str, int] = {}
    node_spans: list[Span] = []
    for name, span in exp.mentions:
        if name not in index:
            index[name] = len(index)
            node_spans.append(span)
    nodes = list(index)

    # Edges: self-loops, duplicates, ports, cycles (union-find).
    joined = DisjointSets(len(nodes))
    edge_at: dict[tuple[int, int], Span] = {}
    port_use: dict[tuple[int, str], Span] = {}
    adj: list[list[int]] = [[] for _ in nodes]
    edges: list[Edge] = []
    for u, pu, v, pv, span, pspan_u, pspan_v in exp.edges:
        iu, iv = index[u], index[v]
        if iu == iv:
            diags.append(Diagnostic(f"module '{u}' is connected to itself", SELF_LOOP, span=span,
                                    hint="an edge joins two different modules"))
            continue
        key = (iu, iv) if iu < iv else (iv, iu)
        if key in edge_at:
            diags.append(Diagnostic(f"edge {u} -- {v} is given twice", DUPLICATE_EDGE, span=span,
                                    notes=(("the first one is here", edge_at[key]),),
                                    hint="remove one of them"))
            continue
        bad_port = False
        for mod, idx, port, pspan in ((u, iu, pu, pspan_u), (v, iv, pv, pspan_v)):
            if port is None:
                continue
            if port not in PORTS:
                diags.append(Diagnostic(f"unknown port '{port}' on module '{mod}'", UNKNOWN_PORT,
                                        span=pspan or span,
                                        hint="the docking ports are " + " ".join(PORTS)))
                bad_port = True
                continue
            first = port_use.get((idx, port))
            if first is not None and first == pspan:
                diags.append(Diagnostic(
                    f"port {mod}.{port} is on a middle module of a chain, so both of its edges "
                    "would dock there", PORT_REUSED, span=pspan or span,
                    hint=f"split the chain so that the port belongs to one edge, e.g. "
                         f"'… -- {mod}.{port}' and '{mod} -- …'"))
                bad_port = True
                continue
            if first is not None:
                diags.append(Diagnostic(
                    f"port {mod}.{port} is used by two edges", PORT_REUSED, span=pspan or span,
                    notes=(("the other edge uses it here", first),),
                    hint="a port docks one neighbour; a port on a middle element of a chain "
                         "applies to both of its edges, so split the chain"))
                bad_port = True
                continue
            port_use[(idx, port)] = pspan or span
        edge_at[key] = span
        if not joined.union(iu, iv):
            path = _path(adj, iv, iu)
            cyc = [f"{nodes[a]} -- {nodes[b]}" for a, b in zip(path, path[1:])]
            diags.append(Diagnostic(
                f"edge {u} -- {v} closes a cycle ({', '.join(cyc + [f'{u} -- {v}'])}); "
                "a target must be a tree",
                CYCLE, span=span, notes=tuple(
                    (f"edge {nodes[a]} -- {nodes[b]} is part of the cycle", _edge_span(edge_at, a, b))
                    for a, b in zip(path, path[1:]))[:4],
                hint="remove one of the edges of the cycle"))
            continue
        adj[iu].append(iv)
        adj[iv].append(iu)
        if not bad_port:
            edges.append(Edge(u, v, pu if pu in PORTS else None, pv if pv in PORTS else None, span,
                              (pspan_u, pspan_v)))
        else:
            edges.append(Edge(u, v, None, None, span))

    for i, name in enumerate(nodes):
        if len(adj[i]) > len(PORTS):
            diags.append(Diagnostic(
                f"module '{name}' has {len(adj[i])} neighbours but only {len(PORTS)} ports",
                TOO_MANY_NEIGHBOURS, span=node_spans[i],
                hint=f"a module docks at most {len(PORTS)} neighbours ({' '.join(PORTS)}); "
                     "move some of them further down the tree"))

    if exp.diags:
        # The target is incomplete where an element failed to expand: judging its size or
        # connectivity now would only add errors that are consequences of those.
        raise GgcError(_sorted(diags))
    if not nodes:
        diags.append(Diagnostic(f"target '{target.name.text}' has no modules", EMPTY_TARGET,
                                span=target.name.span, hint="add edges, e.g. 'a -- b'"))
    elif len(nodes) == 1:
        diags.append(Diagnostic(
            f"target '{target.name.text}' has only one module ('{nodes[0]}'); nothing to assemble",
            ONE_MODULE, span=target.name.span, hint="a target needs at least one edge"))
    else:
        comps: dict[int, list[int]] = {}
        for i in range(len(nodes)):
            comps.setdefault(joined.find(i), []).append(i)
        if len(comps) > 1 and not any(d.code == CYCLE for d in diags):
            groups = sorted(comps.values(), key=lambda g: g[0])
            desc = " and ".join(_fmt_names([nodes[i] for i in g]) for g in groups[:4])
            if len(groups) > 4:
                desc += f" and {len(groups) - 4} more"
            diags.append(Diagnostic(
                f"target '{target.name.text}' is disconnected: it has {len(groups)} separate parts, "
                f"{desc}", DISCONNECTED, span=target.name.span,
                notes=tuple((f"part {_fmt_names([nodes[i] for i in g], 3)} starts here",
                             node_spans[g[0]]) for g in groups[:4]),
                hint="connect the parts with an edge; a target is one tree"))

    n = len(nodes)
    if settings.modules is not None and n >= 2 and settings.modules < n:
        diags.append(Diagnostic(
            f"modules = {settings.modules} is fewer than the {n} modules of the target",
            BAD_SETTING, span=settings.modules_span,
            hint=f"use at least {n} modules"))
    if settings.start is not None and n >= 2:
        diags.extend(_start_problem(settings.start, nodes, index, adj, settings.start_span))
    if diags:
        raise GgcError(_sorted(diags))
    return TargetTree(target.name.text, tuple(nodes), tuple(edges), settings, target.span,
                      tuple(node_spans))


def _start_problem(start: str, nodes: list[str], index: dict[str, int], adj: list[list[int]],
                   span: Span | None) -> list[Diagnostic]:
    leaves = [nodes[i] for i in range(len(nodes)) if len(adj[i]) == 1]
    if start not in index:
        return [Diagnostic(f"start module '{start}' is not in the target", BAD_SETTING, span=span,
                           hint="start must be a leaf; the leaves are " + _fmt_names(leaves, 8))]
    if len(adj[index[start]]) != 1:
        return [Diagnostic(f"start module '{start}' is not a leaf (it has "
                           f"{len(adj[index[start]])} neighbours)", BAD_SETTING, span=span,
                           hint="growth starts at a leaf; the leaves are " + _fmt_names(leaves, 8))]
    return []


def start_error(tree: TargetTree, start: str) -> str | None:
    """Why ``start`` cannot be the start module of ``tree`` (for the CLI's --start), or None."""
    index = {n: i for i, n in enumerate(tree.nodes)}
    adj_names = tree.adjacency()
    adj = [[index[m] for m in adj_names[n]] for n in tree.nodes]
    problems = _start_problem(start, list(tree.nodes), index, adj, None)
    if not problems:
        return None
    p = problems[0]
    return p.message + (f"; {p.hint}" if p.hint else "")


def _edge_span(edge_at: dict[tuple[int, int], Span], a: int, b: int) -> Span | None:
    return edge_at.get((a, b) if a < b else (b, a))


def _path(adj: list[list[int]], src: int, dst: int) -> list[int]:
    """The path from src to dst in a forest (breadth-first; only used to explain a cycle)."""
    prev = {src: src}
    queue = [src]
    for x in queue:
        if x == dst:
            break
        for y in adj[x]:
            if y not in prev:
                prev[y] = x
                queue.append(y)
    path = [dst]
    while path[-1] != src:
        path.append(prev[path[-1]])
    return path[::-1]


def _sorted(diags: list[Diagnostic]) -> list[Diagnostic]:
    def key(d: Diagnostic) -> tuple[int, int]:
        return (d.span.line, d.span.column) if d.span else (0, 0)
    return sorted(diags, key=key)
