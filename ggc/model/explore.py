"""The reachable states of N modules: one breadth-first search, parametrised by its clients.

A state is a multiset of component types (docs/semantics.md §1), written ``(free, t1, t2, …)``:
the number of free modules, then the ids of the other components in ascending order (a count
vector in sparse form). :func:`search` explores every state reachable from N free modules; a
*moves* function says, for one state, which states it leads to and by which rule, and whether
it holds a complete target. The clients differ only in their moves and in what is recorded:

* :func:`explore` (the verifier): each distinct successor once, with parent pointers to the
  shortest trace; every state is expanded; the state limit truncates.
* :func:`explore_weighted` (the analyser and the counter abstractions): every way a
  transition happens, with its multiplicity (:mod:`ggc.model.weighted`); the first completion
  absorbs; the state limit raises :class:`StateLimit`.

Successors come from cached type transitions, so the work per state is a few tuple operations
per enabled transition. The graph is kept in compressed sparse rows (``array``); nothing
recurses. :func:`successors` is the slow path with witnesses, for traces.
"""

from __future__ import annotations

import sys
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field

from ggc.model.types import FREE, ComponentTypes, Transition, Witness
from ggc.model.weighted import WeightedTransitions

__all__ = ["State", "Progress", "Moves", "StateLimit", "Search", "search", "Exploration", "explore",
           "WeightedExploration", "explore_weighted", "successors"]

State = tuple[int, ...]
Progress = Callable[[int, int, float], None]
#: For one state: the states its moves lead to, the rule tag of each move (None: not
#: recorded), and whether the state holds a complete target.
Moves = Callable[[State], tuple[list[State], list[int] | None, bool]]


class StateLimit(Exception):
    """The reachable states outnumber the limit of a search that must be complete."""

    def __init__(self, limit: int) -> None:
        super().__init__(f"more than {limit:,} reachable states")
        self.limit = limit


@dataclass(frozen=True, slots=True)
class Search:
    """What :func:`search` found: the states in discovery order and the moves between them in
    compressed sparse rows (the moves of state i are ``succ[offsets[i]:offsets[i + 1]]``)."""

    modules: int
    states: list[State]
    goal: bytearray
    #: The state each state was first reached from, and the tag of that move (state 0: 0).
    parent: array[int]
    parent_tag: array[int]
    offsets: array[int]
    succ: array[int]
    #: Whether the state limit stopped the search (states past ``expanded`` are unexpanded).
    truncated: bool
    expanded: int
    seconds: float


def search(modules: int, moves: Moves, is_goal: Callable[[State], bool], *, distinct: bool,
           max_states: int | None = None, progress: Progress | None = None) -> Search:
    """Every state reachable from ``modules`` free modules under ``moves``.

    ``distinct``: each successor is recorded once per state and self-loops are dropped, and a
    search that reaches ``max_states`` stops after the state it is expanding (``truncated``;
    ``is_goal`` flags the states left unexpanded). Otherwise every move is recorded, in the
    order ``moves`` gives them, and reaching the limit raises :class:`StateLimit`.
    """
    start = time.perf_counter()
    init: State = (modules,)
    states: list[State] = [init]
    index: dict[State, int] = {init: 0}
    parent = array("i", [0])
    parent_tag = array("i", [0])
    offsets = array("q", [0])
    succ = array("i")
    goal = bytearray()
    limit = max_states if max_states is not None else sys.maxsize
    truncated = False
    i = 0
    next_report = 4096
    add_succ = succ.append
    while i < len(states):
        if i >= next_report and progress is not None:
            progress(i, len(states), time.perf_counter() - start)
            next_report = i + 4096
        cand, tags, is_goal_i = moves(states[i])
        goal.append(is_goal_i)
        if distinct:
            assert tags is not None
            done = {i}  # successors already recorded (and no self-loops)
            for new, tag in zip(cand, tags):
                j = index.get(new)
                if j is None:
                    if len(states) >= limit:
                        truncated = True
                        continue
                    j = len(states)
                    index[new] = j
                    states.append(new)
                    parent.append(i)
                    parent_tag.append(tag)
                elif j in done:
                    continue
                done.add(j)
                add_succ(j)
        else:
            for k, new in enumerate(cand):
                j = index.get(new)
                if j is None:
                    if len(states) >= limit:
                        raise StateLimit(limit)
                    j = len(states)
                    index[new] = j
                    states.append(new)
                    parent.append(i)
                    parent_tag.append(tags[k] if tags is not None else 0)
                add_succ(j)
        offsets.append(len(succ))
        i += 1
        if truncated:
            break
    expanded = i
    for s in states[expanded:]:
        goal.append(is_goal(s))
    while len(offsets) < len(states) + 1:
        offsets.append(len(succ))
    if progress is not None:
        progress(expanded, len(states), time.perf_counter() - start)
    return Search(modules, states, goal, parent, parent_tag, offsets, succ, truncated, expanded,
                  time.perf_counter() - start)


