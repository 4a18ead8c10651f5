"""Seeded random target trees, and their .gg text — for benchmarks, tests and experiments.

Trees respect a maximum degree (a module has four ports), and the text can be written in
several equivalent ways (statement order, chain splitting, separators, ports), so that tests
can check that the way a target is written does not change what it compiles to.

Every function takes a ``seed``: an int (the same int, the same tree, on every machine) or a
:class:`random.Random` to draw from — :mod:`ggc.testing` passes hypothesis's, so that a failing
example shrinks to a small tree.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import TypeAlias

__all__ = ["Seed", "random_tree", "tree_to_gg", "random_ports"]

#: A seed: an int, or a generator to draw from.
Seed: TypeAlias = int | random.Random

_PORTS = ("N", "E", "S", "W")
_OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}


def random_tree(n: int, seed: Seed, max_degree: int = 4,
                prefix: str = "m") -> tuple[list[str], list[tuple[str, str]]]:
    """A random tree on ``n`` modules named ``{prefix}0 … {prefix}{n-1}`` with every degree at
    most ``max_degree``: each new module attaches to a uniformly chosen earlier one that still
    has a free port."""
    if n < 1 or max_degree < 1 or (n > 2 and max_degree < 2):
        raise ValueError("no such tree")
    rng = _rng(seed)
    nodes = [f"{prefix}{i}" for i in range(n)]
    degree = [0] * n
    open_ = [0]
    edges: list[tuple[str, str]] = []
    for i in range(1, n):
        k = rng.randrange(len(open_))
        p = open_[k]
        edges.append((nodes[p], nodes[i]))
        degree[p] += 1
        degree[i] += 1
        if degree[p] == max_degree:
            open_[k] = open_[-1]
            open_.pop()
        if degree[i] < max_degree:
            open_.append(i)
    return nodes, edges


def random_ports(edges: list[tuple[str, str]], seed: Seed,
                 share: float = 0.5) -> list[tuple[str | None, str | None]]:
    """Port annotations for some edges: each end of an annotated edge gets a port its module has
    not used yet; ``share`` of the edges are annotated (never reusing a port)."""
    rng = _rng(seed)
    used: dict[str, set[str]] = {}
    out: list[tuple[str | None, str | None]] = []
    for u, v in edges:
        if rng.random() >= share:
            out.append((None, None))
            continue
        fu = [p for p in _PORTS if p not in used.setdefault(u, set())]
        fv = [p for p in _PORTS if p not in used.setdefault(v, set())]
        pu = rng.choice(fu) if fu and rng.random() < 0.8 else None
        pv = None
        if fv and rng.random() < 0.8:
            pv = _OPPOSITE[pu] if pu is not None and _OPPOSITE[pu] in fv else rng.choice(fv)
        if pu:
            used[u].add(pu)
        if pv:
            used[v].add(pv)
        out.append((pu, pv))
    return out


def tree_to_gg(name: str, edges: list[tuple[str, str]],
               ports: list[tuple[str | None, str | None]] | None = None,
               seed: Seed | None = None, chains: bool = True) -> str:
    """.gg text for a tree. With ``chains`` consecutive edges that continue one another are
    written as one chain ``a -- b -- c``; with a ``seed`` the statement order, the orientation
    of unannotated edges, separators and spacing are shuffled (the tree is unchanged)."""
    rng = _rng(seed) if seed is not None else None
    ports = ports or [(None, None)] * len(edges)
    items = list(zip(edges, ports))
    if rng is not None:
        rng.shuffle(items)
        flipped = []
        for (u, v), (pu, pv) in items:
            if rng.random() < 0.5:
                flipped.append(((v, u), (pv, pu)))
            else:
                flipped.append(((u, v), (pu, pv)))
        items = flipped

    def end(name_: str, port: str | None) -> str:
        return f"{name_}.{port}" if port else name_

    statements: list[str] = []
    if chains and rng is None:
        statements = _dfs_chains(items, end)
    elif chains:
        i = 0
        while i < len(items):
            (u, v), (pu, pv) = items[i]
            parts = [end(u, pu), end(v, pv)]
            last, last_port = v, pv
            i += 1
            # Continue the chain while the next edge starts where this one ended, unannotated there.
            while (i < len(items) and items[i][0][0] == last and last_port is None
                   and items[i][1][0] is None):
                (_, w), (_, pw) = items[i]
                parts.append(end(w, pw))
                last, last_port = w, pw
                i += 1
            statements.append(" -- ".join(parts))
    else:
        statements = [f"{end(u, pu)} -- {end(v, pv)}" for (u, v), (pu, pv) in items]
    if rng is None:
        body = "\n".join("    " + s for s in statements)
        return f"target {name} {{\n{body}\n}}\n"
    header = f"# generated, seed {seed}\n" if isinstance(seed, int) else "# generated\n"
    out = [header, f"target {name}", " {" if rng.random() < 0.7 else "\n{", "\n"]
    for s in statements:
        sep = rng.choice(["\n", "\n\n", " ; ", ";\n", "  # note\n"])
        out.append(rng.choice(["", "  ", "\t"]) + s.replace(" -- ", rng.choice([" -- ", "--", "  --  "])) + sep)
    out.append("}\n")
    return "".join(out)


def _rng(seed: Seed) -> random.Random:
    return seed if isinstance(seed, random.Random) else random.Random(seed)


def _dfs_chains(items: list[tuple[tuple[str, str], tuple[str | None, str | None]]],
                end: Callable[[str, str | None], str]) -> list[str]:
    """Chains along a depth-first walk: each module continues its chain into its first child
    (when no port sits between), its other children start chains of their own. About one
    chain per leaf: the compact way a person writes a tree."""
    children: dict[str, list[tuple[str, str | None, str | None]]] = {}
    has_parent: set[str] = set()
    for (u, v), (pu, pv) in items:
        children.setdefault(u, []).append((v, pu, pv))
        has_parent.add(v)
    roots = [u for (u, _), _ in items if u not in has_parent]
    statements: list[str] = []
    seen_roots: set[str] = set()
    for root in roots:
        if root in seen_roots:
            continue
        seen_roots.add(root)
        # Each pending chain: its text so far, the module it ends at, and whether that module
        # carries a port there (then the chain cannot go on through it).
        pending: list[tuple[list[str], str, bool]] = [([root], root, False)]
        while pending:
            parts, last, ported = pending.pop()
            while True:
                kids = children.get(last, [])
                if not kids:
                    break
                if ported:  # start afresh at `last`, without its port
                    if len(parts) > 1:
                        statements.append(" -- ".join(parts))
                    parts, ported = [last], False
                first, rest = kids[0], kids[1:]
                for v, pu, pv in reversed(rest):
                    pending.append(([end(last, pu), end(v, pv)], v, pv is not None))
                v, pu, pv = first
                if pu is not None:  # `last` would need its port in the middle of the chain
                    pending.append(([end(last, pu), end(v, pv)], v, pv is not None))
                    break
                parts.append(end(v, pv))
                last, ported = v, pv is not None
            if len(parts) > 1:
                statements.append(" -- ".join(parts))
    return statements
