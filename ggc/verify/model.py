"""Component types and their cached transitions: the compiled model the explorer runs.

Labels are interned to ints (the free label is 0). A *type* is a labelled tree up to
isomorphism; type 0 is the free module. For each type the store caches its *unary*
transitions (a communicate or destroy rule on one of its edges) and, for each pair of types,
the *binary* ones (a construct joining a module of one to a module of the other). A rule is a
relation on module pairs, so each rule is indexed in both orientations (SEMANTICS.md §2).

A transition is ``(rule id, free modules produced, non-free types produced (sorted))``; a
parallel list keeps one witness per transition (the two modules' labels before and after) for
traces.
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.model.canon import Canon, SubtreeOracle
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["Model", "Transition", "Witness", "FREE"]

#: The type id of a free module.
FREE = 0

Transition = tuple[int, int, tuple[int, ...]]


@dataclass(frozen=True, slots=True)
class Witness:
    """One application of a rule: the consumed types, the two modules' positions in them, and
    the labels before and after."""

    rule: int
    consumed: tuple[int, ...]
    positions: tuple[int, int]
    before: tuple[str, str]
    after: tuple[str, str]
    connected: tuple[bool, bool]


class Model:
    """The interned component types of one rule set, with lazily computed transitions."""

    def __init__(self, rs: RuleSet) -> None:
        self.ruleset = rs
        self.label_names: list[str] = list(rs.labels)
        self._label_id = {name: i for i, name in enumerate(self.label_names)}
        self.final_rule: int | None = rs.final_rule.id if rs.final_rule is not None else None
        self.forward: set[int] = {r.id for r in rs.rules if r.reverse_of is None}
        lid = self._label_id
        # (label of u, label of v) -> [(rule, new label of u, new label of v, keeps the edge)]
        edge: dict[tuple[int, int], list[tuple[int, int, int, bool]]] = {}
        cons: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
        for r in rs.rules:
            a, b = lid[r.lhs[0]], lid[r.lhs[1]]
            x, y = lid[r.rhs[0]], lid[r.rhs[1]]
            for key, val in (((a, b), (x, y)), ((b, a), (y, x))):
                if r.kind is RuleKind.CONSTRUCT:
                    entry = (r.id, val[0], val[1])
                    lst = cons.setdefault(key, [])
                    if entry not in lst:
                        lst.append(entry)
                else:
                    e2 = (r.id, val[0], val[1], r.kind is RuleKind.COMMUNICATE)
                    l2 = edge.setdefault(key, [])
                    if e2 not in l2:
                        l2.append(e2)
        self._edge_rules = edge
        self._cons_rules = cons
        partners: dict[int, int] = {}
        for (a, b) in cons:
            partners[a] = partners.get(a, 0) | (1 << b)
        self._partners = partners

        self.canon = Canon()
        t = rs.target
        index = {n: i for i, n in enumerate(t.nodes)}
        tadj: list[list[int]] = [[] for _ in t.nodes]
        for u, v in t.edges:
            tadj[index[u]].append(index[v])
            tadj[index[v]].append(index[u])
        self.target_size = len(t.nodes)
        self.target_shape = self.canon.shape(tadj)
        self._oracle = SubtreeOracle(self.canon, tadj)

        # Per type (index = type id).
        self.labels: list[tuple[int, ...]] = []
        self.adj: list[tuple[tuple[int, ...], ...]] = []
        self.size: list[int] = []
        self.complete: list[bool] = []
        self.safe: list[bool] = []
        self.has_mask: list[int] = []
        self.needs_mask: list[int] = []
        self.unary: list[list[Transition] | None] = []
        self.unary_witness: list[list[Witness]] = []
        self.binary: dict[tuple[int, int], list[Transition]] = {}
        self.binary_witness: dict[tuple[int, int], list[Witness]] = {}
        self._by_key: dict[int, int] = {}
        self._growth: dict[int, int] = {}
        free = self.intern((0,), ((),))
        assert free == FREE

    # -- types ---------------------------------------------------------------------------

    def intern(self, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...]) -> int:
        """The type id of a labelled tree (created on first sight)."""
        key = self.canon.key(labels, adj)
        tid = self._by_key.get(key)
        if tid is not None:
            return tid
        tid = len(self.labels)
        self._by_key[key] = tid
        self.labels.append(labels)
        self.adj.append(adj)
        self.size.append(len(labels))
        shape = self.canon.shape(adj)
        self.complete.append(shape == self.target_shape)
        self.safe.append(self._oracle.embeds(adj))
        has = 0
        needs = 0
        for lab in set(labels):
            has |= 1 << lab
            needs |= self._partners.get(lab, 0)
        self.has_mask.append(has)
        self.needs_mask.append(needs)
        self.unary.append(None)
        self.unary_witness.append([])
        return tid

    def label(self, lab: int) -> str:
        return self.label_names[lab]

    def interacts(self, t: int, u: int) -> bool:
        """Whether some construct rule may join a module of type t to one of type u."""
        return bool(self.needs_mask[t] & self.has_mask[u])

    # -- transitions ---------------------------------------------------------------------

    def applied_on_edge(self, t: int, u: int, v: int, nu: int, nv: int,
                        keep: bool) -> tuple[int, tuple[int, ...]]:
        """An edge rule applied to modules u - v of a component of type t: they take labels nu
        and nv, and the edge stays (communicate, ``keep``) or goes (destroy). Returns the free
        modules it leaves and the sorted types of the other resulting components."""
        labels, adj = self.labels[t], self.adj[t]
        new = list(labels)
        new[u], new[v] = nu, nv
        if keep:
            return 0, (self.intern(tuple(new), adj),)
        parts = [self.intern(*sub) for sub in _split(new, adj, u, v)]
        return parts.count(FREE), tuple(sorted(p for p in parts if p != FREE))

    def joined(self, t: int, u: int, a: int, b: int, na: int, nb: int) -> int:
        """The type of a component of type t joined to one of type u by a new edge between
        module a of the first and module b of the second, which take labels na and nb."""
        lt, lu = self.labels[t], self.labels[u]
        at, au = self.adj[t], self.adj[u]
        nt = len(lt)
        labels = list(lt) + list(lu)
        labels[a], labels[nt + b] = na, nb
        adj = [list(x) for x in at] + [[w + nt for w in x] for x in au]
        adj[a].append(nt + b)
        adj[nt + b].append(a)
        return self.intern(tuple(labels), tuple(tuple(x) for x in adj))

    def unary_of(self, t: int) -> list[Transition]:
        got = self.unary[t]
        if got is not None:
            return got
        out: list[Transition] = []
        wit: list[Witness] = []
        seen: set[Transition] = set()
        labels, adj = self.labels[t], self.adj[t]
        for u in range(len(labels)):
            for v in adj[u]:
                if v < u:
                    continue
                for rid, nu, nv, keep in self._edge_rules.get((labels[u], labels[v]), ()):
                    free, prod = self.applied_on_edge(t, u, v, nu, nv, keep)
                    tr = (rid, free, prod)
                    if tr not in seen:
                        seen.add(tr)
                        out.append(tr)
                        wit.append(Witness(rid, (t,), (u, v), (self.label(labels[u]), self.label(labels[v])),
                                           (self.label(nu), self.label(nv)), (True, keep)))
        self.unary[t] = out
        self.unary_witness[t] = wit
        return out

    def binary_of(self, t: int, u: int) -> list[Transition]:
        """Constructs joining a module of type t to one of type u (t <= u; t == u means two
        different components of the same type)."""
        key = (t, u)
        got = self.binary.get(key)
        if got is not None:
            return got
        out: list[Transition] = []
        wit: list[Witness] = []
        seen: set[Transition] = set()
        lt, lu = self.labels[t], self.labels[u]
        nt = len(lt)
        for a in range(nt):
            for b in range(len(lu)):
                for rid, na, nb in self._cons_rules.get((lt[a], lu[b]), ()):
                    tr = (rid, 0, (self.joined(t, u, a, b, na, nb),))
                    if tr not in seen:
                        seen.add(tr)
                        out.append(tr)
                        wit.append(Witness(rid, (t, u), (a, b), (self.label(lt[a]), self.label(lu[b])),
                                           (self.label(na), self.label(nb)), (False, True)))
        self.binary[key] = out
        self.binary_witness[key] = wit
        return out

    def growth_sites(self, t: int) -> int:
        """How many forward rule applications a component of type t offers: forward rules on its
        edges, and forward constructs of one of its modules with a free module."""
        got = self._growth.get(t)
        if got is not None:
            return got
        labels, adj = self.labels[t], self.adj[t]
        sites: set[tuple[int, int, int]] = set()
        for u in range(len(labels)):
            for v in adj[u]:
                for rid, _nu, _nv, _keep in self._edge_rules.get((labels[u], labels[v]), ()):
                    if rid in self.forward:
                        sites.add((rid, min(u, v), max(u, v)))
            for rid, _na, _nb in self._cons_rules.get((labels[u], 0), ()):
                if rid in self.forward:
                    sites.add((rid, u, -1))
        self._growth[t] = len(sites)
        return len(sites)


def _split(labels: list[int], adj: tuple[tuple[int, ...], ...], u: int,
           v: int) -> list[tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]]:
    """The two trees left when the edge u–v is removed, each renumbered from 0."""
    out = []
    for root, other in ((u, v), (v, u)):
        order = [root]
        seen = {root, other}
        for x in order:
            for y in adj[x]:
                if y not in seen:
                    seen.add(y)
                    order.append(y)
        pos = {x: i for i, x in enumerate(order)}
        sub_adj = tuple(tuple(pos[y] for y in adj[x] if y in pos) for x in order)
        out.append((tuple(labels[x] for x in order), sub_adj))
    return out


def _undo_edge(model: Model, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...], u: int, v: int,
               nu: int, nv: int, keep: bool) -> int | None:
    lu, lv = labels[u], labels[v]
    if not keep:  # a destroy is undone only by a construct on the same two modules
        for rid, a, b in model._cons_rules.get((nu, nv), ()):
            if (a, b) == (lu, lv):
                return rid
        return None
    if nu != lu and nv != lv:  # both labels must come back: the same pair
        for rid, a, b, k in model._edge_rules.get((nu, nv), ()):
            if k and (a, b) == (lu, lv):
                return rid
        return None
    # One label changed: any edge at that module may change it back.
    x, old, new = (u, lu, nu) if nu != lu else (v, lv, nv)
    for w in adj[x]:
        lw = (nv if w == v else nu if w == u else labels[w])
        for rid, a, b, k in model._edge_rules.get((new, lw), ()):
            if k and (a, b) == (old, lw):
                return rid
    return None


def undo_sites(model: Model, consumed: tuple[int, ...]) -> list[tuple[int, int | None]]:
    """Every rule application on these consumed types (one type: its edges; two: a construct
    between them) with the rule of the one application on the same modules that restores the
    configuration exactly (None: nothing does). No-op applications are left out."""
    out: list[tuple[int, int | None]] = []
    if len(consumed) == 1:
        t = consumed[0]
        labels, adj = model.labels[t], model.adj[t]
        for u in range(len(labels)):
            for v in adj[u]:
                if v < u:
                    continue
                for rid, nu, nv, keep in model._edge_rules.get((labels[u], labels[v]), ()):
                    if keep and (nu, nv) == (labels[u], labels[v]):
                        continue
                    out.append((rid, _undo_edge(model, labels, adj, u, v, nu, nv, keep)))
        return out
    a, b = consumed
    la, lb = model.labels[a], model.labels[b]
    for x in range(len(la)):
        for y in range(len(lb)):
            for rid, na, nb in model._cons_rules.get((la[x], lb[y]), ()):
                undo = None
                for q, p, r, k in model._edge_rules.get((na, nb), ()):
                    if not k and (p, r) == (la[x], lb[y]):
                        undo = q
                        break
                out.append((rid, undo))
    return out