# -- the verifier: distinct successors and shortest traces ----------------------------------

@dataclass(frozen=True, slots=True)
class Exploration:
    """The explored state graph for one number of modules, each successor once."""

    modules: int
    states: list[State]
    #: The state each state was first reached from, and the rule id of that step.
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


def explore(types: ComponentTypes, modules: int, max_states: int | None = None,
            progress: Progress | None = None) -> Exploration:
    """Explore every state reachable from ``modules`` free modules (at most ``max_states``),
    each distinct successor once, with the rule of the step that first reached each state."""
    unary_seen: dict[int, list[Transition]] = {}
    binary_seen: dict[tuple[int, int], list[Transition]] = {}
    complete = types.complete
    found = search(modules, _distinct_moves(types, unary_seen, binary_seen),
                   lambda s: any(complete[t] for t in s[1:]), distinct=True,
                   max_states=max_states, progress=progress)
    return Exploration(modules, found.states, found.parent, found.parent_tag, found.offsets,
                       found.succ, found.goal, found.truncated, found.expanded, found.seconds,
                       unary_seen, binary_seen)


def _distinct_moves(types: ComponentTypes, unary_seen: dict[int, list[Transition]],
                    binary_seen: dict[tuple[int, int], list[Transition]]) -> Moves:
    """Moves by the distinct transitions of each type and each pair of types present (every
    pair once, unordered), recording the types and pairs met in ``*_seen``."""
    complete = types.complete
    needs = types.needs_mask
    has = types.has_mask
    unary_of = types.unary_of
    binary_of = types.binary_of

    def moves(s: State) -> tuple[list[State], list[int], bool]:
        f = s[0]
        rest = s[1:]
        k = len(rest)
        is_goal = False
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
                is_goal = True
            minus_t = rest[:p] + rest[p + 1:]
            trs = unary_seen.get(t)
            if trs is None:
                trs = unary_seen[t] = unary_of(t)
            for rid, df, prod in trs:
                push((f + df,) + tuple(sorted(minus_t + prod)))
                push_rule(rid)
            if f >= 1 and needs[t] & has[FREE]:
                key = (FREE, t)
                trs = binary_seen.get(key)
                if trs is None:
                    trs = binary_seen[key] = binary_of(FREE, t)
                for rid, _df, prod in trs:
                    push((f - 1,) + tuple(sorted(minus_t + prod)))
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
                            push((f,) + tuple(sorted(minus_tt + prod)))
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
                                push((f,) + tuple(sorted(minus_tu + prod)))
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
                push((f - 2,) + tuple(sorted(rest + prod)))
                push_rule(rid)
        return cand, crule, is_goal

    return moves


def successors(types: ComponentTypes, s: State) -> list[tuple[State, int, Witness]]:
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
        for tr, w in zip(types.unary_of(t), types.unary_witness[t]):
            emit([t], tr[1], tr[2], tr[0], w)
    pools = ([FREE] if f >= 1 else []) + distinct
    for a_i, a in enumerate(pools):
        for b in pools[a_i:]:
            if a == b:
                avail = (f if a == FREE else rest.count(a)) >= 2
            else:
                avail = True
            if not avail or not types.interacts(a, b):
                continue
            trs = types.binary_of(a, b)
            for tr, w in zip(trs, types.binary_witness[(a, b)]):
                consumed = [x for x in (a, b) if x != FREE]
                nfree = (a == FREE) + (b == FREE)
                emit(consumed, -nfree, tr[2], tr[0], w)
    return out


