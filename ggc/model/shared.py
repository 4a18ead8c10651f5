"""Component types that share structure: the store of the proof for every N
(docs/verify.md, "The proof for every N"; ``ggc.verify.alln``).

:class:`~ggc.model.types.ComponentTypes` keeps every type as an explicit tree with a full
canonical form, O(|t|) per type; the closure of a |V|-module RSGP target has about 1.5 |V|
types of up to |V| modules, so that is quadratic. :class:`SharedTypes` holds the same types
(the same ids, in the same order, with the same module numbering, so reports name the same
types) as deltas:

* a type's modules live in a persistent array (a 32-way trie, path copying): a type made by a
  rule from another shares all but O(log |t|) of its nodes;
* a type knows its *sites* (the edges some edge rule reads, by the labels — rules are indexed
  by the labels they read) and its *open* modules (those some construct reads), kept up to
  date around the modules a rule changes; transitions, rule applications and growth points
  are read off them, never by scanning the tree;
* types are found again by an isomorphism-invariant hash (the multiset of labels and of
  labelled, ported edges), updated in O(degree) per change. Equal hashes are only a
  candidate: two types are the same only when their full canonical forms
  (:class:`~ggc.model.types.ComponentTypes`, today's exact method) agree — a collision never
  merges two types. The inverse of the step that made a type (the reversal of a
  communicate, the destroy of the edge a construct made) is recognised exactly and needs no
  lookup at all.

Module numbering follows :class:`~ggc.model.types.ComponentTypes` (a construct numbers the
first type's modules first, a destroy renumbers each part breadth-first from its end of the
edge). In the closure every construct with a free module puts the free module first, so a
type's external module k is stored at internal index ``size - 1 - k``: a construct with a
free module appends one trie entry.

Where a type cannot be derived in O(log |t|) — a construct of two non-free types, a destroy
that is not the inverse of the construct that made the type, completeness of a type built
that way — it is materialised and interned explicitly in a scratch
:class:`~ggc.model.types.ComponentTypes` (O(|t|), exact).
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.model.tables import NO_PORT
from ggc.model.types import (
    FREE,
    Application,
    ComponentTypes,
    EdgeRule,
    Ports,
    Transition,
    Witness,
    split_at_edge,
)
from ggc.ports import PORTS

__all__ = ["SharedTypes", "Tree"]

_SHIFT = 5
_WIDTH = 1 << _SHIFT
_MASK = _WIDTH - 1
_M64 = (1 << 64) - 1

#: One module: its label, its neighbours (internal indices) and the port of each edge.
_Record = tuple[int, tuple[int, ...], tuple[int, ...]]
#: A labelled tree in the numbering of :class:`~ggc.model.types.ComponentTypes`.
Tree = tuple[tuple[int, ...], tuple[tuple[int, ...], ...], Ports]


def _mix(x: int) -> int:
    """splitmix64's finaliser: a well-spread 64-bit image of x."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def _node_hash(label: int) -> int:
    return _mix(2 * label + 5)


def _edge_hash(la: int, pa: int, lb: int, pb: int) -> int:
    # Symmetric in the two ends: the edge is unordered.
    x, y = sorted(((la << 3) + pa + 1, (lb << 3) + pb + 1))
    return _mix(_mix(x + (1 << 40)) ^ (y + 7))


def _get(root: tuple[object, ...], depth: int, i: int) -> _Record:
    node: object = root
    for level in range(depth - 1, -1, -1):
        node = node[(i >> (_SHIFT * level)) & _MASK]  # type: ignore[index]
    return node  # type: ignore[return-value]


def _set(root: tuple[object, ...], depth: int, i: int, rec: _Record) -> tuple[object, ...]:
    """A new trie equal to ``root`` but for entry i (path copying: O(depth · 32))."""
    path: list[tuple[object, ...]] = []
    node: object = root
    for level in range(depth - 1, 0, -1):
        path.append(node)  # type: ignore[arg-type]
        nxt = node[(i >> (_SHIFT * level)) & _MASK]  # type: ignore[index]
        node = nxt if nxt is not None else _EMPTY
    leaf = list(node)  # type: ignore[call-overload]
    leaf[i & _MASK] = rec
    new = tuple(leaf)
    for level, parent in zip(range(1, depth), reversed(path)):
        lst = list(parent)
        lst[(i >> (_SHIFT * level)) & _MASK] = new
        new = tuple(lst)
    return new


