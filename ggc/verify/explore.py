"""Breadth-first exploration of the state graph, and the graph analyses on it.

A state is a multiset of component types, written ``(free, t1, t2, …)``: the number of free
modules, then the ids of the other components in ascending order (a count vector in sparse
form). Successors come from the cached type transitions of :class:`~ggc.verify.model.Model`,
so the work per state is a few tuple operations per enabled transition. The graph is kept in
compressed sparse rows (``array``), parents give the shortest trace to every state, and the
backward analyses run on the reversed rows; nothing recurses.
"""

from __future__ import annotations

import sys
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field

from ggc.verify.model import FREE, Model, Transition, Witness

__all__ = ["Exploration", "explore", "State", "successors", "backward_reach", "bottom_sccs"]

State = tuple[int, ...]
Progress = Callable[[int, int, float], None]


@dataclass(slots=True)
class Exploration:
    """The explored state graph for one number of modules."""

    modules: int
    states: list[State]
    parent: array[int]
    parent_rule: array[int]
    offsets: array[int]
    succ: array[int]
    goal: bytearray
    #: Whether the state limit stopped exploration (states past ``expanded`` are unexpanded).
    truncated: bool
    expanded: int
    seconds: float
    #: The types and type pairs met in reachable states, with their transitions.
    unary_seen: dict[int, list[Transition]] = field(default_factory=dict)
    binary_seen: dict[tuple[int, int], list[Transition]] = field(default_factory=dict)

    @property
    def transitions(self) -> int:
        return len(self.succ)

    def depth(self, i: int) -> int:
        d = 0
        while i > 0:
            i = self.parent[i]
            d += 1
        return d

    def path(self, i: int) -> list[int]:
        """State indices from the all-free state to state i (shortest)."""
        out = [i]
        while i > 0:
            i = self.parent[i]
            out.append(i)
        out.reverse()
        return out


def explore(model: Model, modules: int, max_states: int | None = None,
            progress: Progress | None = None) -> Exploration:
    """Explore every state reachable from ``modules`` free modules (at most ``max_states``)."""
    start = time.perf_counter()
    init: State = (modules,)
    states: list[State] = [init]
    index: dict[State, int] = {init: 0}
    parent = array("i", [0])
    parent_rule = array("i", [0])
    offsets = array("q", [0])
    succ = array("i")
    goal = bytearray()
    unary_seen: dict[int, list[Transition]] = {}
    binary_seen: dict[tuple[int, int], list[Transition]] = {}
    complete = model.complete
    needs = model.needs_mask
    has = model.has_mask
    unary_of = model.unary_of
    binary_of = model.binary_of
    limit = max_states if max_states is not None else sys.maxsize
    truncated = False
    i = 0
    next_report = 4096
    add_succ = succ.append

    while i < len(states):
        if i >= next_report and progress is not None:
            progress(i, len(states), time.perf_counter() - start)
            next_report = i + 4096
        s = states[i]
        f = s[0]
        rest = s[1:]
        k = len(rest)
        is_goal = 0
        cand: list[State] = []
        crule: list[int] = []
        push, push_rule = cand.append, crule.append
        p = 0
        while p < k:
            t = rest[p]
            q = p + 1
            while q < k and rest[q] == t:
                q += 1
            if complete[t]:
                is_goal = 1
            minus_t = rest[:p] + rest[p + 1:]
            trs = unary_seen.get(t)
            if trs is None:
                trs = unary_seen[t] = unary_of(t)
            for rid, df, prod in trs:
                new = (f + df,) + tuple(sorted(minus_t + prod))
                push(new)
                push_rule(rid)
            if f >= 1 and needs[t] & has[FREE]:
                key = (FREE, t)
                trs = binary_seen.get(key)
                if trs is None:
                    trs = binary_seen[key] = binary_of(FREE, t)
                for rid, _df, prod in trs:
                    new = (f - 1,) + tuple(sorted(minus_t + prod))
                    push(new)
                    push_rule(rid)
            nt = needs[t]
            if nt:
                if q - p >= 2 and nt & has[t]:
                    key = (t, t)
                    trs = binary_seen.get(key)
                    if trs is None:
                        trs = binary_seen[key] = binary_of(t, t)
                    if trs:
                        minus_tt = rest[:p] + rest[p + 2:]
                        for rid, _df, prod in trs:
                            new = (f,) + tuple(sorted(minus_tt + prod))
                            push(new)
                            push_rule(rid)
                r = q
                while r < k:
                    u = rest[r]
                    if nt & has[u]:
                        key = (t, u)
                        trs = binary_seen.get(key)
                        if trs is None:
                            trs = binary_seen[key] = binary_of(t, u)
                        if trs:
                            minus_tu = rest[:p] + rest[p + 1:r] + rest[r + 1:]
                            for rid, _df, prod in trs:
                                new = (f,) + tuple(sorted(minus_tu + prod))
                                push(new)
                                push_rule(rid)
                    r += 1
                    while r < k and rest[r] == u:
                        r += 1
            p = q
        if f >= 2 and needs[FREE] & has[FREE]:
            key = (FREE, FREE)
            trs = binary_seen.get(key)
            if trs is None:
                trs = binary_seen[key] = binary_of(FREE, FREE)
            for rid, _df, prod in trs:
                new = (f - 2,) + tuple(sorted(rest + prod))
                push(new)
                push_rule(rid)
        goal.append(is_goal)
        done = {i}  # successors already recorded (and no self-loops)
        for new, rid in zip(cand, crule):
            j = index.get(new)
            if j is None:
                if len(states) >= limit:
                    truncated = True
                    continue
                j = len(states)
                index[new] = j
                states.append(new)
                parent.append(i)
                parent_rule.append(rid)
            elif j in done:
                continue
            done.add(j)
            add_succ(j)
        offsets.append(len(succ))
        i += 1
        if truncated:
            break
    expanded = i
    for s in states[expanded:]:
        goal.append(1 if any(complete[t] for t in s[1:]) else 0)
    while len(offsets) < len(states) + 1:
        offsets.append(len(succ))
    if progress is not None:
        progress(expanded, len(states), time.perf_counter() - start)
    return Exploration(modules, states, parent, parent_rule, offsets, succ, goal, truncated,
                       expanded, time.perf_counter() - start, unary_seen, binary_seen)


