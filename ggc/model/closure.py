"""The closure of component types: every type that some number of modules can form, with every
transition among them, computed with shared structure so that it scales to targets of 10^5
modules (docs/verify.md, "How the proof scales").

The closure is the least set of types that holds the free module and every product of a rule
applied to one of its types (a rule on an edge) or to two of them (a construct joining them).
Extra free modules never disable a rule (docs/semantics.md §2: a rule looks at its two modules
only), so with unlimited modules every type of the closure is reachable — it is exactly the set
of types that some N forms. The types are those of :class:`~ggc.model.types.ComponentTypes`
read ``exact`` (final labels, ports and the lattice), and so are the transitions; the tests
check the two against each other.

**Shared structure.** RSGP's labels give a closure of about 1.5 |V| types of up to |V| modules,
so explicit trees per type would be quadratic. Here a type is a *version*: its parent version
and the few primitive changes (a label, an edge, a module, the embedding of a module) that one
rule application made. One mutable configuration holds the version being worked on and moves
between versions by applying and undoing changes; the types are processed depth first over the
version tree, so it moves along each parent link twice in all. A version keeps

* an isomorphism-invariant hash (the sum of a term per module — its label and degree — and per
  edge — the labels and ports at its ends), updated with each change; two types are the same
  only after an *exact* confirmation by canonical forms (:mod:`ggc.model.canon`), so a hash
  collision never merges two different types;
* the exact inverse of the step that created it: a rule application that undoes that step gives
  back the parent, recognised without hashing (RSGP's reversals all are such);
* an embedding of its modules in the target that witnesses safety, extended by one module at a
  construct (the port fixes it, or the rule's provenance suggests it) and checked from scratch
  only where that fails;
* the rule sites of the configuration (edges whose labels some edge rule reads, modules whose
  label some construct reads), kept up to date with each change, so a type's transitions cost
  its sites, not its size.

Canonical forms are computed only where two hashes meet or a type has the target's size.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ggc.model.canon import SHAPE_LABEL, Canon, SubtreeOracle
from ggc.model.geometry import physical_problem, port_embedding, port_index
from ggc.model.tables import FREE_CODE, NO_PORT, RuleTables, rule_tables
from ggc.model.types import (
    FREE,
    Application,
    ConstructRule,
    EdgeRule,
    Ports,
    Transition,
    is_ported,
    rule_index,
)
from ggc.ports import PORTS
from ggc.rules.ir import RuleSet

__all__ = ["Closure", "closure", "tree_hash"]

# Primitive changes of the configuration: (opcode, ...). Each has an exact inverse.
_LABEL = 0    # (0, module, old label, new label)
_ADD = 1      # (1, module, label): a module without edges appears
_DEL = 2      # (2, module, label): a module without edges goes
_LINK = 3     # (3, a, b, port of a, port of b): an edge appears
_UNLINK = 4   # (4, a, b, port of a, port of b): an edge goes
_PLACE = 5    # (5, module, old image, new image): the embedding of a module in the target

Op = tuple[int, ...]
#: An explicit tree: labels, adjacency lists and the ports parallel to them.
Tree = tuple[tuple[int, ...], tuple[tuple[int, ...], ...], Ports]


def _inverse(op: Op) -> Op:
    code = op[0]
    if code == _LABEL or code == _PLACE:
        return (code, op[1], op[3], op[2])
    if code == _ADD:
        return (_DEL, op[1], op[2])
    if code == _DEL:
        return (_ADD, op[1], op[2])
    return ((_UNLINK if code == _LINK else _LINK),) + op[1:]


def _node_term(label: int, degree: int) -> int:
    return hash((label, degree))


def _edge_term(la: int, pa: int, lb: int, pb: int) -> int:
    x, y = la * 8 + pa + 1, lb * 8 + pb + 1
    return hash((x, y, 7)) if x <= y else hash((y, x, 7))


def tree_hash(tree: Tree) -> int:
    """The hash a configuration holding exactly ``tree`` has (invariant under isomorphism)."""
    labels, adj, ports = tree
    h = 0
    for u, lab in enumerate(labels):
        h += _node_term(lab, len(adj[u]))
        for i, v in enumerate(adj[u]):
            if u < v:
                h += _edge_term(lab, ports[u][i], labels[v], ports[v][adj[v].index(u)])
    return h


class _Config:
    """The one mutable configuration: module slots with labels, edges with ports, the embedding
    of each module in the target, the hash, and the rule sites."""

    __slots__ = ("lab", "nb", "image", "used", "alive", "h", "esites", "csites", "_edge_keys", "_cons")

    def __init__(self, target_size: int, edge_keys: set[tuple[int, int]], cons_labels: set[int]) -> None:
        self.lab: list[int] = []
        #: Per slot: neighbour slot -> this slot's port on that edge.
        self.nb: list[dict[int, int]] = []
        self.image: list[int] = []
        #: Per target module: the slot embedded there (-1: none).
        self.used = [-1] * target_size
        self.alive: set[int] = set()
        self.h = 0
        #: Edges (a < b) whose labels some edge rule reads; slots whose label a construct reads.
        self.esites: set[tuple[int, int]] = set()
        self.csites: set[int] = set()
        self._edge_keys = edge_keys
        self._cons = cons_labels

    def _site(self, a: int, b: int) -> None:
        key = (a, b) if a < b else (b, a)
        if (self.lab[a], self.lab[b]) in self._edge_keys:
            self.esites.add(key)
        else:
            self.esites.discard(key)

    def apply(self, ops: list[Op]) -> None:
        for op in ops:
            self._do(op)

    def undo(self, ops: list[Op]) -> None:
        for op in reversed(ops):
            self._do(_inverse(op))

    def _do(self, op: Op) -> None:
        code = op[0]
        lab, nb = self.lab, self.nb
        if code == _LABEL:
            m, old, new = op[1], op[2], op[3]
            nbm = nb[m]
            d = len(nbm)
            h = self.h - _node_term(old, d) + _node_term(new, d)
            for w, pm in nbm.items():
                lw, pw = lab[w], nb[w][m]
                h += _edge_term(new, pm, lw, pw) - _edge_term(old, pm, lw, pw)
            self.h = h
            lab[m] = new
            if new in self._cons:
                self.csites.add(m)
            else:
                self.csites.discard(m)
            for w in nbm:
                self._site(m, w)
        elif code == _LINK or code == _UNLINK:
            a, b, pa, pb = op[1], op[2], op[3], op[4]
            la, lb = lab[a], lab[b]
            da, db = len(nb[a]), len(nb[b])
            h = self.h - _node_term(la, da) - _node_term(lb, db)
            if code == _LINK:
                nb[a][b] = pa
                nb[b][a] = pb
                h += _node_term(la, da + 1) + _node_term(lb, db + 1) + _edge_term(la, pa, lb, pb)
                self.h = h
                self._site(a, b)
            else:
                del nb[a][b]
                del nb[b][a]
                h += _node_term(la, da - 1) + _node_term(lb, db - 1) - _edge_term(la, pa, lb, pb)
                self.h = h
                self.esites.discard((a, b) if a < b else (b, a))
        elif code == _ADD:
            m, label = op[1], op[2]
            while len(lab) <= m:
                lab.append(-1)
                nb.append({})
                self.image.append(-1)
            lab[m] = label
            nb[m] = {}
            self.alive.add(m)
            self.h += _node_term(label, 0)
            if label in self._cons:
                self.csites.add(m)
        elif code == _DEL:
            m, label = op[1], op[2]
            lab[m] = -1
            self.alive.discard(m)
            self.h -= _node_term(label, 0)
            self.csites.discard(m)
        else:  # _PLACE
            m, old, new = op[1], op[2], op[3]
            if old >= 0 and self.used[old] == m:
                self.used[old] = -1
            self.image[m] = new
            if new >= 0:
                self.used[new] = m

    @property
    def size(self) -> int:
        return len(self.alive)

    def tree(self, slots: list[int] | None = None) -> tuple[Tree, list[int]]:
        """The configuration (or the part on ``slots``) as an explicit tree numbered in slot
        order, and the slot of each node."""
        order = sorted(self.alive if slots is None else slots)
        pos = {m: i for i, m in enumerate(order)}
        adj = tuple(tuple(pos[w] for w in self.nb[m] if w in pos) for m in order)
        ports = tuple(tuple(p for w, p in self.nb[m].items() if w in pos) for m in order)
        return (tuple(self.lab[m] for m in order), adj, ports), order


@dataclass(slots=True)
class Closure:
    """Every component type some number of modules can form, and every transition among them.

    Type ids are dense, in order of discovery; type 0 is the free module. ``closed`` is False
    when the closure was cut short (``why_open`` says why): past ``max_types`` types, or at
    types larger than the target, which are not followed (they are unsafe, and there may be
    no end to them).
    """

    ruleset: RuleSet
    tables: RuleTables
    edge_rules: dict[tuple[int, int], list[EdgeRule]]
    construct_rules: dict[tuple[int, int], list[ConstructRule]]
    ported: bool
    final_labels: bool
    target_size: int
    size: list[int] = field(default_factory=list)
    complete: list[bool] = field(default_factory=list)
    #: Why each type is not safe (None: it is).
    unsafe_reason: list[str | None] = field(default_factory=list)
    #: Per type: its distinct transitions by a rule on one of its edges.
    unary: list[list[Transition]] = field(default_factory=list)
    #: Per pair of types (t <= u): the distinct transitions of constructs joining them.
    binary: dict[tuple[int, int], list[Transition]] = field(default_factory=dict)
    #: Per consumed types: each distinct application, with the index of its transition in
    #: ``unary[t]`` or ``binary[(t, u)]``.
    sites: dict[tuple[int, ...], list[tuple[Application, int]]] = field(default_factory=dict)
    #: Per type: how many forward rule applications it offers (its growth points).
    growth: list[int] = field(default_factory=list)
    closed: bool = True
    why_open: str | None = None
    #: Whether the target's own ports let it lie on the lattice (None: not ported).
    target_problem: str | None = None
    _versions: _Versions | None = field(default=None, repr=False)

    @property
    def types(self) -> int:
        return len(self.size)

    @property
    def safe(self) -> list[bool]:
        return [r is None for r in self.unsafe_reason]

    @property
    def label_names(self) -> tuple[str, ...]:
        return self.tables.labels

    def transitions(self) -> list[tuple[tuple[int, ...], Transition]]:
        """Every transition with the types it consumes."""
        out: list[tuple[tuple[int, ...], Transition]] = []
        for t, trs in enumerate(self.unary):
            out.extend(((t,), tr) for tr in trs)
        for key, trs in self.binary.items():
            out.extend((key, tr) for tr in trs)
        return out

    def tree(self, t: int) -> Tree:
        """Type t as an explicit labelled tree (linear in its size and its derivation)."""
        assert self._versions is not None
        return self._versions.tree(t)


class _Versions:
    """The version tree: per version its parent (-1: built from nothing), its changes, its
    depth and its first unused slot; and the configuration, which holds version ``current``."""

    def __init__(self, target_size: int, edge_keys: set[tuple[int, int]], cons_labels: set[int]) -> None:
        self._new_config: Callable[[], _Config] = lambda: _Config(target_size, edge_keys, cons_labels)
        self.config = self._new_config()
        self.parent: list[int] = []
        self.ops: list[list[Op]] = []
        self.depth: list[int] = []
        self.next_slot: list[int] = []
        self.current = -1

    def add(self, parent: int, ops: list[Op]) -> int:
        v = len(self.parent)
        self.parent.append(parent)
        self.ops.append(ops)
        self.depth.append(self.depth[parent] + 1 if parent >= 0 else 1)
        top = self.next_slot[parent] if parent >= 0 else 0
        for op in ops:
            if op[0] == _ADD and op[1] >= top:
                top = op[1] + 1
        self.next_slot.append(top)
        return v

    def goto(self, v: int) -> None:
        """Make the configuration hold version v."""
        cfg, parent, depth = self.config, self.parent, self.depth
        down: list[int] = []
        x = v
        cur = self.current

        def d(y: int) -> int:
            return depth[y] if y >= 0 else 0

        while d(x) > d(cur):
            down.append(x)
            x = parent[x]
        while d(cur) > d(x):
            cfg.undo(self.ops[cur])
            cur = parent[cur]
        while cur != x:
            cfg.undo(self.ops[cur])
            cur = parent[cur]
            down.append(x)
            x = parent[x]
        for y in reversed(down):
            cfg.apply(self.ops[y])
        self.current = v

    def tree(self, v: int) -> Tree:
        """Version v as an explicit tree, rebuilt from nothing along its ancestors (the
        configuration stays where it is)."""
        path = []
        x = v
        while x >= 0:
            path.append(x)
            x = self.parent[x]
        cfg = self._new_config()
        for y in reversed(path):
            cfg.apply(self.ops[y])
        return cfg.tree()[0]


def closure(rs: RuleSet, max_types: int | None = None, tables: RuleTables | None = None) -> Closure:
    """The closure of ``rs``'s component types (see the module docstring), at most
    ``max_types`` of them."""
    return _Builder(rs, tables if tables is not None else rule_tables(rs), max_types).run()


class _Builder:
    """Computes one closure. Everything here is about the version being processed, which the
    configuration holds, and the products its rule applications would give."""

    def __init__(self, rs: RuleSet, tables: RuleTables, max_types: int | None) -> None:
        self.rs = rs
        self.tables = tables
        ported = is_ported(rs, tables)
        edge_rules, construct_rules = rule_index(tables, ported)
        t = rs.target
        self.out = Closure(rs, tables, edge_rules, construct_rules, ported, t.final_labels is not None,
                           len(t.nodes))
        self.max_types = max_types
        n = len(t.nodes)
        index = {name: i for i, name in enumerate(t.nodes)}
        tadj: list[list[int]] = [[] for _ in range(n)]
        tports: list[list[int]] = [[] for _ in range(n)]
        pairs = t.edge_ports if ported else ((None, None),) * len(t.edges)
        for (u, v), (pu, pv) in zip(t.edges, pairs):
            tadj[index[u]].append(index[v])
            tadj[index[v]].append(index[u])
            tports[index[u]].append(PORTS.index(pu) if pu is not None else NO_PORT)
            tports[index[v]].append(PORTS.index(pv) if pv is not None else NO_PORT)
        self.tadj = tadj
        self.tport_index = port_index(tadj, tports) if ported else []
        self.canon = Canon()
        self.oracle = SubtreeOracle(self.canon, tadj)
        finals = t.final_labels
        flabels = ([tables.codes.get(x, -2) for x in finals] if finals is not None else [SHAPE_LABEL] * n)
        self.target_key = self.canon.key(flabels, tadj, tports if ported else None)
        if ported:
            self.out.target_problem = physical_problem(tadj, tports)
        # Construct entries with the target modules their provenance names (-1: none), as
        # hints for extending the embedding.
        hints: dict[tuple[int, int], tuple[int, int]] = {}
        for s in tables.all_sides():
            edge = rs.rules[s.rule].provenance.edge
            if edge is not None and edge[0] in index and edge[1] in index:
                hints[(s.rule, s.side)] = (index[edge[s.side]], index[edge[1 - s.side]])
        ids = {rid: i for i, rid in enumerate(tables.rule_ids)}
        self.cons_by_own: dict[int, dict[int, list[tuple[ConstructRule, tuple[int, int]]]]] = {}
        sides_of: dict[tuple[int, int, int], int] = {}
        for s in tables.all_sides():
            sides_of.setdefault((tables.rule_ids[s.rule], s.new_own, s.new_partner), s.side)
        for (la, lb), entries in construct_rules.items():
            for e in entries:
                side = sides_of.get((e[0], e[1], e[2]), 0)
                hint = hints.get((ids[e[0]], side), (-1, -1))
                self.cons_by_own.setdefault(la, {}).setdefault(lb, []).append((e, hint))
        edge_keys = set(edge_rules)
        self.versions = _Versions(n, edge_keys, set(self.cons_by_own))
        self.out._versions = self.versions
        self.forward = {r.id for r in rs.rules if r.reverse_of is None}
        self.by_hash: dict[int, list[int]] = {}
        self.keys: dict[int, int] = {}          # type -> canonical key, once computed
        self.embedded: list[bool] = []
        #: Per version: (slot a, slot b, label of a, label of b, keeps the edge, the other
        #: types produced): the application that gives back its parent.
        self.inverse: list[tuple[int, int, int, int, bool, tuple[int, ...]] | None] = []
        self.cons_labels: list[tuple[int, ...]] = []
        self.with_label: dict[int, list[int]] = {}
        self.small: dict[int, Tree] = {}
        self.stack: list[int] = []
        self.roots: list[int] = []

    # -- types -----------------------------------------------------------------------------

    def _key(self, tree: Tree) -> int:
        labels, adj, ports = tree
        return self.canon.key(labels, adj, ports if self.out.ported else None)

    def _type_key(self, t: int) -> int:
        k = self.keys.get(t)
        if k is None:
            k = self.keys[t] = self._key(self.versions.tree(t))
        return k

    def _find(self, h: int, size: int, tree: Callable[[], Tree]) -> int | None:
        """The known type with this hash and size that is exactly this tree (None: new)."""
        cands = [t for t in self.by_hash.get(h, ()) if self.out.size[t] == size]
        if not cands:
            return None
        key = self._key(tree())
        for t in cands:
            if self._type_key(t) == key:
                return t
        return None

    def _new(self, parent: int, ops: list[Op], h: int, size: int, embedded: bool, reason: str | None,
             tree: Callable[[], Tree],
             inverse: tuple[int, int, int, int, bool, tuple[int, ...]] | None) -> int:
        """A new type: version ``ops`` after ``parent``, with its safety already decided."""
        out = self.out
        v = self.versions.add(parent, ops)
        self.by_hash.setdefault(h, []).append(v)
        out.size.append(size)
        complete = False
        if reason is None and out.target_problem is not None and size > 1:
            labels, adj, ports = tree()
            reason = physical_problem(adj, ports)
        if reason is None and size == out.target_size:
            k = self._key(tree() if out.final_labels else _shape(tree()))
            complete = k == self.target_key
        out.complete.append(complete)
        out.unsafe_reason.append(reason)
        self.embedded.append(embedded and reason is None)
        self.inverse.append(inverse)
        out.unary.append([])
        out.growth.append(0)
        self.cons_labels.append(())
        if size <= 16:
            self.small[v] = tree()
        if self.max_types is not None and len(out.size) > self.max_types:
            out.closed = False
            out.why_open = f"more than {self.max_types:,} component types"
        elif size > out.target_size:
            out.closed = False
            out.why_open = out.why_open or "component types larger than the target are not followed"
        elif parent >= 0:
            self.stack.append(v)
        else:
            self.roots.append(v)
        return v

    def _check(self, tree: Tree) -> tuple[str | None, list[int] | None]:
        """Safety from scratch: why the tree is not safe, or an embedding in the target."""
        labels, adj, ports = tree
        if len(labels) > self.out.target_size:
            return "is larger than the target", None
        if self.out.ported:
            why = physical_problem(adj, ports)
            if why is not None:
                return why, None
            image = port_embedding(adj, ports, self.tport_index)
            return ("is not a port-respecting subtree of the target", None) if image is None else (None, image)
        image = self.oracle.embedding(adj)
        return ("is not a subtree of the target", None) if image is None else (None, image)

    def _placed(self, ops: list[Op], slots: list[int], image: list[int]) -> None:
        """Append the changes that embed ``slots`` as ``image`` says (clearing old images first)."""
        img = self.versions.config.image
        ops.extend((_PLACE, m, img[m], -1) for m in slots if img[m] >= 0)
        ops.extend((_PLACE, m, -1, y) for m, y in zip(slots, image))

    # -- products of the current version ---------------------------------------------------

    def _preview(self, ops: list[Op], embedded: bool, reason: str | None,
                 inverse: tuple[int, int, int, int, bool, tuple[int, ...]] | None) -> int:
        """The type the configuration becomes under ``ops`` (which the caller builds for the
        current version; on a new type they become its changes). ``embedded``: the images in
        ``ops`` embed it; else ``reason`` says why it is unsafe, or (None) it is checked here."""
        vs = self.versions
        cfg = vs.config
        cur = vs.current
        cfg.apply(ops)
        try:
            h, size = cfg.h, cfg.size

            def tree() -> Tree:
                return cfg.tree()[0]

            found = self._find(h, size, tree)
            if found is not None:
                return found
            if not embedded and reason is None:
                snapshot, slots = cfg.tree()
                reason, image = self._check(snapshot)
                if image is not None:
                    extra: list[Op] = []
                    self._placed(extra, slots, image)
                    cfg.apply(extra)
                    ops = ops + extra
                    embedded = True
            return self._new(cur, ops, h, size, embedded, reason, tree, inverse)
        finally:
            cfg.undo(ops)

    def _standalone(self, tree: Tree, image: list[int] | None) -> int:
        """The type of a component built from nothing (a part split off by a destroy)."""
        labels, adj, ports = tree
        if len(labels) == 1 and labels[0] == FREE_CODE:
            return FREE
        h = tree_hash(tree)
        found = self._find(h, len(labels), lambda: tree)
        if found is not None:
            return found
        embedded = image is not None
        reason = None
        if not embedded:
            reason, image = self._check(tree)
            embedded = image is not None
        ops: list[Op] = [(_ADD, i, lab) for i, lab in enumerate(labels)]
        for u in range(len(labels)):
            for i, v in enumerate(adj[u]):
                if u < v:
                    ops.append((_LINK, u, v, ports[u][i], ports[v][adj[v].index(u)]))
        if embedded and image is not None and len(labels) > 1:
            ops.extend((_PLACE, i, -1, y) for i, y in enumerate(image))
        return self._new(-1, ops, h, len(labels), embedded, reason, lambda: tree, None)

    def _edge_rule(self, v: int, a: int, b: int, rule: EdgeRule) -> tuple[Transition, Application]:
        """Edge rule ``rule`` (seen from a) applied to the edge a - b of the current version."""
        cfg = self.versions.config
        lab, nb = cfg.lab, cfg.nb
        rid, na, nbl, keep, _pa, _pb = rule
        la, lb = lab[a], lab[b]
        ports = (nb[a][b], nb[b][a])
        context: tuple[tuple[int, int, int], ...] = ()
        if keep and (la == na) != (lb == nbl):
            x, y = (a, b) if la != na else (b, a)
            context = tuple((lab[w], p, nb[w][x]) for w, p in nb[x].items() if w != y)
        app = Application(rid, (la, lb), (na, nbl), (True, keep), ports, context)
        inv = self.inverse[v]
        if inv is not None and inv[4] == keep and (inv[:4] == (a, b, na, nbl) or inv[:4] == (b, a, nbl, na)):
            prods = (self.versions.parent[v],) + inv[5]
            return (rid, prods.count(FREE), tuple(sorted(p for p in prods if p != FREE))), app
        ok = self.embedded[v]
        reason = None if ok else self.out.unsafe_reason[v]
        if keep:
            if na == la and nbl == lb:
                return (rid, 0, (v,)), app
            ops: list[Op] = []
            if na != la:
                ops.append((_LABEL, a, la, na))
            if nbl != lb:
                ops.append((_LABEL, b, lb, nbl))
            # Only labels change: the shape, its safety and its embedding stay.
            return (rid, 0, (self._preview(ops, ok, reason, None),)), app
        small, which = self._halves(a, b)
        s, big = (a, b) if which == 0 else (b, a)
        new_s, new_big = (na, nbl) if which == 0 else (nbl, na)
        # The small part, on its own; a part of an embedded tree is embedded.
        tree, slots = cfg.tree(small)
        labels = list(tree[0])
        labels[slots.index(s)] = new_s
        image = [cfg.image[m] for m in slots] if ok else None
        t_small = self._standalone((tuple(labels), tree[1], tree[2]), image)
        # The big part: the current version without the small part.
        ops = [(_UNLINK, a, b, nb[a][b], nb[b][a])]
        if new_big != lab[big]:
            ops.append((_LABEL, big, lab[big], new_big))
        members = set(small)
        for x in small:
            for w, p in nb[x].items():
                if x < w and w in members:
                    ops.append((_UNLINK, x, w, p, nb[w][x]))
        for x in small:
            if cfg.image[x] >= 0:
                ops.append((_PLACE, x, cfg.image[x], -1))
            ops.append((_DEL, x, lab[x]))
        t_big = self._preview(ops, ok, None, None)
        prods = (t_small, t_big)
        return (rid, prods.count(FREE), tuple(sorted(p for p in prods if p != FREE))), app

    def _halves(self, a: int, b: int) -> tuple[list[int], int]:
        """The slots of the smaller of the two parts the edge a - b separates, and which end it
        holds (0: a, 1: b). The two searches advance in turn, so the larger part is searched
        only as far as the smaller one reaches."""
        nb = self.versions.config.nb
        sides = ([a], [b])
        seen = ({a, b}, {a, b})
        heads = [0, 0]
        while True:
            for i in (0, 1):
                order, k = sides[i], heads[i]
                if k == len(order):
                    return order, i
                heads[i] = k + 1
                for w in nb[order[k]]:
                    if w not in seen[i]:
                        seen[i].add(w)
                        order.append(w)

    def _extend(self, x: int, pa: int, pb: int, hint: tuple[int, int]) -> int:
        """A free target module for a new neighbour of the module embedded at x, by ports pa
        (x's) and pb (the neighbour's); the hint (from the rule's provenance) first; -1: none."""
        used = self.versions.config.used
        if self.out.ported:
            for y, q in self.tport_index[x].get(pa, ()):
                if q == pb and used[y] < 0:
                    return y
            return -1
        hx, hy = hint
        if hx == x and hy >= 0 and used[hy] < 0 and hy in self.tadj[x]:
            return hy
        for y in self.tadj[x]:
            if used[y] < 0:
                return y
        return -1

    def _first_edge(self, pa: int, pb: int, hint: tuple[int, int]) -> tuple[int, int] | None:
        """A target edge for the first edge of a component (its ports pa and pb)."""
        hx, hy = hint
        if hx >= 0 and hy >= 0:
            if self.out.ported:
                if (hy, pb) in self.tport_index[hx].get(pa, ()):
                    return hx, hy
            elif hy in self.tadj[hx]:
                return hx, hy
        for x in range(len(self.tadj)):
            if self.out.ported:
                for y, q in self.tport_index[x].get(pa, ()):
                    if q == pb:
                        return x, y
            elif self.tadj[x]:
                return x, self.tadj[x][0]
        return None

    def _reused(self, a: int, port: int) -> bool:
        """Whether slot a already has an edge at ``port`` (ported rule sets only)."""
        return self.out.ported and port in self.versions.config.nb[a].values()

    def _join_free(self, v: int, a: int, entry: ConstructRule,
                   hint: tuple[int, int]) -> tuple[Transition, Application]:
        """Construct ``entry`` joining slot a of the current version to a free module."""
        vs = self.versions
        cfg = vs.config
        rid, na, nbl, pa, pb = entry
        la = cfg.lab[a]
        w = vs.next_slot[v]
        ops: list[Op] = [(_ADD, w, nbl)]
        if na != la:
            ops.append((_LABEL, a, la, na))
        ops.append((_LINK, a, w, pa, pb))
        app = Application(rid, (la, FREE_CODE), (na, nbl), (False, True), (pa, pb))
        ok = self.embedded[v]
        reason = None if ok else self.out.unsafe_reason[v]
        if self._reused(a, pa):
            ok, reason = False, _PORT_REUSED
        elif ok:
            x = cfg.image[a]
            if x < 0:  # a single module, not placed yet
                pair = self._first_edge(pa, pb, hint)
                if pair is None:
                    ok = False
                else:
                    ops += [(_PLACE, a, -1, pair[0]), (_PLACE, w, -1, pair[1])]
            else:
                y = self._extend(x, pa, pb, hint)
                if y < 0:
                    ok = False  # checked from scratch: it may embed elsewhere
                else:
                    ops.append((_PLACE, w, -1, y))
        t = self._preview(ops, ok, reason, (a, w, la, FREE_CODE, False, (FREE,)))
        return (rid, 0, (t,)), app

    def _join(self, v: int, a: int, u: int, tree: Tree, b: int,
              entry: ConstructRule) -> tuple[Transition, Application]:
        """Construct ``entry`` joining slot a of the current version to module b of a component
        of type u (``tree``, explicit)."""
        vs = self.versions
        cfg = vs.config
        rid, na, nbl, pa, pb = entry
        la = cfg.lab[a]
        labels, adj, ports = tree
        base = vs.next_slot[v]
        ops: list[Op] = [(_ADD, base + i, nbl if i == b else lab) for i, lab in enumerate(labels)]
        for x in range(len(labels)):
            for i, y in enumerate(adj[x]):
                if x < y:
                    ops.append((_LINK, base + x, base + y, ports[x][i], ports[y][adj[y].index(x)]))
        if na != la:
            ops.append((_LABEL, a, la, na))
        ops.append((_LINK, a, base + b, pa, pb))
        app = Application(rid, (la, labels[b]), (na, nbl), (False, True), (pa, pb))
        reason = self.out.unsafe_reason[v] or self.out.unsafe_reason[u]
        if self._reused(a, pa) or (self.out.ported and pb in ports[b]):
            reason = _PORT_REUSED
        t = self._preview(ops, False, reason, (a, base + b, la, labels[b], False, (u,)))
        return (rid, 0, (t,)), app

    def _record(self, key: tuple[int, ...], trs: list[Transition], seen: dict[Transition, int],
                sites: set[tuple[Application, int]], tr: Transition, app: Application) -> None:
        i = seen.get(tr)
        if i is None:
            i = seen[tr] = len(trs)
            trs.append(tr)
        if not app.no_op and (app, i) not in sites:
            sites.add((app, i))
            self.out.sites.setdefault(key, []).append((app, i))

    def _process(self, v: int) -> None:
        """Every transition of the current version v, alone and with the types before it."""
        out = self.out
        cfg = self.versions.config
        lab, nb = cfg.lab, cfg.nb
        forward = self.forward
        labels = tuple(sorted({lab[m] for m in cfg.csites}))
        self.cons_labels[v] = labels
        for x in labels:
            self.with_label.setdefault(x, []).append(v)
        growth: set[tuple[int, int, int]] = set()
        trs = out.unary[v]
        seen: dict[Transition, int] = {}
        sites: set[tuple[Application, int]] = set()
        for a, b in sorted(cfg.esites):
            ports = (nb[a][b], nb[b][a])
            for rule in out.edge_rules.get((lab[a], lab[b]), ()):
                if out.ported and (rule[4], rule[5]) != ports:
                    continue
                if rule[0] in forward:
                    growth.add((rule[0], a, b))
                tr, app = self._edge_rule(v, a, b, rule)
                self._record((v,), trs, seen, sites, tr, app)
        csites = sorted(cfg.csites)
        for a in csites:
            for entry, _hint in self.cons_by_own[lab[a]].get(FREE_CODE, ()):
                if entry[0] in forward:
                    growth.add((entry[0], a, -1))
        out.growth[v] = len(growth)
        pair_seen: dict[tuple[int, int], tuple[dict[Transition, int], set[tuple[Application, int]]]] = {}
        snapshot: Tree | None = None
        for a in csites:
            for lb, entries in self.cons_by_own[lab[a]].items():
                for u in self.with_label.get(lb, ()):
                    key = (u, v) if u <= v else (v, u)
                    if key not in pair_seen:
                        pair_seen[key] = ({}, set())
                    bseen, bsites = pair_seen[key]
                    btrs = out.binary.setdefault(key, [])
                    if u == FREE:
                        for entry, hint in entries:
                            tr, app = self._join_free(v, a, entry, hint)
                            self._record(key, btrs, bseen, bsites, tr, app)
                        continue
                    if u == v:
                        if snapshot is None:
                            snapshot = cfg.tree()[0]
                        tree = snapshot
                    else:
                        tree = self.small.get(u) or self.versions.tree(u)
                    for b in range(len(tree[0])):
                        if tree[0][b] != lb:
                            continue
                        for entry, _hint in entries:
                            tr, app = self._join(v, a, u, tree, b, entry)
                            self._record(key, btrs, bseen, bsites, tr, app)

    def run(self) -> Closure:
        out = self.out
        free_tree: Tree = ((FREE_CODE,), ((),), ((),))
        free = self._new(-1, [(_ADD, 0, FREE_CODE)], tree_hash(free_tree), 1, True, None,
                         lambda: free_tree, None)
        assert free == FREE
        while self.stack or self.roots:
            if self.max_types is not None and out.types > self.max_types:
                break
            v = self.stack.pop() if self.stack else self.roots.pop()
            self.versions.goto(v)
            self._process(v)
        return out


_PORT_REUSED = "uses one port of a module for two edges"


def _shape(tree: Tree) -> Tree:
    labels, adj, ports = tree
    return ((SHAPE_LABEL,) * len(labels), adj, ports)
