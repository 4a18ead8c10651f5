"""Component types and their cached transitions.

A *type* is a labelled tree up to isomorphism (docs/semantics.md §1), interned by its canonical
form; type 0 is the free module. Labels are the codes of :mod:`ggc.model.tables` (the free
label is 0). For each type the store caches its *unary* transitions (a communicate or destroy
rule on one of its edges) and, for each pair of types, the *binary* ones (a construct joining
a module of one to a module of the other). A rule is a relation on module pairs, so each rule
is indexed in both orientations (docs/semantics.md §2).

Two readings of "the target" (the ``exact`` flag):

* by default (the analyser, the exporters) a component is complete when its shape is the
  target tree, rules ignore docking ports, and a component is safe when its shape is a subtree
  of the target;
* ``exact`` (the verifier, docs/verify.md): a component is complete when it is the target with
  its final labels (when the target records them) and, when every rule names its ports, with
  its ports. Such a *ported* rule set gives every edge the ports of the rule that made it, an
  edge rule applies only to an edge with its ports, and a component is safe when it is
  physically possible (:mod:`ggc.model.geometry`: no port used twice, no overlap on the
  lattice) and a port-respecting subtree of the target.

A transition is ``(rule id, free modules produced, non-free types produced (sorted))``; a
parallel list keeps one witness per transition (the two modules' labels before and after) for
traces.
"""

from __future__ import annotations

from dataclasses import dataclass

from ggc.model.canon import SHAPE_LABEL, Canon, SubtreeOracle
from ggc.model.geometry import physical_problem, port_embedding, port_index
from ggc.model.tables import NO_PORT, RuleTables, rule_tables
from ggc.ports import PORTS
from ggc.rules.ir import RuleSet

__all__ = ["ComponentTypes", "Transition", "Witness", "Application", "FREE", "EdgeRule", "ConstructRule", "Ports", "rule_index",
           "is_ported", "split_at_edge"]

#: The type id of a free module.
FREE = 0

Transition = tuple[int, int, tuple[int, ...]]
#: An edge rule seen from one orientation: (rule id, new label of u, new label of v, keeps the
#: edge, port of u, port of v); the ports are ``NO_PORT`` unless the rule set is ported.
EdgeRule = tuple[int, int, int, bool, int, int]
#: A construct seen from one orientation: (rule id, new label of a, new label of b, port of a,
#: port of b); the ports are ``NO_PORT`` unless the rule set is ported.
ConstructRule = tuple[int, int, int, int, int]
#: Per module, the port of each of its edges (parallel to the adjacency lists).
Ports = tuple[tuple[int, ...], ...]


@dataclass(frozen=True, slots=True)
class Application:
    """One rule application on modules u and v, as label codes and port codes (``NO_PORT``
    when the rule set is not ported): what the undo check reads (``ggc.verify.undo``)."""

    rule: int
    before: tuple[int, int]
    after: tuple[int, int]
    #: Whether u and v are connected before and after.
    connected: tuple[bool, bool]
    #: The ports of the edge u - v (the one it had, or the one it gets).
    ports: tuple[int, int]
    #: For an edge rule that changes one label: the changed module's other edges, as (label of
    #: the neighbour, port of the changed module, port of the neighbour).
    context: tuple[tuple[int, int, int], ...] = ()

    @property
    def no_op(self) -> bool:
        """Whether the application changes nothing (not a transition)."""
        return self.before == self.after and self.connected[0] == self.connected[1]

    @property
    def one_label(self) -> int | None:
        """For a communicate that changes one label: which side (0: u, 1: v) changes."""
        if self.connected != (True, True):
            return None
        changed = [i for i in (0, 1) if self.before[i] != self.after[i]]
        return changed[0] if len(changed) == 1 else None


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


