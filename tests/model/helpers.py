"""Targets laid out on the lattice without the layout solver, for tests of ported rule sets."""

from __future__ import annotations

import random

from ggc.model.geometry import STEP
from ggc.pipeline import compile_text
from ggc.ports import PORTS
from ggc.rules.ir import RuleSet


def lattice_tree(n: int, seed: int) -> tuple[list[tuple[int, int]], list[tuple[str, str]]]:
    """A random tree on n modules grown on the square lattice, every module facing north: each
    new module takes a free cell next to a random module that has one. Returns the edges and,
    per edge, the compass ports that face each other (a valid layout by construction)."""
    rng = random.Random(seed)
    cell = [(0, 0)]
    taken = {(0, 0)}
    edges: list[tuple[int, int]] = []
    ports: list[tuple[str, str]] = []
    while len(cell) < n:
        u = rng.randrange(len(cell))
        free = [d for d in range(4) if (cell[u][0] + STEP[d][0], cell[u][1] + STEP[d][1]) not in taken]
        if not free:
            continue
        d = rng.choice(free)
        c = (cell[u][0] + STEP[d][0], cell[u][1] + STEP[d][1])
        taken.add(c)
        edges.append((u, len(cell)))
        ports.append((PORTS[d], PORTS[(d + 2) % 4]))
        cell.append(c)
    return edges, ports


def lattice_source(edges: list[tuple[int, int]], ports: list[tuple[str, str]], name: str = "t") -> str:
    body = "\n".join(f"    n{u}.{p} -- n{v}.{q}" for (u, v), (p, q) in zip(edges, ports))
    return f"target {name} {{\n{body}\n}}\n"


def lattice_rsgp(n: int, seed: int) -> RuleSet:
    """The RSGP rule set of :func:`lattice_tree` with every rule carrying its ports."""
    edges, ports = lattice_tree(n, seed)
    return compile_text(lattice_source(edges, ports)).ruleset