def reverse_rows(ex: Exploration) -> tuple[array[int], array[int]]:
    """The predecessor rows (offsets, sources) of the explored graph."""
    n = len(ex.states)
    succ = ex.succ
    count = array("q", bytes(8 * (n + 1)))
    for v in succ:
        count[v + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    pos = array("q", count)
    pred = array("i", bytes(4 * len(succ)))
    offsets = ex.offsets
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


def bottom_sccs(ex: Exploration, within: bytearray) -> list[list[int]]:
    """The bottom strongly connected components of the sub-graph of states flagged ``within``
    (which must be closed under successors). Iterative Tarjan; components in discovery order."""
    n = len(ex.states)
    offsets, succ = ex.offsets, ex.succ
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


def successors(model: Model, s: State) -> list[tuple[State, int, Witness]]:
    """Every successor of a state with the rule and its witness (the slow path, for traces)."""
    f, rest = s[0], list(s[1:])
    out: list[tuple[State, int, Witness]] = []

    def emit(consumed: list[int], df: int, prod: tuple[int, ...], rid: int, wit: Witness) -> None:
        left = list(rest)
        for c in consumed:
            left.remove(c)
        out.append(((f + df,) + tuple(sorted(left + list(prod))), rid, wit))

    distinct = sorted(set(rest))
    for t in distinct:
        for tr, w in zip(model.unary_of(t), model.unary_witness[t]):
            emit([t], tr[1], tr[2], tr[0], w)
    pools = ([FREE] if f >= 1 else []) + distinct
    for a_i, a in enumerate(pools):
        for b in pools[a_i:]:
            if a == b:
                avail = (f if a == FREE else rest.count(a)) >= 2
            else:
                avail = True
            if not avail or not model.interacts(a, b):
                continue
            trs = model.binary_of(a, b)
            for tr, w in zip(trs, model.binary_witness[(a, b)]):
                consumed = [x for x in (a, b) if x != FREE]
                nfree = (a == FREE) + (b == FREE)
                emit(consumed, -nfree, tr[2], tr[0], w)
    return out
