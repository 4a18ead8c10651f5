"""Shared helpers of the verify tests: seeded random trees and their RSGP rule sets."""

from __future__ import annotations

import random

from ggc.pipeline import compile_text
from ggc.rules.ir import RuleSet


def random_tree_edges(n: int, seed: int, max_degree: int = 4) -> list[tuple[int, int]]:
    """A random tree on n nodes (each new node docks at a random node with a free port)."""
    rng = random.Random(seed)
    deg = [0] * n
    edges = []
    for v in range(1, n):
        u = rng.choice([u for u in range(v) if deg[u] < max_degree])
        deg[u] += 1
        deg[v] += 1
        edges.append((u, v))
    return edges


def tree_source(edges: list[tuple[int, int]], name: str = "t") -> str:
    body = "\n".join(f"    n{u} -- n{v}" for u, v in edges)
    return f"target {name} {{\n{body}\n}}\n"


def rsgp(edges: list[tuple[int, int]]) -> RuleSet:
    return compile_text(tree_source(edges)).ruleset


def has_branch(edges: list[tuple[int, int]]) -> bool:
    deg: dict[int, int] = {}
    for u, v in edges:
        deg[u] = deg.get(u, 0) + 1
        deg[v] = deg.get(v, 0) + 1
    return max(deg.values()) >= 3