def _build(recs: list[_Record], depth: int) -> tuple[object, ...]:
    level: list[object] = list(recs)
    for _ in range(depth):
        level = [tuple(level[k:k + _WIDTH]) + (None,) * (_WIDTH - len(level[k:k + _WIDTH]))
                 for k in range(0, max(len(level), 1), _WIDTH)]
    return level[0]  # type: ignore[return-value]


def _items(root: tuple[object, ...], depth: int, n: int) -> list[_Record]:
    level: list[object] = [root]
    for _ in range(depth):
        level = [x for node in level if node is not None for x in node]  # type: ignore[attr-defined]
    return level[:n]  # type: ignore[return-value]


_EMPTY: tuple[object, ...] = (None,) * _WIDTH


@dataclass(frozen=True, slots=True)
class _Relabel:
    """The type was made from ``parent`` by changing these modules' labels; ``old`` holds the
    parent's labels of them (internal indices)."""

    parent: int
    old: tuple[tuple[int, int], ...]


@dataclass(frozen=True, slots=True)
class _Join:
    """The type was made by a construct of a free module (``first``, stored at internal index
    ``x``) with a module ``y`` of ``second`` (internal indices unchanged), which were labelled
    ``old`` = (label of the free module, label of y) before."""

    first: int
    second: int
    x: int
    y: int
    old: tuple[int, int]


