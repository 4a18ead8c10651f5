"""Rules and structures of the reference controller: the rule set as docking tables, the
structures of one world, and the rules that build, change and split them.

A structure is its origin plus the target's grid embedding: it never moves, so a member's cell
is fixed by the target node it was attached as (the construction rule's provenance edge). A
construction rule fires when a free module in its docking cell says hello to the module it
docks with (:meth:`Assembly.attach`); the communication and destroy rules enabled on a
structure's edges fire as Poisson processes (one exponential clock per structure): the module
on the rule's side 0 proposes the rule to its partner over their docked port, and the partner
applies it if both labels still fit (:meth:`Assembly.on_propose`). A destroy splits the
structure (the larger part keeps the seed identity, docs/semantics.md §5) and a single module
freed by it slides out of its port.
"""

from __future__ import annotations

import heapq
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ggc.diagnostics import Diagnostic, GgcError
from ggc.layout.grid import direction_between as port_between
from ggc.model.tables import RuleTables, rule_tables
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.kinematic.embedding import Embedding
from ggc.sim.kinematic.hal import LEAVE as DRIVE_LEAVE
from ggc.sim.kinematic.hal import Hal
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import DOCKED, F64, LEAVE, B, Modules
from ggc.sim.model import SimModel, is_target_shape

if TYPE_CHECKING:
    from ggc.sim.kinematic.docking import Claims, Occupancy

__all__ = ["DockingTables", "compile_docking_tables", "Structure", "Assembly", "PROPOSE"]

#: The message kind of a rule proposal over a docked port (docking.py numbers the others).
PROPOSE = 7


@dataclass(frozen=True, slots=True)
class DockingTables:
    """A rule set as the kinematic reference controller applies it: the shared tables
    (:func:`ggc.model.tables.rule_tables`: labels, codes, rules) with the ports its
    constructions dock at, which come from the grid embedding. Rules are indices into
    ``ruleset.rules``, labels are codes, directions index ``ggc.layout.grid.STEP``."""

    shared: RuleTables
    #: The free label's code.
    free: int
    #: Per label: its construction rules with a free module, as (rule, side of the labelled
    #: module in the rule, world direction of its port, weight).
    join: tuple[tuple[tuple[int, int, int, float], ...], ...]
    #: Construction rules between two free modules: (rule, direction from side 0 to side 1, weight).
    seed_rules: tuple[tuple[int, int, float], ...]
    #: Per label: its construction rules with a module of another structure, as (rule, side,
    #: world direction of its port, the partner's label, weight).
    fuse: tuple[tuple[tuple[int, int, int, int, float], ...], ...]
    #: In-structure rules by the labels (a, b) of a docked pair: (rule, swapped), where swapped
    #: means the rule's side 0 is b.
    inner: Mapping[tuple[int, int], tuple[tuple[int, bool], ...]]
    #: Per label: whether it has a construction rule with a free module (a growth point's label).
    has_join: B
    #: Target node indices of a construction rule's two sides ((-1, -1): not a construction).
    rule_node: tuple[tuple[int, int], ...]

    @property
    def lhs(self) -> tuple[tuple[int, int], ...]:
        return self.shared.lhs

    @property
    def rhs(self) -> tuple[tuple[int, int], ...]:
        return self.shared.rhs

    @property
    def kinds(self) -> tuple[RuleKind, ...]:
        return self.shared.kinds

    @property
    def reversal(self) -> tuple[bool, ...]:
        return self.shared.reversal

    @property
    def weight(self) -> tuple[float, ...]:
        return tuple(float(w) for w in self.shared.weights)


