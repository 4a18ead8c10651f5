"""Canonical forms of labelled trees (AHU, rooted at the centre) and subtree embedding.

A component of a configuration is a labelled tree (docs/semantics.md §1). Two components are the
same *type* when they are isomorphic as labelled trees. :class:`Canon` interns the rooted
codes of the Aho–Hopcroft–Ullman encoding: the code of a node is the interned pair
``(label, sorted codes of its children)``, so two rooted trees are isomorphic exactly when
their codes are equal. An unrooted tree is rooted at its centre; a tree with two centres is
keyed by the unordered pair of its two halves. Everything is iterative and linear in the
size of the tree (up to the sort of each node's children).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["Canon", "Adjacency", "centres", "SubtreeOracle"]

Adjacency = Sequence[Sequence[int]]

#: The label used for unlabelled shapes (real label ids are >= 0).
SHAPE_LABEL = -1


def centres(adj: Adjacency) -> list[int]:
    """The one or two centres of a tree (peeling leaves layer by layer)."""
    n = len(adj)
    if n <= 2:
        return list(range(n))
    degree = [len(a) for a in adj]
    layer = [v for v in range(n) if degree[v] <= 1]
    remaining = n
    while remaining > 2:
        remaining -= len(layer)
        nxt: list[int] = []
        for v in layer:
            for w in adj[v]:
                degree[w] -= 1
                if degree[w] == 1:
                    nxt.append(w)
        layer = nxt
    return sorted(layer)


class Canon:
    """An intern table of AHU codes; :meth:`key` gives the canonical id of a labelled tree.

    Ids are dense ints handed out in first-seen order, so a deterministic exploration gives
    deterministic ids. Rooted codes and whole-tree keys share the table (their keys differ).
    """

    __slots__ = ("_codes", "children")

    def __init__(self) -> None:
        self._codes: dict[tuple[object, ...], int] = {}
        #: For each rooted code: the codes of the root's children (sorted); () for keys.
        self.children: list[tuple[int, ...]] = []

    def _intern(self, key: tuple[object, ...], kids: tuple[int, ...]) -> int:
        c = self._codes.get(key)
        if c is None:
            c = len(self.children)
            self._codes[key] = c
            self.children.append(kids)
        return c

    def rooted(self, labels: Sequence[int], adj: Adjacency, roots: Sequence[int]) -> list[int]:
        """Codes of every node of the tree hanging from ``roots`` (one root, or the two ends of
        an edge, each then excluding the other). Unreached nodes keep code -1."""
        n = len(labels)
        parent = [-2] * n
        order: list[int] = []
        if len(roots) == 2:
            a, b = roots
            parent[a], parent[b] = b, a
        else:
            parent[roots[0]] = -1
        order.extend(roots)
        for v in order:
            pv = parent[v]
            for w in adj[v]:
                if w != pv and parent[w] == -2:
                    parent[w] = v
                    order.append(w)
        code = [-1] * n
        kids: list[list[int]] = [[] for _ in range(n)]
        for v in reversed(order):
            ks = kids[v]
            ks.sort()
            t = tuple(ks)
            c = self._intern((labels[v], t), t)
            code[v] = c
            p = parent[v]
            if p >= 0 and not (len(roots) == 2 and v in roots):
                kids[p].append(c)
        return code

    def key(self, labels: Sequence[int], adj: Adjacency) -> int:
        """The canonical id of a labelled tree: equal ids exactly for isomorphic trees."""
        cs = centres(adj)
        if len(cs) == 1:
            code = self.rooted(labels, adj, cs)
            return self._intern(("v", code[cs[0]]), ())
        a, b = cs
        code = self.rooted(labels, adj, cs)
        lo, hi = sorted((code[a], code[b]))
        return self._intern(("e", lo, hi), ())

    def shape_root(self, adj: Adjacency) -> int:
        """The rooted code of the unlabelled tree rooted at its (first) centre."""
        cs = centres(adj)
        code = self.rooted([SHAPE_LABEL] * len(adj), adj, cs[:1])
        return code[cs[0]]

    def shape(self, adj: Adjacency) -> int:
        """The canonical id of the unlabelled tree."""
        return self.key([SHAPE_LABEL] * len(adj), adj)


class SubtreeOracle:
    """Whether an unlabelled tree is isomorphic to a connected subgraph of a fixed tree G.

    T embeds in G iff T rooted at a centre c maps to some vertex v of G with the children of
    every node matched injectively to distinct neighbours (away from the parent) — a bipartite
    matching per (rooted code, directed edge of G), memoised across all queries, so the prefix
    shapes of a growing structure share their work.
    """

    __slots__ = ("_canon", "_adj", "_memo", "_answers")

    def __init__(self, canon: Canon, target_adj: Adjacency) -> None:
        self._canon = canon
        self._adj = [tuple(a) for a in target_adj]
        self._memo: dict[tuple[int, int, int], bool] = {}
        self._answers: dict[int, bool] = {}

    def embeds(self, adj: Adjacency) -> bool:
        if len(adj) > len(self._adj):
            return False
        root = self._canon.shape_root(adj)
        ans = self._answers.get(root)
        if ans is None:
            ans = any(self._emb(root, v, -1) for v in range(len(self._adj)))
            self._answers[root] = ans
        return ans

    def _emb(self, code: int, v: int, parent: int) -> bool:
        """Whether the rooted tree ``code`` maps to v with its children on v's neighbours
        other than ``parent``. Bottom-up with an explicit stack: deep trees do not recurse."""
        memo = self._memo
        stack = [(code, v, parent)]
        while stack:
            key = stack[-1]
            if key in memo:
                stack.pop()
                continue
            c, x, p = key
            kids = self._canon.children[c]
            nbrs = [w for w in self._adj[x] if w != p]
            if len(kids) > len(nbrs):
                memo[key] = False
                stack.pop()
                continue
            missing = [(k, w, x) for k in set(kids) for w in nbrs if (k, w, x) not in memo]
            if missing:
                stack.extend(missing)
                continue
            memo[key] = not kids or self._match(kids, nbrs, x)
            stack.pop()
        return memo[(code, v, parent)]

    def _match(self, kids: tuple[int, ...], nbrs: list[int], v: int) -> bool:
        # Kuhn's augmenting paths; degrees are small (a module has a handful of ports).
        can = [[j for j, w in enumerate(nbrs) if self._memo[(k, w, v)]] for k in kids]
        owner = [-1] * len(nbrs)

        def augment(i: int, seen: list[bool]) -> bool:
            for j in can[i]:
                if not seen[j]:
                    seen[j] = True
                    if owner[j] < 0 or augment(owner[j], seen):
                        owner[j] = i
                        return True
            return False

        return all(augment(i, [False] * len(nbrs)) for i in range(len(kids)))