def rule_index(tables: RuleTables, ported: bool) -> tuple[dict[tuple[int, int], list[EdgeRule]],
                                                          dict[tuple[int, int], list[ConstructRule]]]:
    """Every rule in both orientations, once: the edge rules by the labels (u, v) of the edge
    they apply to, the constructs by the labels (a, b) of the modules they join. With
    ``ported`` the entries carry the rules' ports, else ``NO_PORT``."""
    ids = tables.rule_ids
    edge_rules: dict[tuple[int, int], list[EdgeRule]] = {}
    construct_rules: dict[tuple[int, int], list[ConstructRule]] = {}
    for key, sides in tables.by_pair(construct=False).items():
        edge = edge_rules[key] = []
        for s in sides:
            pu, pv = tables.side_ports(s) if ported else (NO_PORT, NO_PORT)
            e = (ids[s.rule], s.new_own, s.new_partner, s.keeps_edge, pu, pv)
            if e not in edge:
                edge.append(e)
    for key, sides in tables.by_pair(construct=True).items():
        cons = construct_rules[key] = []
        for s in sides:
            pa, pb = tables.side_ports(s) if ported else (NO_PORT, NO_PORT)
            c = (ids[s.rule], s.new_own, s.new_partner, pa, pb)
            if c not in cons:
                cons.append(c)
    return edge_rules, construct_rules


def is_ported(rs: RuleSet, tables: RuleTables) -> bool:
    """Whether rules apply on their ports: every rule names both its ports and every target
    edge has both its ports, each one of ``N E S W``."""
    t = rs.target
    return tables.ported and len(t.edge_ports) == len(t.edges) and all(
        a in PORTS and b in PORTS for a, b in t.edge_ports)