def compile_docking_tables(rs: RuleSet, embedding: Embedding) -> DockingTables:
    """Compile ``rs`` for the kinematic world, whose construction ports come from ``embedding``
    (deterministic: the shared tables' rule and row order).

    Raises :class:`GgcError` ``no-provenance`` for a construction rule that does not say which
    target edge it builds.
    """
    shared = rule_tables(rs)
    node_index = {v: i for i, v in enumerate(rs.target.nodes)}
    free = shared.code(rs.free_label)
    n_labels = shared.n_labels
    join: list[list[tuple[int, int, int, float]]] = [[] for _ in range(n_labels)]
    fuse: list[list[tuple[int, int, int, int, float]]] = [[] for _ in range(n_labels)]
    seed_rules: list[tuple[int, int, float]] = []
    rule_node: list[tuple[int, int]] = []
    for i, r in enumerate(rs.rules):
        if r.kind is not RuleKind.CONSTRUCT:
            rule_node.append((-1, -1))
            continue
        edge = r.provenance.edge
        if edge is None or edge[0] not in node_index or edge[1] not in node_index:
            raise GgcError(Diagnostic(
                f"rule r{r.id} does not say which target edge it builds; the kinematic "
                "engine needs it to place modules", "no-provenance",
                hint="simulate the .gg source, or a rules.json written by ggc compile"))
        rule_node.append((node_index[edge[0]], node_index[edge[1]]))
        d_uv = port_between(embedding.cell_of(edge[0]), embedding.cell_of(edge[1]))
        a, b = shared.lhs[i]
        w = float(r.weight)
        if a == free and b == free:
            seed_rules.append((i, d_uv, w))
        elif b == free:
            join[a].append((i, 0, d_uv, w))
        elif a == free:
            join[b].append((i, 1, (d_uv + 2) % 4, w))
        else:
            fuse[a].append((i, 0, d_uv, b, w))
            fuse[b].append((i, 1, (d_uv + 2) % 4, a, w))
    inner = {key: tuple((s.rule, s.side == 1) for s in rows)
             for key, rows in shared.by_pair(construct=False).items()}
    return DockingTables(
        shared=shared, free=free, join=tuple(tuple(j) for j in join), seed_rules=tuple(seed_rules),
        fuse=tuple(tuple(f) for f in fuse), inner=inner,
        has_join=np.array([bool(j) for j in join], dtype=bool), rule_node=tuple(rule_node))


@dataclass(slots=True)
class Structure:
    """A connected group of docked modules, stationary at ``origin`` (the world position of the
    embedding's cell (0, 0)). ``enabled``, ``weights``, ``rate``, ``growth`` and ``offers`` are
    derived from the members' labels and ports and are stale while ``dirty``; ``version``
    changes with every change."""

    sid: int
    origin: tuple[float, float]
    members: list[int]
    edges: set[tuple[int, int]]
    seed: bool
    decomposing: bool = False
    complete: bool = False
    dirty: bool = True
    version: int = 0
    #: Enabled in-structure rules: (rule index, module a, module b) with a on lhs[0].
    enabled: list[tuple[int, int, int]] = field(default_factory=list)
    weights: list[float] = field(default_factory=list)
    rate: float = 0.0
    #: Members whose label has a construction rule with a free module (its growth points).
    growth: list[int] = field(default_factory=list)
    #: The docking offers it could make: (growth point, rule, side, port, weight), ports free,
    #: not reserved and of the growth point's own target node.
    offers: list[tuple[int, int, int, int, float]] = field(default_factory=list)
    #: Per growth point, the port of each member leading towards it (for relaying), as of
    #: ``version``.
    routes: dict[int, dict[int, int]] = field(default_factory=dict)
    routes_version: int = -1