# -- the analyser and the counter abstractions: every move, weighted -------------------------

@dataclass(frozen=True, slots=True)
class WeightedExploration:
    """The reachable states with every way each transition happens: move k of state i goes to
    ``succ[k]`` by rule index ``rule[k]`` started by a module labelled ``label[k]``, with
    coefficient ``coef[k]`` (see :mod:`ggc.model.weighted`). States holding a complete target
    are absorbing (no moves)."""

    modules: int
    states: list[State]
    goal: bytearray
    offsets: array[int]
    succ: array[int]
    rule: list[int]
    label: list[int]
    coef: list[float]
    weighted: WeightedTransitions
    seconds: float


def explore_weighted(weighted: WeightedTransitions, max_states: int | None = None) -> WeightedExploration:
    """Every state reachable from ``weighted.modules`` free modules, with every weighted move
    (moves that lead to the same state by the same rule and label are summed into one).

    Raises
    ------
    StateLimit : more than ``max_states`` reachable states.
    """
    rule: list[int] = []
    label: list[int] = []
    coef: list[float] = []
    complete = weighted.types.complete
    found = search(weighted.modules, _weighted_moves(weighted, rule, label, coef),
                   lambda s: any(complete[t] for t in s[1:]), distinct=False, max_states=max_states)
    return WeightedExploration(found.modules, found.states, found.goal, found.offsets, found.succ,
                               rule, label, coef, weighted, found.seconds)


def _runs(rest: tuple[int, ...]) -> list[tuple[int, int, int]]:
    """(type, count, first position) of each distinct type in a sorted tuple."""
    out = []
    p, k = 0, len(rest)
    while p < k:
        q = p + 1
        while q < k and rest[q] == rest[p]:
            q += 1
        out.append((rest[p], q - p, p))
        p = q
    return out


def _weighted_moves(weighted: WeightedTransitions, rule: list[int], label: list[int],
                    coef: list[float]) -> Moves:
    """Moves by every weighted transition of each type and each ordered pair of types present,
    times the number of ways the state offers it; the rule, label and coefficient of each move
    are appended to ``rule``, ``label`` and ``coef``."""
    types = weighted.types
    complete = types.complete
    has = types.has_mask
    needs = weighted.needs
    unary_of = weighted.unary_of
    binary_of = weighted.binary_of
    add_rule, add_label, add_coef = rule.append, label.append, coef.append

    def moves(s: State) -> tuple[list[State], None, bool]:
        f, rest = s[0], s[1:]
        for t in rest:
            if complete[t]:
                return [], None, True
        acc: dict[tuple[State, int, int], float] = {}
        present = ([(FREE, f, -1)] if f else []) + _runs(rest)
        for t, ct, p in present:
            if t != FREE:
                minus_t = rest[:p] + rest[p + 1:]
                for ri, lab, c, df, prod in unary_of(t):
                    key = ((f + df,) + tuple(sorted(minus_t + prod)), ri, lab)
                    acc[key] = acc.get(key, 0.0) + c * ct
            need = needs(t)
            if not need:
                continue
            for u, cu, q in present:
                if not need & has[u]:
                    continue
                mult = ct * (ct - 1) if u == t else ct * cu
                if mult == 0:
                    continue
                trs = binary_of(t, u)
                if not trs:
                    continue
                if t == FREE and u == FREE:
                    nf, left = f - 2, rest
                elif t == FREE or u == FREE:
                    pos = q if t == FREE else p
                    nf, left = f - 1, rest[:pos] + rest[pos + 1:]
                elif u == t:
                    nf, left = f, rest[:p] + rest[p + 2:]
                else:
                    a, b = sorted((p, q))
                    nf, left = f, rest[:a] + rest[a + 1:b] + rest[b + 1:]
                for ri, lab, c, tid in trs:
                    key = ((nf,) + tuple(sorted(left + (tid,))), ri, lab)
                    acc[key] = acc.get(key, 0.0) + c * mult
        cand: list[State] = []
        push = cand.append
        for (new, ri, lab), c in acc.items():
            push(new)
            add_rule(ri)
            add_label(lab)
            add_coef(c)
        return cand, None, False

    return moves