class ComponentTypes:
    """The interned component types of one rule set, with lazily computed transitions."""

    def __init__(self, rs: RuleSet, tables: RuleTables | None = None, *, exact: bool = False,
                 share: ComponentTypes | None = None) -> None:
        """``share``: another store of the same rule set, tables and ``exact`` whose rule
        index (and rule tables) this one shares instead of building its own."""
        self.ruleset = rs
        self.tables: RuleTables = share.tables if share is not None else tables if tables is not None else rule_tables(rs)
        self.exact = exact
        t = rs.target
        #: Whether rules apply on their ports and components are laid out by them.
        self.ported = exact and is_ported(rs, self.tables)
        #: Whether completeness compares the target's final labels.
        self.final_labels = exact and t.final_labels is not None
        self.label_names: list[str] = list(self.tables.labels)
        self.final_rule: int | None = rs.final_rule.id if rs.final_rule is not None else None
        self.forward: set[int] = {r.id for r in rs.rules if r.reverse_of is None}
        #: (label of u, label of v) -> the edge rules u - v may undergo, each once; (label of a,
        #: label of b) -> the constructs that may join a to b, each once.
        index = ((share.edge_rules, share.construct_rules) if share is not None
                 else rule_index(self.tables, self.ported))
        self.edge_rules: dict[tuple[int, int], list[EdgeRule]] = index[0]
        self.construct_rules: dict[tuple[int, int], list[ConstructRule]] = index[1]
        partners: dict[int, int] = {}
        for (a, b) in self.construct_rules:
            partners[a] = partners.get(a, 0) | (1 << b)
        self._partners = partners

        self.canon = Canon()
        node = {n: i for i, n in enumerate(t.nodes)}
        tadj: list[list[int]] = [[] for _ in t.nodes]
        tports: list[list[int]] = [[] for _ in t.nodes]
        for (u, v), pair in zip(t.edges, t.edge_ports if self.ported else [(None, None)] * len(t.edges)):
            tadj[node[u]].append(node[v])
            tadj[node[v]].append(node[u])
            tports[node[u]].append(PORTS.index(pair[0]) if pair[0] is not None else NO_PORT)
            tports[node[v]].append(PORTS.index(pair[1]) if pair[1] is not None else NO_PORT)
        self.target_size = len(t.nodes)
        self.target_shape = self.canon.shape(tadj)
        self._oracle = SubtreeOracle(self.canon, tadj)
        self._target_ports = port_index(tadj, tports) if self.ported else []
        if exact:
            finals = t.final_labels
            # A final label no rule mentions gets a code no module carries.
            flabels = ([self.tables.codes.get(x, -2) for x in finals] if finals is not None
                       else [SHAPE_LABEL] * len(t.nodes))
            self._target_key = self.canon.key(flabels, tadj, tports if self.ported else None)

        # Per type (index = type id).
        self.labels: list[tuple[int, ...]] = []
        self.adj: list[tuple[tuple[int, ...], ...]] = []
        #: Per type, per module: the port of each edge (parallel to ``adj``; ``NO_PORT`` unless
        #: the rule set is ported).
        self.ports: list[Ports] = []
        self.size: list[int] = []
        self.complete: list[bool] = []
        self.safe: list[bool] = []
        #: Per type: why it is not safe (None: it is).
        self.unsafe_reason: list[str | None] = []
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

    def intern(self, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...],
               ports: Ports | None = None) -> int:
        """The type id of a labelled tree (created on first sight); ``ports`` (parallel to
        ``adj``) matter only when the rule set is ported."""
        if ports is None or not self.ported:
            ports = tuple((NO_PORT,) * len(a) for a in adj)
        key = self.key(labels, adj, ports)
        tid = self._by_key.get(key)
        if tid is not None:
            return tid
        tid = len(self.labels)
        self._by_key[key] = tid
        self.labels.append(labels)
        self.adj.append(adj)
        self.ports.append(ports)
        self.size.append(len(labels))
        self.complete.append(self.completes(labels, adj, ports))
        why = self._unsafe(adj, ports)
        self.safe.append(why is None)
        self.unsafe_reason.append(why)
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

    def key(self, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...], ports: Ports) -> int:
        """The canonical id of a labelled tree (with its ports when the rule set is ported):
        equal exactly for the trees :meth:`intern` gives one type."""
        return self.canon.key(labels, adj, ports if self.ported else None)

    def completes(self, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...], ports: Ports) -> bool:
        """Whether a labelled tree is a complete target (see the module docstring)."""
        if self.exact:
            finals = labels if self.final_labels else [SHAPE_LABEL] * len(labels)
            return len(labels) == self.target_size and self.canon.key(
                finals, adj, ports if self.ported else None) == self._target_key
        return self.canon.shape(adj) == self.target_shape

    def _unsafe(self, adj: tuple[tuple[int, ...], ...], ports: Ports) -> str | None:
        if self.ported:
            why = physical_problem(adj, ports)
            if why is None and port_embedding(adj, ports, self._target_ports) is None:
                why = "is not a port-respecting subtree of the target"
            return why
        return None if self._oracle.embeds(adj) else "is not a subtree of the target"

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
        labels, adj, ports = self.labels[t], self.adj[t], self.ports[t]
        new = list(labels)
        new[u], new[v] = nu, nv
        if keep:
            return 0, (self.intern(tuple(new), adj, ports),)
        parts = [self.intern(*sub) for sub in split_at_edge(new, adj, ports, u, v)]
        return parts.count(FREE), tuple(sorted(p for p in parts if p != FREE))

    def joined(self, t: int, u: int, a: int, b: int, na: int, nb: int,
               pa: int = NO_PORT, pb: int = NO_PORT) -> int:
        """The type of a component of type t joined to one of type u by a new edge between
        module a of the first and module b of the second, which take labels na and nb (and
        use ports pa and pb for it)."""
        lt, lu = self.labels[t], self.labels[u]
        at, au = self.adj[t], self.adj[u]
        nt = len(lt)
        labels = list(lt) + list(lu)
        labels[a], labels[nt + b] = na, nb
        adj = [list(x) for x in at] + [[w + nt for w in x] for x in au]
        ports = [list(x) for x in self.ports[t]] + [list(x) for x in self.ports[u]]
        adj[a].append(nt + b)
        adj[nt + b].append(a)
        ports[a].append(pa)
        ports[nt + b].append(pb)
        return self.intern(tuple(labels), tuple(tuple(x) for x in adj), tuple(tuple(x) for x in ports))

    def edge_ports(self, t: int, u: int, i: int) -> tuple[int, int]:
        """The ports at both ends of the edge from module u to ``adj[t][u][i]``."""
        v = self.adj[t][u][i]
        return self.ports[t][u][i], self.ports[t][v][self.adj[t][v].index(u)]

    def rules_on_edge(self, t: int, u: int, i: int) -> list[EdgeRule]:
        """The edge rules that apply to the edge from module u to ``adj[t][u][i]`` (seen from
        u): those of its labels, and of its ports when the rule set is ported."""
        v = self.adj[t][u][i]
        rules = self.edge_rules.get((self.labels[t][u], self.labels[t][v]), [])
        if not self.ported or not rules:
            return rules
        ports = self.edge_ports(t, u, i)
        return [e for e in rules if (e[4], e[5]) == ports]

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
            for i, v in enumerate(adj[u]):
                if v < u:
                    continue
                for rid, nu, nv, keep, _pu, _pv in self.rules_on_edge(t, u, i):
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
                for rid, na, nb, pa, pb in self.construct_rules.get((lt[a], lu[b]), ()):
                    tr = (rid, 0, (self.joined(t, u, a, b, na, nb, pa, pb),))
                    if tr not in seen:
                        seen.add(tr)
                        out.append(tr)
                        wit.append(Witness(rid, (t, u), (a, b), (self.label(lt[a]), self.label(lu[b])),
                                           (self.label(na), self.label(nb)), (False, True)))
        self.binary[key] = out
        self.binary_witness[key] = wit
        return out

    def applications(self, consumed: tuple[int, ...]) -> list[Application]:
        """Every application of a rule to these consumed types (one type: a rule on one of its
        edges; two: a construct between them), no-ops left out."""
        out: list[Application] = []
        if len(consumed) == 1:
            t = consumed[0]
            labels, adj = self.labels[t], self.adj[t]
            for u in range(len(labels)):
                for i, v in enumerate(adj[u]):
                    if v < u:
                        continue
                    for rid, nu, nv, keep, _pu, _pv in self.rules_on_edge(t, u, i):
                        app = Application(rid, (labels[u], labels[v]), (nu, nv), (True, keep),
                                          self.edge_ports(t, u, i))
                        if app.no_op:
                            continue
                        side = app.one_label
                        if side is not None:
                            x, y = (u, v) if side == 0 else (v, u)
                            ctx = tuple((labels[w], *self.edge_ports(t, x, j))
                                        for j, w in enumerate(adj[x]) if w != y)
                            app = Application(app.rule, app.before, app.after, app.connected, app.ports, ctx)
                        out.append(app)
            return out
        a, b = consumed
        la, lb = self.labels[a], self.labels[b]
        for x in range(len(la)):
            for y in range(len(lb)):
                for rid, na, nb, pa, pb in self.construct_rules.get((la[x], lb[y]), ()):
                    out.append(Application(rid, (la[x], lb[y]), (na, nb), (False, True), (pa, pb)))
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
            for i, v in enumerate(adj[u]):
                for rid, _nu, _nv, _keep, _pu, _pv in self.rules_on_edge(t, u, i):
                    if rid in self.forward:
                        sites.add((rid, min(u, v), max(u, v)))
            for rid, _na, _nb, _pa, _pb in self.construct_rules.get((labels[u], 0), ()):
                if rid in self.forward:
                    sites.add((rid, u, -1))
        self._growth[t] = len(sites)
        return len(sites)


def split_at_edge(labels: list[int], adj: tuple[tuple[int, ...], ...], ports: Ports, u: int,
                  v: int) -> list[tuple[tuple[int, ...], tuple[tuple[int, ...], ...], Ports]]:
    """The two trees left when the edge u–v is removed, each renumbered from 0 breadth-first
    from its end of the edge, with their ports."""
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
        sub_ports = tuple(tuple(p for y, p in zip(adj[x], ports[x]) if y in pos) for x in order)
        out.append((tuple(labels[x] for x in order), sub_adj, sub_ports))
    return out
