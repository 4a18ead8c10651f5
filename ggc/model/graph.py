"""Graph analyses of an explored state space, on its compressed sparse rows.

A graph is given by ``offsets`` and ``succ`` (node i has the edges
``i → succ[offsets[i]:offsets[i + 1]]``), as :mod:`ggc.model.explore` keeps it; the backward
analyses run on the reversed rows; nothing recurses.
"""

from __future__ import annotations

from array import array

__all__ = ["reverse_rows", "backward_reach", "bottom_sccs"]


def reverse_rows(offsets: array[int], succ: array[int]) -> tuple[array[int], array[int]]:
    """The predecessor rows (offsets, sources) of a graph."""
    n = len(offsets) - 1
    count = array("q", bytes(8 * (n + 1)))
    for v in succ:
        count[v + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    pos = array("q", count)
    pred = array("i", bytes(4 * len(succ)))
    for u in range(n):
        for e in range(offsets[u], offsets[u + 1]):
            v = succ[e]
            pred[pos[v]] = u
            pos[v] += 1
    return count, pred


def backward_reach(rows: tuple[array[int], array[int]], sources: list[int], n: int) -> bytearray:
    """Which states can reach one of ``sources`` (a flag per state)."""
    offsets, pred = rows
    mark = bytearray(n)
    stack = []
    for s in sources:
        if not mark[s]:
            mark[s] = 1
            stack.append(s)
    while stack:
        v = stack.pop()
        for e in range(offsets[v], offsets[v + 1]):
            u = pred[e]
            if not mark[u]:
                mark[u] = 1
                stack.append(u)
    return mark


def bottom_sccs(offsets: array[int], succ: array[int], within: bytearray) -> list[list[int]]:
    """The bottom strongly connected components of the sub-graph of states flagged ``within``
    (which must be closed under successors). Iterative Tarjan; components in discovery order."""
    n = len(offsets) - 1
    idx = array("i", [-1]) * n
    low = array("i", [0]) * n
    comp = array("i", [-1]) * n
    on_stack = bytearray(n)
    stack: list[int] = []
    counter = 0
    bottoms: list[list[int]] = []
    ncomp = 0
    for root in range(n):
        if not within[root] or idx[root] >= 0:
            continue
        work = [(root, offsets[root])]
        idx[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = 1
        while work:
            v, e = work[-1]
            end = offsets[v + 1]
            pushed = False
            while e < end:
                w = succ[e]
                e += 1
                if idx[w] < 0:
                    work[-1] = (v, e)
                    idx[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = 1
                    work.append((w, offsets[w]))
                    pushed = True
                    break
                if on_stack[w] and idx[w] < low[v]:
                    low[v] = idx[w]
            if pushed:
                continue
            work.pop()
            if work:
                u = work[-1][0]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == idx[v]:
                members = []
                while True:
                    w = stack.pop()
                    on_stack[w] = 0
                    comp[w] = ncomp
                    members.append(w)
                    if w == v:
                        break
                bottom = True
                for m in members:
                    for e2 in range(offsets[m], offsets[m + 1]):
                        if comp[succ[e2]] != ncomp:
                            bottom = False
                            break
                    if not bottom:
                        break
                ncomp += 1
                if bottom:
                    members.sort()
                    bottoms.append(members)
    return bottoms
