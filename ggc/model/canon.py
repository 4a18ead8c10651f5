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

    def rooted(self, labels: Sequence[int], adj: Adjacency, roots: Sequence[int],
               ports: Adjacency | None = None) -> list[int]:
        """Codes of every node of the tree hanging from ``roots`` (one root, or the two ends of
        an edge, each then excluding the other). Unreached nodes keep code -1. With ``ports``
        (``ports[u][i]``: the port of u on its edge to ``adj[u][i]``) a child's code carries
        the ports at both ends of the edge to its parent."""
        n = len(labels)
        parent = [-2] * n
        order: list[int] = []
        if len(roots) == 2:
            a, b = roots
            parent[a], parent[b] = b, a
        else:
            parent[roots[0]] = -1
        order.extend(roots)
        #: Per node: (port of its parent on the edge, its own port on the edge).
        up: list[tuple[int, int]] = [(-1, -1)] * n if ports is not None else []
        for v in order:
            pv = parent[v]
            for i, w in enumerate(adj[v]):
                if w != pv and parent[w] == -2:
                    parent[w] = v
                    order.append(w)
                    if ports is not None:
                        up[w] = (ports[v][i], ports[w][list(adj[w]).index(v)])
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
                if ports is not None:
                    c = self._intern(("p", up[v][0], up[v][1], c), ())
                kids[p].append(c)
        return code

    def key(self, labels: Sequence[int], adj: Adjacency, ports: Adjacency | None = None) -> int:
        """The canonical id of a labelled tree: equal ids exactly for isomorphic trees (with
        ``ports``, laid out as in :meth:`rooted`: for isomorphisms that keep every edge's
        ports at both ends)."""
        cs = centres(adj)
        if len(cs) == 1:
            code = self.rooted(labels, adj, cs, ports)
            return self._intern(("v", code[cs[0]]), ())
        a, b = cs
        code = self.rooted(labels, adj, cs, ports)
        if ports is None:
            lo, hi = sorted((code[a], code[b]))
            return self._intern(("e", lo, hi), ())
        # The central edge joins port pa of a to port pb of b: each half is known by its code
        # and the port its root uses on that edge.
        pa = ports[a][list(adj[a]).index(b)]
        pb = ports[b][list(adj[b]).index(a)]
        x, y = sorted(((code[a], pa), (code[b], pb)))
        return self._intern(("E", x, y), ())

    def shape_root(self, adj: Adjacency) -> int:
        """The rooted code of the unlabelled tree rooted at its (first) centre."""
        cs = centres(adj)
        code = self.rooted([SHAPE_LABEL] * len(adj), adj, cs[:1])
        return code[cs[0]]

    def shape(self, adj: Adjacency, ports: Adjacency | None = None) -> int:
        """The canonical id of the unlabelled tree (with ``ports``: of the tree whose edges are
        labelled with their ports only)."""
        return self.key([SHAPE_LABEL] * len(adj), adj, ports)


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

    def embedding(self, adj: Adjacency) -> list[int] | None:
        """One map of the tree's nodes to distinct vertices of G that keeps every edge (None:
        the tree does not embed)."""
        n = len(adj)
        if n > len(self._adj):
            return None
        if n == 1:
            return [0]
        root = centres(adj)[0]
        codes = self._canon.rooted([SHAPE_LABEL] * n, adj, [root])
        start = next((v for v in range(len(self._adj)) if self._emb(codes[root], v, -1)), None)
        if start is None:
            return None
        image = [-1] * n
        image[root] = start
        # Top down: the children of each placed node are matched to its image's neighbours
        # (away from the parent's image), as the memo says they can be.
        order = [(root, -1)]
        for x, px in order:
            kids = [w for w in adj[x] if w != px]
            y = image[x]
            parent_image = image[px] if px >= 0 else -1
            nbrs = [w for w in self._adj[y] if w != parent_image]
            owner = self._assign([codes[k] for k in kids], nbrs, y)
            for j, i in enumerate(owner):
                if i >= 0:
                    image[kids[i]] = nbrs[j]
            order.extend((k, x) for k in kids)
        return image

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
        return sum(1 for i in self._assign(list(kids), nbrs, v) if i >= 0) == len(kids)

    def _assign(self, kids: list[int], nbrs: list[int], v: int) -> list[int]:
        """A maximum matching of the child codes ``kids`` to the neighbours ``nbrs`` of v that
        can host them: per neighbour, the index of its child (-1: none). Kuhn's augmenting
        paths; degrees are small (a module has a handful of ports)."""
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

        for i in range(len(kids)):
            augment(i, [False] * len(nbrs))
        return owner
