"""RSGP — the Reversible Single Growth Point algorithm (thesis Algorithms 1–4, docs/semantics.md §3).

Given a target tree, produce construction rules along a depth-first traversal from a leaf,
communication rules that walk the growth point back to the branch node that still has
unattached children, the exact reversal of every forward rule but the last, and FRR weights.
Everything is linear in the number of modules and iterative (deep trees do not recurse).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from ggc.dsl.lower import Edge, TargetTree
from ggc.rules.ir import FREE_LABEL, Provenance, Rule, RuleKind, RuleSet, Step, Target

__all__ = ["DEFAULT_FRR", "compile_tree", "default_start", "growth_plan", "target_of"]

#: The thesis's sample run (Fig. 5.2) uses FRR 6; so does ggc unless told otherwise.
DEFAULT_FRR = 6


def _bfs(adj: Sequence[Sequence[int]], src: int) -> list[int]:
    dist = [-1] * len(adj)
    dist[src] = 0
    queue = [src]
    for x in queue:
        dx = dist[x] + 1
        for y in adj[x]:
            if dist[y] < 0:
                dist[y] = dx
                queue.append(y)
    return dist


def _index_adjacency(nodes: Sequence[str], edges: Sequence[tuple[str, str]]) -> list[list[int]]:
    index = {n: i for i, n in enumerate(nodes)}
    adj: list[list[int]] = [[] for _ in nodes]
    for u, v in edges:
        adj[index[u]].append(index[v])
        adj[index[v]].append(index[u])
    return adj


def default_start(nodes: Sequence[str], edges: Sequence[tuple[str, str]],
                  adj: list[list[int]] | None = None) -> str:
    """The start leaf that minimises communication rules: an end of a longest path.

    RSGP never walks back along the path from the start to the last attached leaf, so the
    communication rules number ``|V| - 1 - ecc(start)``; the minimum is at a diameter end.
    In a tree ``ecc(v) = max(d(v, a), d(v, b))`` for the ends a, b of any one diameter, which
    finds every diameter end in linear time. Ties go to the module declared first.
    """
    if adj is None:
        adj = _index_adjacency(nodes, edges)
    d0 = _bfs(adj, 0)
    a = max(range(len(nodes)), key=lambda i: (d0[i], -i))
    da = _bfs(adj, a)
    b = max(range(len(nodes)), key=lambda i: (da[i], -i))
    db = _bfs(adj, b)
    diameter = da[b]
    for i in range(len(nodes)):
        if len(adj[i]) == 1 and max(da[i], db[i]) == diameter:
            return nodes[i]
    raise AssertionError("a tree with two or more modules has a diameter end")  # pragma: no cover


def growth_plan(nodes: Sequence[str], edges: Sequence[tuple[str, str]], start: str,
                adj: list[list[int]] | None = None) -> tuple[list[tuple[bool, int, int]], list[int]]:
    """The RSGP growth order over node indices, and each node's parent (the root's is itself).

    A step ``(True, x, y)`` attaches y to the growth point x; ``(False, y, x)`` walks the growth
    point back from y to its parent x. Children are visited by increasing subtree height (ties:
    declaration order), so the deepest is last and needs no walk back.
    """
    index = {n: i for i, n in enumerate(nodes)}
    if adj is None:
        adj = _index_adjacency(nodes, edges)
    root = index[start]
    n = len(nodes)
    parent = [-1] * n
    order = [root]
    parent[root] = root
    for x in order:
        for y in adj[x]:
            if parent[y] < 0:
                parent[y] = x
                order.append(y)
    height = [0] * n
    for x in reversed(order):
        p = parent[x]
        if p != x and height[x] + 1 > height[p]:
            height[p] = height[x] + 1
    children: list[list[int]] = [[] for _ in range(n)]
    for x in order[1:]:
        children[parent[x]].append(x)
    for ch in children:
        if len(ch) > 1:
            ch.sort(key=height.__getitem__)  # stable: declaration order breaks ties
    # The final path: from the root, always the last (deepest) child. It is never walked back.
    on_final = [False] * n
    x = root
    on_final[x] = True
    while children[x]:
        x = children[x][-1]
        on_final[x] = True

    plan: list[tuple[bool, int, int]] = []
    # Iterative DFS: a stack of (node, position of its next child).
    stack: list[list[int]] = [[root, 0]]
    while stack:
        frame = stack[-1]
        x, i = frame
        kids = children[x]
        if i < len(kids):
            frame[1] = i + 1
            c = kids[i]
            plan.append((True, x, c))
            stack.append([c, 0])
            continue
        stack.pop()
        if stack and not on_final[x]:
            plan.append((False, x, parent[x]))
    return plan, parent


def compile_tree(tree: TargetTree, frr: float | int | None = None, start: str | None = None,
                 modules: int | None = None) -> RuleSet:
    """Compile a checked target tree into its RSGP rule set.

    Parameters
    ----------
    tree
        A target from :func:`ggc.dsl.lower.lower` (a tree with at least two modules).
    frr
        The Forward Reaction Rate: weight of every forward rule (reversals weigh 1).
        Defaults to the target's ``frr`` setting, then :data:`DEFAULT_FRR`.
    start
        The leaf growth starts from. Defaults to the ``start`` setting, then
        :func:`default_start`. The caller has checked that it is a leaf.
    modules
        The number of modules in the environment to record (defaults to the setting).

    Returns
    -------
    RuleSet
        Forward rules first, in growth order (ids 1…F; the last one is irreversible), then
        the reversal of each forward rule but the last, in the same order.
    """
    nodes = tree.nodes
    target = target_of(tree)
    pairs = target.edges
    weight = frr if frr is not None else tree.settings.frr if tree.settings.frr is not None else DEFAULT_FRR
    if start is None:
        start = tree.settings.start
    if modules is None:
        modules = tree.settings.modules

    index = {n: i for i, n in enumerate(nodes)}
    adj = _index_adjacency(nodes, pairs)
    if start is None:
        start = default_start(nodes, pairs, adj)
    plan, parent = growth_plan(nodes, pairs, start, adj)
    # Each non-root node's edge to its parent, with the ports as (parent's, child's).
    up_edge: list[Edge | None] = [None] * len(nodes)
    up_ports: list[tuple[str | None, str | None]] = [(None, None)] * len(nodes)
    for e in tree.edges:
        iu, iv = index[e.u], index[e.v]
        if parent[iv] == iu:
            up_edge[iv], up_ports[iv] = e, (e.port_u, e.port_v)
        else:
            up_edge[iu], up_ports[iu] = e, (e.port_v, e.port_u)

    counter = [0] * len(nodes)
    current = [FREE_LABEL] * len(nodes)
    forward: list[Rule] = []
    append = forward.append
    construct, communicate = RuleKind.CONSTRUCT, RuleKind.COMMUNICATE
    step_construct, step_walk = Step.CONSTRUCT, Step.WALK_BACK
    for rid, (attach, a, b) in enumerate(plan, start=1):
        child = b if attach else a
        edge = up_edge[child]
        assert edge is not None
        pp, pc = up_ports[child]
        lhs = (current[a], current[b])
        ka = counter[a] = counter[a] + 1
        kb = counter[b] = counter[b] + 1
        # A module's k-th label is "MODULE:k": readable, unique to it, never the free label.
        la = current[a] = f"{nodes[a]}:{ka}"
        lb = current[b] = f"{nodes[b]}:{kb}"
        if attach:
            append(Rule(rid, construct, lhs, (la, lb), weight, None, False, (pp, pc),
                        Provenance(step_construct, (nodes[a], nodes[b]), edge.span)))
        else:
            append(Rule(rid, communicate, lhs, (la, lb), weight, None, False, (pc, pp),
                        Provenance(step_walk, (nodes[a], nodes[b]), edge.span)))
    last = forward[-1]
    forward[-1] = Rule(last.id, last.kind, last.lhs, last.rhs, last.weight, None, True,
                       last.ports, last.provenance)
    reversals: list[Rule] = []
    next_id = len(forward) + 1
    destroy, step_rev = RuleKind.DESTROY, Step.REVERSAL
    for r in forward[:-1]:
        p = r.provenance
        reversals.append(Rule(next_id, destroy if r.kind is construct else communicate, r.rhs,
                              r.lhs, 1, r.id, False, r.ports, Provenance(step_rev, p.edge, p.span)))
        next_id += 1
    return RuleSet(replace(target, final_labels=tuple(current)), tuple(forward) + tuple(reversals),
                   FREE_LABEL, weight, modules, start)


def target_of(tree: TargetTree) -> Target:
    """The IR's view of a checked target tree: its modules, edges and annotated ports, with the
    source spans of the target, its modules, edges and port annotations (no final labels: those
    come from compiling it)."""
    edges = tree.edges
    edge_ports = tuple((e.port_u, e.port_v) for e in edges)
    port_spans = tuple(e.port_spans for e in edges)
    if all(p == (None, None) for p in edge_ports):
        # The canonical "no ports given" (rules.json leaves the key out).
        edge_ports, port_spans = (), ()
    return Target(tree.name, tree.nodes, tuple((e.u, e.v) for e in edges), edge_ports, None,
                  tree.span, tree.node_spans, tuple(e.span for e in edges), port_spans)