class Assembly:
    """The structures of one world (``structures``, by id) and the rule applications that change
    them; counts ``applied`` (per rule) and ``dockings``, and notes the first structure that
    completes the target (``completed``, ``complete_sid``). ``accepting`` marks the modules a
    wanderer may ask for a docking (every member of a structure with offers, or only its
    offering growth points without ``relay``)."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator,
                 tables: DockingTables, model: SimModel, node_cell: F64, hal: Hal,
                 claims: Claims, occupancy: Occupancy) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.tables = tables
        self.model = model
        self.node_cell = node_cell
        self.hal = hal
        self.claims = claims
        self.occupancy = occupancy
        self.structures: dict[int, Structure] = {}
        self.next_sid = 0
        self.applied = np.zeros(len(tables.rule_node), dtype=np.int64)
        self.dockings = 0
        self.completed = False
        self.complete_sid = -1
        self.accepting: B = np.zeros(modules.n, dtype=bool)
        #: Structures changed this step (refreshed, and their docking attempts checked, at the
        #: end of the step), and those removed.
        self.changed: set[int] = set()
        self.removed: set[int] = set()
        self._clock: list[tuple[float, int, int]] = []
        self._weights = tables.weight

    # -- bookkeeping ------------------------------------------------------------------------
    def touch(self, s: Structure) -> None:
        """Something about ``s`` changed."""
        s.dirty = True
        s.version += 1
        self.changed.add(s.sid)

    def _new_structure(self, origin: tuple[float, float], members: list[int], edges: set[tuple[int, int]],
                       seed: bool, decomposing: bool = False) -> Structure:
        s = Structure(self.next_sid, origin, members, edges, seed, decomposing=decomposing)
        self.next_sid += 1
        self.structures[s.sid] = s
        self.claims.add(("s", s.sid), np.array(origin))
        for k in members:
            self.m.sid[k] = s.sid
        self.touch(s)
        return s

    def _remove_structure(self, s: Structure) -> None:
        del self.structures[s.sid]
        self.claims.remove(("s", s.sid))
        self.changed.discard(s.sid)
        self.removed.add(s.sid)

    def port_towards(self, a: int, b: int) -> int:
        """The port of module a latched to (or touching) module b."""
        return port_between((0, 0), (int(round(self.hal.x[b] - self.hal.x[a])),
                                     int(round(self.hal.y[b] - self.hal.y[a]))))

    # -- construction ---------------------------------------------------------------------
    def attach(self, i: int, j: int, r: int, d: int) -> None:
        """Free module i, in its docking cell at port d of module j, fires construction rule r:
        j and i form a new seed if j is free (j as side 0), else i joins j's structure. j
        latches its port."""
        m, t, hal = self.m, self.tables, self.hal
        rhs = t.rhs[r]
        if m.sid[j] < 0:
            nu, nv = t.rule_node[r]
            origin = (float(hal.x[j] - self.node_cell[nu, 0]), float(hal.y[j] - self.node_cell[nu, 1]))
            m.node[j] = nu
            m.beh[j] = DOCKED
            m.label[j] = rhs[0]
            m.label[i] = rhs[1]
            m.node[i] = nv
            s = self._new_structure(origin, [j], set(), seed=True)
            self.occupancy.add(j, float(hal.x[j]), float(hal.y[j]))
            side_j = 0
        else:
            s = self.structures[int(m.sid[j])]
            lhs = t.lhs[r]
            side_j = 0 if lhs[0] == m.label[j] and lhs[1] == t.free else 1
            m.label[j] = rhs[side_j]
            m.label[i] = rhs[1 - side_j]
            m.node[i] = t.rule_node[r][1 - side_j]
        m.sid[i] = s.sid
        m.beh[i] = DOCKED
        m.port_used[j, d] = True
        m.port_used[i, (d + 2) % 4] = True
        s.members.append(i)
        s.edges.add((min(i, j), max(i, j)))
        self.occupancy.add(i, float(m.a_cell[i, 0]), float(m.a_cell[i, 1]))
        hal.latch(j, d)
        hal.applied(j, r, side_j, d)
        hal.applied(i, r, 1 - side_j, (d + 2) % 4)
        self.touch(s)
        self.applied[r] += 1
        self.dockings += 1
        if len(s.members) == self.model.target_size:
            self._check_complete(s)

    def _check_complete(self, s: Structure) -> None:
        idx = {mm: k for k, mm in enumerate(s.members)}
        edges = [(idx[a], idx[b]) for a, b in s.edges]
        if is_target_shape(self.model, list(range(len(s.members))), edges):
            s.complete = True
            if not self.completed:
                self.completed = True
                self.complete_sid = s.sid

    # -- rules inside structures --------------------------------------------------------------
    def refresh(self, s: Structure, now: float) -> None:
        """Recompute what the members' labels and ports enable in ``s`` — its growth points and
        docking offers, its in-structure rules with their rates (reversals only, at
        ``decompose_rate`` each, while it decomposes; none once complete) — and restart its
        clock from ``now``."""
        m, t = self.m, self.tables
        s.growth = [mm for mm in s.members if t.has_join[m.label[mm]]]
        s.offers = [(g, r, side, d, w) for g in s.growth for r, side, d, w in t.join[int(m.label[g])]
                    if not m.port_used[g, d] and m.port_reserved[g, d] < 0 and m.node[g] == t.rule_node[r][side]]
        accepting = bool(s.offers) and not (s.decomposing or s.complete)
        self.accepting[s.members] = accepting if self.p.relay else False
        if accepting and not self.p.relay:
            self.accepting[[o[0] for o in s.offers]] = True
        s.enabled = []
        weights: list[float] = []
        if not s.complete:
            for a, b in sorted(s.edges):
                for r, swapped in t.inner.get((int(m.label[a]), int(m.label[b])), ()):
                    if s.decomposing and not t.reversal[r]:
                        continue
                    s.enabled.append((r, b, a) if swapped else (r, a, b))
                    weights.append(self._weights[r])
        if s.decomposing:
            s.weights = [self.p.decompose_rate] * len(s.enabled)
        else:
            s.weights = [w * (self.p.detach_rate if t.kinds[r] is RuleKind.DESTROY else self.p.rule_rate)
                         for w, (r, _, _) in zip(weights, s.enabled)]
        s.rate = float(sum(s.weights))
        s.dirty = False
        if s.rate > 0:
            heapq.heappush(self._clock, (now + float(self.rng.exponential(1.0 / s.rate)), s.sid, s.version))

    def fresh(self, s: Structure, now: float) -> None:
        """Refresh ``s`` now if it changed since it was last refreshed."""
        if s.dirty:
            self.refresh(s, now)

    def flush(self, now: float) -> list[int]:
        """Refresh the structures changed this step (in id order); returns their ids and those
        removed, for the docking attempts to be checked."""
        done = sorted(self.changed | self.removed)
        for sid in sorted(self.changed):
            s = self.structures.get(sid)
            if s is not None:
                self.fresh(s, now)
        self.changed.clear()
        self.removed.clear()
        return done

    def fire_due(self, now: float) -> None:
        """Every structure whose clock has run out by ``now`` picks one of its enabled rules by
        weight and its side-0 module proposes it over the docked port (the clock restarts)."""
        clock = self._clock
        while clock and clock[0][0] <= now:
            t_fire, sid, version = heapq.heappop(clock)
            s = self.structures.get(sid)
            if s is None or s.version != version or s.dirty or not s.enabled:
                continue
            ws = np.cumsum(s.weights)
            pick = int(np.searchsorted(ws, self.rng.random() * ws[-1], side="right"))
            r, u, v = s.enabled[min(pick, len(s.enabled) - 1)]
            self.hal.send(u, self.port_towards(u, v), self.hal.pack("<BxHii", PROPOSE, r, u, v))
            heapq.heappush(clock, (t_fire + float(self.rng.exponential(1.0 / s.rate)), sid, version))

    def on_propose(self, v: int, u: int, r: int) -> None:
        """Module v receives module u's proposal of rule r (u on its side 0): it applies it if
        the two are still docked in one structure and both labels still fit."""
        m, t = self.m, self.tables
        sid = int(m.sid[v])
        s = self.structures.get(sid)
        if s is None or m.sid[u] != sid or (min(u, v), max(u, v)) not in s.edges or s.complete:
            return
        if (int(m.label[u]), int(m.label[v])) != t.lhs[r] or (s.decomposing and not t.reversal[r]):
            return
        self.apply_inner(s, r, u, v)

    def apply_inner(self, s: Structure, r: int, u: int, v: int) -> None:
        """Fire in-structure rule r on the docked pair (u, v) of ``s``, u on its side 0; a
        destroy splits ``s``."""
        rhs = self.tables.rhs[r]
        self.m.label[u] = rhs[0]
        self.m.label[v] = rhs[1]
        self.applied[r] += 1
        du = self.port_towards(u, v)
        self.hal.applied(u, r, 0, du)
        self.hal.applied(v, r, 1, (du + 2) % 4)
        self.touch(s)
        if self.tables.kinds[r] is RuleKind.DESTROY:
            self._split(s, u, v, du)

    def _split(self, s: Structure, u: int, v: int, du: int) -> None:
        """The destroy rule on edge u-v has fired: u unlatches; the larger part stays ``s`` (the
        part with ``s``'s first member on a tie), a part of one module is freed, a part of two
        or more becomes a new structure (no seed)."""
        m = self.m
        s.edges.discard((min(u, v), max(u, v)))
        m.port_used[u, du] = False
        m.port_used[v, (du + 2) % 4] = False
        self.hal.unlatch(u, du)
        part_u = self._component(s.members, s.edges, u)
        in_u = set(part_u)
        part_v = [mm for mm in s.members if mm not in in_u]
        big, small = (part_u, part_v) if len(part_u) >= len(part_v) else (part_v, part_u)
        if len(part_u) == len(part_v) and s.members[0] in part_v:
            big, small = part_v, part_u
        small_set = set(small)
        small_edges = {e for e in s.edges if e[0] in small_set}
        s.members = big
        s.edges = {e for e in s.edges if e[0] not in small_set}
        self.touch(s)
        if len(big) == 1:
            self._free_module(big[0], away_from=small[0])
            self._remove_structure(s)
        if len(small) == 1:
            self._free_module(small[0], away_from=big[0])
        elif small:
            self._new_structure(s.origin, small, small_edges, seed=False, decomposing=s.decomposing)

    @staticmethod
    def _component(members: list[int], edges: set[tuple[int, int]], start: int) -> list[int]:
        adj: dict[int, list[int]] = {mm: [] for mm in members}
        for a, b in edges:
            if a in adj and b in adj:
                adj[a].append(b)
                adj[b].append(a)
        seen = [start]
        mark = {start}
        for mm in seen:
            for w in adj[mm]:
                if w not in mark:
                    mark.add(w)
                    seen.append(w)
        return seen

    def _free_module(self, k: int, away_from: int) -> None:
        """Module k leaves its structure (its free label already set by the rule): it slides
        out of the port that faced ``away_from``."""
        m = self.m
        d = self.port_towards(away_from, k)
        self.occupancy.remove(k, float(self.hal.x[k]), float(self.hal.y[k]))
        m.sid[k] = -1
        m.node[k] = -1
        m.port_used[k] = False
        m.port_reserved[k] = -1
        self.accepting[k] = False
        m.beh[k] = LEAVE
        self.hal.drive(k, DRIVE_LEAVE, arg=d)

    def killed(self, k: int) -> None:
        """Module k is gone (its latches are released): its structure loses it; what remains
        connected stays (the part with the first member keeps the seed), the neighbours keep
        their labels."""
        m = self.m
        sid = int(m.sid[k])
        self.accepting[k] = False
        if sid < 0:
            return
        s = self.structures[sid]
        self.occupancy.remove(k, float(self.hal.x[k]), float(self.hal.y[k]))
        for a, b in list(s.edges):
            if k in (a, b):
                other = b if a == k else a
                m.port_used[other, self.port_towards(other, k)] = False
                s.edges.discard((a, b))
        s.members.remove(k)
        m.sid[k] = -1
        m.node[k] = -1
        m.port_used[k] = False
        m.port_reserved[k] = -1
        self.touch(s)
        parts: list[list[int]] = []
        rest = list(s.members)
        while rest:
            part = self._component(rest, s.edges, rest[0])
            parts.append(part)
            rest = [mm for mm in rest if mm not in set(part)]
        edges = s.edges
        for idx, part in enumerate(parts):
            inside = set(part)
            own = {e for e in edges if e[0] in inside}
            if idx == 0:
                s.members, s.edges = part, own
            else:
                self._new_structure(s.origin, part, own, seed=False, decomposing=s.decomposing)
        if not parts:
            self._remove_structure(s)

    # -- relaying ---------------------------------------------------------------------------
    def route(self, s: Structure, g: int, k: int) -> int:
        """The port by which member k relays a message towards member g (-1: k == g)."""
        if s.routes_version != s.version:
            s.routes = {}
            s.routes_version = s.version
        toward = s.routes.get(g)
        if toward is None:
            link = self.hal.link
            toward = {g: -1}
            frontier = [g]
            for a in frontier:
                for d in range(4):
                    b = int(link[a, d])
                    if b >= 0 and b not in toward and self.m.sid[b] == s.sid:
                        toward[b] = (d + 2) % 4
                        frontier.append(b)
            s.routes[g] = toward
        return toward.get(k, -2)

    # -- observations -------------------------------------------------------------------------
    def histogram(self) -> dict[int, int]:
        """Structure size -> how many (free modules count as size 1)."""
        h: dict[int, int] = {}
        in_struct = 0
        for s in self.structures.values():
            h[len(s.members)] = h.get(len(s.members), 0) + 1
            in_struct += len(s.members)
        if self.m.n - in_struct:
            h[1] = h.get(1, 0) + self.m.n - in_struct
        return h

    def live_seeds(self) -> int:
        """Seeds of two modules or more."""
        return sum(1 for s in self.structures.values() if s.seed and len(s.members) >= 2)

    def largest(self) -> int:
        """Members of the largest structure (1 without structures)."""
        return max((len(s.members) for s in self.structures.values()), default=1)

