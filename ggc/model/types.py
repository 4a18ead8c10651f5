"""Component types and their cached transitions.

A *type* is a labelled tree up to isomorphism (docs/semantics.md §1), interned by its canonical
form; type 0 is the free module. Labels are the codes of :mod:`ggc.model.tables` (the free
label is 0). For each type the store caches its *unary* transitions (a communicate or destroy
rule on one of its edges) and, for each pair of types, the *binary* ones (a construct joining
a module of one to a module of the other). A rule is a relation on module pairs, so each rule
is indexed in both orientations (docs/semantics.md §2).

A transition is ``(rule id, free modules produced, non-free types produced (sorted))``; a
parallel list keeps one witness per transition (the two modules' labels before and after) for
traces.
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.model.canon import Canon, SubtreeOracle
from ggc.model.tables import RuleTables, rule_tables
from ggc.rules.ir import RuleSet

__all__ = ["ComponentTypes", "Transition", "Witness", "FREE"]

#: The type id of a free module.
FREE = 0

Transition = tuple[int, int, tuple[int, ...]]
#: An edge rule seen from one orientation: (rule id, new label of u, new label of v, keeps the edge).
EdgeRule = tuple[int, int, int, bool]
#: A construct seen from one orientation: (rule id, new label of a, new label of b).
ConstructRule = tuple[int, int, int]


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


class ComponentTypes:
    """The interned component types of one rule set, with lazily computed transitions."""

    def __init__(self, rs: RuleSet, tables: RuleTables | None = None) -> None:
        self.ruleset = rs
        self.tables = tables if tables is not None else rule_tables(rs)
        self.label_names: list[str] = list(self.tables.labels)
        self.final_rule: int | None = rs.final_rule.id if rs.final_rule is not None else None
        self.forward: set[int] = {r.id for r in rs.rules if r.reverse_of is None}
        ids = self.tables.rule_ids
        #: (label of u, label of v) -> the edge rules u - v may undergo, each once.
        self.edge_rules: dict[tuple[int, int], list[EdgeRule]] = {}
        #: (label of a, label of b) -> the constructs that may join a to b, each once.
        self.construct_rules: dict[tuple[int, int], list[ConstructRule]] = {}
        for key, sides in self.tables.by_pair(construct=False).items():
            edge = self.edge_rules[key] = []
            for s in sides:
                e = (ids[s.rule], s.new_own, s.new_partner, s.keeps_edge)
                if e not in edge:
                    edge.append(e)
        for key, sides in self.tables.by_pair(construct=True).items():
            cons = self.construct_rules[key] = []
            for s in sides:
                c = (ids[s.rule], s.new_own, s.new_partner)
                if c not in cons:
                    cons.append(c)
        partners: dict[int, int] = {}
        for (a, b) in self.construct_rules:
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
        """The distinct transitions of a rule on an edge of a component of type t."""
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
                for rid, nu, nv, keep in self.edge_rules.get((labels[u], labels[v]), ()):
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
                for rid, na, nb in self.construct_rules.get((lt[a], lu[b]), ()):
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
                for rid, _nu, _nv, _keep in self.edge_rules.get((labels[u], labels[v]), ()):
                    if rid in self.forward:
                        sites.add((rid, min(u, v), max(u, v)))
            for rid, _na, _nb in self.construct_rules.get((labels[u], 0), ()):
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