class SharedTypes:
    """The component types of one rule set as shared deltas (see the module docstring), with
    the same ids and transitions :class:`~ggc.model.types.ComponentTypes` gives them."""

    def __init__(self, model: ComponentTypes) -> None:
        self.model = model
        self.ruleset = model.ruleset
        self.edge_rules = model.edge_rules
        self.construct_rules = model.construct_rules
        self.final_rule = model.final_rule
        self.forward = model.forward
        self.ported = model.ported
        self.target_size = model.target_size
        self.label_names = model.label_names
        #: The explicit store of materialised types (exact equality, completeness, safety).
        self.scratch = ComponentTypes(model.ruleset, exact=model.exact, share=model)
        self._final_labels = model.final_labels
        self._constructs: dict[int, list[tuple[int, list[tuple[int, int, int, int, int]]]]] = {}
        for (a, b), rules in self.construct_rules.items():
            self._constructs.setdefault(a, []).append((b, rules))
        self._open_labels = frozenset(self._constructs)
        self._edge_keys = frozenset(self.edge_rules)
        cap = max(2 * self.target_size + 2, _WIDTH)
        self._depth = 1
        while _WIDTH ** self._depth < cap:
            self._depth += 1
        self._target_hash: int | None = None
        if self._final_labels:
            t = model.ruleset.target
            finals = t.final_labels
            assert finals is not None
            index = {n: i for i, n in enumerate(t.nodes)}
            codes = [model.tables.codes.get(x, -2) for x in finals]
            h = sum(_node_hash(c) for c in codes)
            for (u, v), ports in zip(t.edges, t.edge_ports if self.ported else [(None, None)] * len(t.edges)):
                pu = _port_code(ports[0]) if self.ported else NO_PORT
                pv = _port_code(ports[1]) if self.ported else NO_PORT
                h += _edge_hash(codes[index[u]], pu, codes[index[v]], pv)
            self._target_hash = h & _M64

        self.size: list[int] = []
        self.complete: list[bool] = []
        self._hash: list[int] = []
        self._root: list[tuple[object, ...]] = []
        #: Per type: the edges some edge rule reads, as sorted internal pairs (x < y).
        self._sites: list[tuple[tuple[int, int], ...]] = []
        #: Per type: the modules some construct reads (internal indices, sorted).
        self._opens: list[tuple[int, ...]] = []
        self._origin: list[_Relabel | _Join | None] = []
        self._by_hash: dict[int, list[int]] = {}
        self._scratch_id: dict[int, int] = {}
        #: Full canonical forms, computed only where two hashes meet.
        self._keys: dict[int, int] = {}
        self._unary: dict[int, tuple[list[Transition], list[Witness]]] = {}
        #: How many types were confirmed equal (or different) by the exact method, and how many
        #: modules were materialised as explicit trees (what the linear path avoids).
        self.confirmations = 0
        self.materialised = 0
        free = self._add_explicit(((0,), ((),), ((),)))
        assert free == FREE

    @property
    def type_bytes(self) -> int:
        """About the memory one type takes: the trie paths a rule copies (two modules, each
        ``depth`` nodes of 32 slots), its columns, sites and open modules."""
        return 2 * self._depth * (8 * _WIDTH + 64) + 600

    # -- records -------------------------------------------------------------------------

    def _rec(self, t: int, i: int) -> _Record:
        root = self._root[t]
        d = self._depth
        # Unrolled for the usual depths (up to 32^4 modules): this is the innermost lookup.
        if d == 1:
            return root[i]  # type: ignore[return-value]
        if d == 2:
            return root[i >> 5][i & 31]  # type: ignore[index,no-any-return]
        if d == 3:
            return root[i >> 10][(i >> 5) & 31][i & 31]  # type: ignore[index,no-any-return]
        return _get(root, d, i)

    def tree(self, t: int) -> Tree:
        """Type t as an explicit labelled tree (labels, adjacency, ports) in the numbering of
        :class:`~ggc.model.types.ComponentTypes`: O(|t|)."""
        n = self.size[t]
        self.materialised += n
        recs = _items(self._root[t], self._depth, n)
        labels = tuple(recs[n - 1 - k][0] for k in range(n))
        adj = tuple(tuple(n - 1 - w for w in recs[n - 1 - k][1]) for k in range(n))
        ports = tuple(recs[n - 1 - k][2] for k in range(n))
        return labels, adj, ports

    def explicit(self, t: int) -> int:
        """Type t's id in :attr:`scratch` (the explicit store), interning it on first use."""
        got = self._scratch_id.get(t)
        if got is None:
            got = self._scratch_id[t] = self.scratch.intern(*self.tree(t))
        return got

    def label(self, lab: int) -> str:
        return self.label_names[lab]

    # -- interning -----------------------------------------------------------------------

    def _site_keys(self, recs: dict[int, _Record], x: int) -> list[tuple[int, int]]:
        """The sites on module x's edges (``recs`` must hold x and its neighbours)."""
        lx = recs[x][0]
        return [(min(x, y), max(x, y)) for y in recs[x][1] if (lx, recs[y][0]) in self._edge_keys]

    def _key_of(self, t: int) -> int:
        got = self._keys.get(t)
        if got is None:
            got = self._keys[t] = self.scratch.key(*self.tree(t))
        return got

    def _find(self, h: int, tree: Tree) -> tuple[int | None, int | None]:
        """An existing type with hash h equal to ``tree`` by the exact method, its full
        canonical form (None: there is none), and the tree's canonical id if it was needed to
        decide."""
        cands = self._by_hash.get(h)
        if not cands:
            return None, None
        self.confirmations += 1
        key = self.scratch.key(*tree)
        for c in cands:
            if self._key_of(c) == key:
                return c, key
        return None, key

    def _register(self, h: int, root: tuple[object, ...], size: int, sites: tuple[tuple[int, int], ...],
                  opens: tuple[int, ...], origin: _Relabel | _Join | None) -> int:
        tid = len(self.size)
        self.size.append(size)
        self._hash.append(h)
        self._root.append(root)
        self._sites.append(sites)
        self._opens.append(opens)
        self._origin.append(origin)
        self.complete.append(False)
        self._by_hash.setdefault(h, []).append(tid)
        return tid

    def _add_explicit(self, tree: Tree) -> int:
        """The id of an explicitly given tree (created on first sight): O(|t|)."""
        labels, adj, ports = tree
        if not self.ported:
            ports = tuple((NO_PORT,) * len(a) for a in adj)
        n = len(labels)
        recs = [(labels[n - 1 - i], tuple(n - 1 - w for w in adj[n - 1 - i]), tuple(ports[n - 1 - i]))
                for i in range(n)]
        h = sum(_node_hash(r[0]) for r in recs)
        for x, r in enumerate(recs):
            for y, px in zip(r[1], r[2]):
                if x < y:
                    h += _edge_hash(r[0], px, recs[y][0], recs[y][2][recs[y][1].index(x)])
        h &= _M64
        found, key = self._find(h, (labels, adj, ports))
        if found is not None:
            return found
        sites = tuple(sorted({(min(x, y), max(x, y)) for x, r in enumerate(recs) for y in r[1]
                              if (r[0], recs[y][0]) in self._edge_keys}))
        opens = tuple(x for x, r in enumerate(recs) if r[0] in self._open_labels)
        tid = self._register(h, _build(recs, self._depth), n, sites, opens, None)
        if key is not None:
            self._keys[tid] = key
        self.complete[tid] = n == self.target_size and self.scratch.completes(labels, adj, ports)
        return tid

    def _derive(self, t: int, changes: dict[int, _Record], new_size: int, base_hash: int,
                origin: _Relabel | _Join) -> int:
        """A type made from t's trie by replacing (or appending) the records ``changes``; the
        hash is updated around the changed modules, and so are the sites and open modules."""
        depth = self._depth
        old: dict[int, _Record] = {}
        around: dict[int, _Record] = {}
        h = base_hash
        n = self.size[t]
        for x, rec in changes.items():
            around[x] = rec
            if x < n:
                old[x] = self._rec(t, x)
        for rec in list(changes.values()):
            for y in rec[1]:
                if y not in around:
                    around[y] = self._rec(t, y)
        for x in old:
            for y in old[x][1]:
                if y not in around:
                    around[y] = self._rec(t, y)
        # Hash: the changed modules' labels and every edge at a changed module, out and in.
        done: set[tuple[int, int]] = set()
        for x, r in old.items():
            h -= _node_hash(r[0])
            for y, px in zip(r[1], r[2]):
                e = (min(x, y), max(x, y))
                if e in done:
                    continue
                done.add(e)
                ry = old[y] if y in old else around[y]
                h -= _edge_hash(r[0], px, ry[0], ry[2][ry[1].index(x)])
        done.clear()
        for x, r in changes.items():
            h += _node_hash(r[0])
            for y, px in zip(r[1], r[2]):
                e = (min(x, y), max(x, y))
                if e in done:
                    continue
                done.add(e)
                ry = around[y]
                h += _edge_hash(r[0], px, ry[0], ry[2][ry[1].index(x)])
        h &= _M64
        root = self._root[t]
        for x, rec in changes.items():
            root = _set(root, depth, x, rec)
        touched = set(changes)
        sites = {s for s in self._sites[t] if s[0] not in touched and s[1] not in touched}
        for x in changes:
            sites.update(self._site_keys(around, x))
        opens = [x for x in self._opens[t] if x not in touched]
        opens.extend(x for x, r in changes.items() if r[0] in self._open_labels)
        cand = self._register(h, root, new_size, tuple(sorted(sites)), tuple(sorted(opens)), origin)
        # Registered first so that the exact check can materialise it; withdrawn if it exists.
        self._by_hash[h].pop()
        found, sid = self._find(h, self.tree(cand)) if self._by_hash[h] else (None, None)
        if found is not None:
            self._withdraw(cand)
            return found
        self._by_hash[h].append(cand)
        if sid is not None:
            self._keys[cand] = sid
        self.complete[cand] = self._is_complete(cand, origin)
        return cand

    def _withdraw(self, tid: int) -> None:
        assert tid == len(self.size) - 1
        for col in (self.size, self._hash, self._root, self._sites, self._opens, self._origin, self.complete):
            col.pop()

    def _is_complete(self, t: int, origin: _Relabel | _Join) -> bool:
        if self.size[t] != self.target_size:
            return False
        if self._final_labels:
            if self._hash[t] != self._target_hash:
                return False
        elif isinstance(origin, _Relabel):
            return self.complete[origin.parent]  # a communicate keeps the shape and the ports
        return self.scratch.completes(*self.tree(t))

    def relabel(self, t: int, labels: dict[int, int]) -> int:
        """Type t with these modules (internal indices) relabelled: t itself when nothing
        changes, its parent when it undoes the communicate that made t."""
        recs = {x: self._rec(t, x) for x in labels}
        if all(recs[x][0] == lab for x, lab in labels.items()):
            return t
        origin = self._origin[t]
        if isinstance(origin, _Relabel):
            before = dict(origin.old)
            if all(labels.get(x, self._rec(t, x)[0]) == before[x] for x in before) and \
                    all(x in before or lab == recs[x][0] for x, lab in labels.items()):
                return origin.parent
        changes = {x: (lab, recs[x][1], recs[x][2]) for x, lab in labels.items() if lab != recs[x][0]}
        old = tuple(sorted((x, recs[x][0]) for x in changes))
        return self._derive(t, changes, self.size[t], self._hash[t], _Relabel(t, old))

    # -- transitions ---------------------------------------------------------------------

    def _edge(self, t: int, x: int, y: int) -> tuple[int, int, int, int, int]:
        """For the edge between internal modules x and y: (label of x, label of y, port of x,
        port of y, index of y among x's neighbours)."""
        rx, ry = self._rec(t, x), self._rec(t, y)
        i = rx[1].index(y)
        return rx[0], ry[0], rx[2][i], ry[2][ry[1].index(x)], i

    def _edge_sites(self, t: int) -> list[tuple[int, int, int]]:
        """t's sites in the order :class:`~ggc.model.types.ComponentTypes` visits edges: by the
        smaller external end u, then by the position of the other end among u's neighbours;
        as (internal u, internal v, that position)."""
        n = self.size[t]
        out = []
        for a, b in self._sites[t]:
            x, y = (b, a)  # the larger internal index is the smaller external one
            out.append((n - 1 - x, self._rec(t, x)[1].index(y), x, y))
        out.sort()
        return [(x, y, i) for _u, i, x, y in out]

    def _rules_on(self, t: int, x: int, y: int) -> list[EdgeRule]:
        lx, ly, px, py, _i = self._edge(t, x, y)
        rules: list[EdgeRule] = self.edge_rules.get((lx, ly), [])
        if not self.ported or not rules:
            return rules
        return [e for e in rules if (e[4], e[5]) == (px, py)]

    def applied_on_edge(self, t: int, x: int, y: int, nx: int, ny: int, keep: bool) -> tuple[int, tuple[int, ...]]:
        """An edge rule on internal modules x - y of type t (x the smaller external end):
        the free modules it leaves and the sorted other products."""
        if keep:
            return 0, (self.relabel(t, {x: nx, y: ny}),)
        origin = self._origin[t]
        lab = {x: nx, y: ny}
        if isinstance(origin, _Join) and {x, y} == {origin.x, origin.y} and \
                (lab[origin.x], lab[origin.y]) == origin.old:
            # The exact undoing of the construct that made t: the two types it joined.
            parts = [origin.first, origin.second]
        else:
            labels, adj, ports = self.tree(t)
            new = list(labels)
            n = self.size[t]
            u, v = n - 1 - x, n - 1 - y
            new[u], new[v] = nx, ny
            parts = [self._add_explicit(sub) for sub in split_at_edge(new, adj, ports, u, v)]
        return parts.count(FREE), tuple(sorted(p for p in parts if p != FREE))

    def unary_of(self, t: int) -> list[Transition]:
        """The distinct transitions of a rule on an edge of type t, in the order (and with the
        witnesses) of :meth:`ComponentTypes.unary_of`."""
        got = self._unary.get(t)
        if got is not None:
            return got[0]
        out: list[Transition] = []
        wit: list[Witness] = []
        seen: set[Transition] = set()
        n = self.size[t]
        for x, y, _i in self._edge_sites(t):
            lx, ly = self._rec(t, x)[0], self._rec(t, y)[0]
            for rid, nu, nv, keep, _pu, _pv in self._rules_on(t, x, y):
                free, prod = self.applied_on_edge(t, x, y, nu, nv, keep)
                tr = (rid, free, prod)
                if tr not in seen:
                    seen.add(tr)
                    out.append(tr)
                    wit.append(Witness(rid, (t,), (n - 1 - x, n - 1 - y), (self.label(lx), self.label(ly)),
                                       (self.label(nu), self.label(nv)), (True, keep)))
        self._unary[t] = (out, wit)
        return out

    def _open_sorted(self, t: int) -> list[int]:
        return sorted(self._opens[t], reverse=True)  # ascending external index

    def partners(self, t: int) -> set[int]:
        """The labels a construct may join to one of t's open modules."""
        out: set[int] = set()
        for x in self._opens[t]:
            for b, _rules in self._constructs.get(self._rec(t, x)[0], ()):
                out.add(b)
        return out

    def open_labels(self, t: int) -> set[int]:
        """The labels of t's open modules."""
        return {self._rec(t, x)[0] for x in self._opens[t]}

    def joined(self, t: int, u: int, a: int, b: int, na: int, nb: int, pa: int, pb: int) -> int:
        """:meth:`ComponentTypes.joined` (external module indices a of t, b of u)."""
        if t == FREE:
            nu_ = self.size[u]
            y = nu_ - 1 - b
            ry = self._rec(u, y)
            x = nu_  # the free module, external 0, is appended
            free_label = self._rec(FREE, 0)[0]
            changes = {y: (nb, ry[1] + (x,), ry[2] + (pb if self.ported else NO_PORT,)),
                       x: (na, (y,), (pa if self.ported else NO_PORT,))}
            return self._derive(u, changes, nu_ + 1, self._hash[u], _Join(FREE, u, x, y, (free_label, ry[0])))
        lt, at, pt = self.tree(t)
        lu, au, pu = self.tree(u)
        nt = len(lt)
        labels = list(lt) + list(lu)
        labels[a], labels[nt + b] = na, nb
        adj = [list(x) for x in at] + [[w + nt for w in x] for x in au]
        ports = [list(x) for x in pt] + [list(x) for x in pu]
        adj[a].append(nt + b)
        adj[nt + b].append(a)
        ports[a].append(pa if self.ported else NO_PORT)
        ports[nt + b].append(pb if self.ported else NO_PORT)
        return self._add_explicit((tuple(labels), tuple(tuple(x) for x in adj), tuple(tuple(x) for x in ports)))

    def binary_of(self, t: int, u: int) -> list[Transition]:
        """:meth:`ComponentTypes.binary_of`: the constructs joining a module of t to one of u
        (t <= u), over their open modules only."""
        out: list[Transition] = []
        seen: set[Transition] = set()
        nt, nu_ = self.size[t], self.size[u]
        ou = [(nu_ - 1 - y, self._rec(u, y)[0]) for y in self._open_sorted(u)]
        for x in self._open_sorted(t):
            a, la = nt - 1 - x, self._rec(t, x)[0]
            for b, lb in ou:
                for rid, na, nb, pa, pb in self.construct_rules.get((la, lb), ()):
                    tr = (rid, 0, (self.joined(t, u, a, b, na, nb, pa, pb),))
                    if tr not in seen:
                        seen.add(tr)
                        out.append(tr)
        return out

    def applications(self, consumed: tuple[int, ...]) -> list[Application]:
        """:meth:`ComponentTypes.applications` over the sites and open modules only."""
        out: list[Application] = []
        if len(consumed) == 1:
            t = consumed[0]
            for x, y, _i in self._edge_sites(t):
                lx, ly, px, py, _j = self._edge(t, x, y)
                for rid, nu, nv, keep, _pu, _pv in self._rules_on(t, x, y):
                    app = Application(rid, (lx, ly), (nu, nv), (True, keep), (px, py))
                    if app.no_op:
                        continue
                    side = app.one_label
                    if side is not None:
                        m, o = (x, y) if side == 0 else (y, x)
                        rm = self._rec(t, m)
                        ctx = tuple((self._rec(t, w)[0], rm[2][j], self._edge(t, w, m)[2])
                                    for j, w in enumerate(rm[1]) if w != o)
                        app = Application(app.rule, app.before, app.after, app.connected, app.ports, ctx)
                    out.append(app)
            return out
        a, b = consumed
        lb = [self._rec(b, y)[0] for y in self._open_sorted(b)]
        for x in self._open_sorted(a):
            la = self._rec(a, x)[0]
            for lab in lb:
                for rid, na, nb, pa, pb in self.construct_rules.get((la, lab), ()):
                    out.append(Application(rid, (la, lab), (na, nb), (False, True), (pa, pb)))
        return out

    def growth_sites(self, t: int) -> int:
        """:meth:`ComponentTypes.growth_sites`: forward rules on t's sites, and forward
        constructs of its open modules with a free module."""
        sites: set[tuple[int, int, int]] = set()
        for x, y, _i in self._edge_sites(t):
            for rid, *_rest in self._rules_on(t, x, y):
                if rid in self.forward:
                    sites.add((rid, x, y))
            for rid, *_rest in self._rules_on(t, y, x):
                if rid in self.forward:
                    sites.add((rid, x, y))
        for x in self._opens[t]:
            for rid, *_rest in self.construct_rules.get((self._rec(t, x)[0], 0), ()):
                if rid in self.forward:
                    sites.add((rid, x, -1))
        return len(sites)

    def is_communicate(self, tr: Transition) -> bool:
        """Whether a unary transition keeps its type's shape (one product, nothing freed)."""
        return tr[1] == 0 and len(tr[2]) == 1


def _port_code(port: str | None) -> int:
    return PORTS.index(port) if port in PORTS else NO_PORT


