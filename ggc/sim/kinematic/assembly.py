"""Rules and structures: the rule set compiled into per-label tables, the structures of one
world, and the rules that build, change and split them.

A structure is its origin plus the target's grid embedding: it never moves, so a member's cell
is fixed by the target node it was attached as (the construction rule's provenance edge). A
construction rule fires when a free module reaches its docking cell (:meth:`Assembly.attach`);
communication and destroy rules enabled on a structure's edges fire as Poisson processes
(:meth:`Assembly.fire_rules`); a destroy splits the structure (the larger part keeps the seed
identity, ASA, docs/semantics.md §5) and a single module freed by it slides out of its port.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import NO_PROVENANCE, UNSUPPORTED_RULE
from ggc.layout.grid import direction_between as port_between
from ggc.model.tables import rule_tables
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.kinematic.embedding import Embedding
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import DOCKED, F64, B, Modules
from ggc.sim.model import SimModel, is_target_shape

__all__ = ["DockingTables", "docking_tables", "Structure", "Assembly"]


@dataclass(frozen=True, slots=True)
class DockingTables:
    """A rule set as the kinematic world applies it; rules are indices into ``ruleset.rules``,
    labels are codes (indices into ``ruleset.labels``), directions index ``embedding.STEP``."""

    #: The free label's code.
    free: int
    #: Per structure label: its construction rules with a free module, as (rule, side of the
    #: structure module in the rule, world direction of the structure module's port, weight).
    join: tuple[tuple[tuple[int, int, int, float], ...], ...]
    #: Construction rules between two free modules: (rule, direction from side 0 to side 1, weight).
    seed_rules: tuple[tuple[int, int, float], ...]
    #: In-structure rules by the labels (a, b) of a docked pair: (rule, swapped), where swapped
    #: means the rule's side 0 is b.
    inner: Mapping[tuple[int, int], tuple[tuple[int, bool], ...]]
    #: Per label: whether it has a construction rule with a free module (a growth point's label).
    has_join: B
    rule_lhs: tuple[tuple[int, int], ...]
    rule_rhs: tuple[tuple[int, int], ...]
    rule_kind: tuple[RuleKind, ...]
    rule_reversal: tuple[bool, ...]
    rule_weight: tuple[float, ...]
    #: Target node indices of a construction rule's two sides ((-1, -1): not a construction).
    rule_node: tuple[tuple[int, int], ...]


def docking_tables(rs: RuleSet, embedding: Embedding) -> DockingTables:
    """Compile ``rs`` for the kinematic world, whose construction ports come from ``embedding``
    (deterministic: rule order). Label codes, sides and per-rule columns are the shared
    model's (:func:`ggc.model.tables.rule_tables`); what is added here is where a free module
    docks.

    Raises :class:`GgcError` ``no-provenance`` for a construction rule that does not say which
    target edge it builds, and ``unsupported-rule`` for one that joins two structures (the firmware world,
    engine ``kinematic``, carries joins out).
    """
    shared = rule_tables(rs)
    node_index = {v: i for i, v in enumerate(rs.target.nodes)}
    free = shared.codes[rs.free_label]
    join: list[list[tuple[int, int, int, float]]] = [[] for _ in rs.labels]
    seed_rules: list[tuple[int, int, float]] = []
    inner: dict[tuple[int, int], list[tuple[int, bool]]] = {}
    for i, r in enumerate(rs.rules):
        a, b = shared.lhs[i]
        if r.kind is RuleKind.CONSTRUCT and a != free and b != free:
            # Before any other refusal: a join is what this engine cannot do whatever its ports.
            raise GgcError(Diagnostic(
                f"rule r{r.id} joins two structures ({r.lhs[0]} and {r.lhs[1]}); engine "
                "kinematic-reference keeps structures stationary and only docks free modules, "
                "engine kinematic (the firmware world) carries joins out", UNSUPPORTED_RULE,
                hint="use --engine kinematic"))
    for i, r in enumerate(rs.rules):
        a, b = shared.lhs[i]
        if r.kind is RuleKind.CONSTRUCT:
            edge = r.provenance.edge
            if edge is None or edge[0] not in node_index or edge[1] not in node_index:
                raise GgcError(Diagnostic(
                    f"rule r{r.id} does not say which target edge it builds; the kinematic "
                    "engine needs it to place modules", NO_PROVENANCE,
                    hint="simulate the .gg source, or a rules.json written by ggc compile"))
            d_uv = port_between(embedding.cell_of(edge[0]), embedding.cell_of(edge[1]))
            if a == free and b == free:
                seed_rules.append((i, d_uv, float(r.weight)))
            elif b == free:
                join[a].append((i, 0, d_uv, float(r.weight)))
            else:
                join[b].append((i, 1, (d_uv + 2) % 4, float(r.weight)))
        else:
            inner.setdefault((a, b), []).append((i, False))
            if a != b:
                inner.setdefault((b, a), []).append((i, True))
            else:
                inner[(a, b)].append((i, True))
    return DockingTables(
        free=free,
        join=tuple(tuple(j) for j in join),
        seed_rules=tuple(seed_rules),
        inner={k: tuple(v) for k, v in inner.items()},
        has_join=np.array([bool(j) for j in join], dtype=bool),
        rule_lhs=shared.lhs,
        rule_rhs=shared.rhs,
        rule_kind=shared.kinds,
        rule_reversal=shared.reversal,
        rule_weight=tuple(float(w) for w in shared.weights),
        rule_node=tuple((node_index[r.provenance.edge[0]], node_index[r.provenance.edge[1]])
                        if r.provenance.edge is not None and r.kind is RuleKind.CONSTRUCT else (-1, -1)
                        for r in rs.rules))


@dataclass(slots=True)
class Structure:
    """A connected group of docked modules, stationary at ``origin`` (the world position of the
    embedding's cell (0, 0)). ``enabled``, ``weights``, ``rate`` and ``growth`` are derived from
    the members' labels and are stale while ``dirty``."""

    sid: int
    origin: tuple[float, float]
    members: list[int]
    edges: set[tuple[int, int]]
    seed: bool
    decomposing: bool = False
    complete: bool = False
    dirty: bool = True
    #: Enabled in-structure rules: (rule index, module a, module b) with a on lhs[0].
    enabled: list[tuple[int, int, int]] = field(default_factory=list)
    weights: list[float] = field(default_factory=list)
    rate: float = 0.0
    #: Members whose label has a construction rule with a free module (its growth points).
    growth: list[int] = field(default_factory=list)


class Assembly:
    """The structures of one world (``structures``, by id) and the rule applications that change
    them; counts ``applied`` (per rule) and ``dockings``, and notes the first structure that
    completes the target (``completed``, ``complete_sid``)."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator,
                 tables: DockingTables, model: SimModel, node_cell: F64) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.tables = tables
        self.model = model
        self.node_cell = node_cell
        self.structures: dict[int, Structure] = {}
        self.next_sid = 0
        self.applied = np.zeros(len(tables.rule_kind), dtype=np.int64)
        self.dockings = 0
        self.completed = False
        self.complete_sid = -1

    # -- construction ---------------------------------------------------------------------
    def attach(self, i: int, j: int, r: int, d: int) -> None:
        """Free module i, in its docking cell at port d of module j, fires construction rule r:
        j and i form a new seed if j is free (j as side 0), else i joins j's structure."""
        m, t = self.m, self.tables
        rhs = t.rule_rhs[r]
        if m.sid[j] < 0:
            nu, nv = t.rule_node[r]
            origin = (float(m.pos[j, 0] - self.node_cell[nu, 0]), float(m.pos[j, 1] - self.node_cell[nu, 1]))
            s = Structure(self.next_sid, origin, [j], set(), seed=True)
            self.next_sid += 1
            self.structures[s.sid] = s
            m.sid[j] = s.sid
            m.node[j] = nu
            m.beh[j] = DOCKED
            m.label[j] = rhs[0]
            m.label[i] = rhs[1]
            m.node[i] = nv
        else:
            s = self.structures[int(m.sid[j])]
            lhs = t.rule_lhs[r]
            side_j = 0 if lhs[0] == m.label[j] and lhs[1] == t.free else 1
            m.label[j] = rhs[side_j]
            m.label[i] = rhs[1 - side_j]
            m.node[i] = t.rule_node[r][1 - side_j]
        m.sid[i] = s.sid
        m.beh[i] = DOCKED
        m.box[i] = True
        m.th[i] = math.pi / 2
        m.port_used[j, d] = True
        m.port_used[i, (d + 2) % 4] = True
        s.members.append(i)
        s.edges.add((min(i, j), max(i, j)))
        s.dirty = True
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
    def refresh(self, s: Structure) -> None:
        """Recompute what the members' labels enable in ``s``: its growth points and its
        in-structure rules with their rates (reversals only, at ``decompose_rate`` each, while
        it decomposes; none once complete)."""
        m, t = self.m, self.tables
        s.growth = [mm for mm in s.members if t.has_join[m.label[mm]]]
        s.enabled = []
        s.weights = []
        for a, b in sorted(s.edges):
            for r, swapped in t.inner.get((int(m.label[a]), int(m.label[b])), ()):
                if s.decomposing and not t.rule_reversal[r]:
                    continue
                u, v = (b, a) if swapped else (a, b)
                s.enabled.append((r, u, v))
                s.weights.append(t.rule_weight[r])
        if s.complete:
            s.enabled, s.weights = [], []
        if s.decomposing:
            s.weights = [1.0] * len(s.enabled)
            scale = self.p.decompose_rate
        else:
            # Per rule: its weight times the rate of its kind; kept as one weighted list.
            s.weights = [w * (self.p.detach_rate if t.rule_kind[r] is RuleKind.DESTROY else self.p.rule_rate)
                         for w, (r, _, _) in zip(s.weights, s.enabled)]
            scale = 1.0
        s.rate = float(sum(s.weights)) * scale
        s.dirty = False

    def fire_rules(self, dt: float) -> None:
        """Over the next ``dt``, each structure fires one of its enabled rules with probability
        1 - exp(-rate dt), picked by weight (structures in id order)."""
        if not self.structures:
            return
        sids = sorted(self.structures)
        for sid in sids:
            s = self.structures[sid]
            if s.dirty:
                self.refresh(s)
        rates = np.array([self.structures[sid].rate for sid in sids])
        if not rates.any():
            return
        fire = self.rng.random(len(sids)) < -np.expm1(-rates * dt)
        for k in np.nonzero(fire)[0]:
            t = self.structures.get(sids[k])
            if t is None or t.dirty or not t.enabled:
                continue
            ws = np.cumsum(t.weights)
            pick = int(np.searchsorted(ws, self.rng.random() * ws[-1], side="right"))
            r, u, v = t.enabled[min(pick, len(t.enabled) - 1)]
            self.apply_inner(t, r, u, v)

    def apply_inner(self, s: Structure, r: int, u: int, v: int) -> None:
        """Fire in-structure rule r on the docked pair (u, v) of ``s``, u on its side 0; a
        destroy splits ``s``."""
        rhs = self.tables.rule_rhs[r]
        self.m.label[u] = rhs[0]
        self.m.label[v] = rhs[1]
        self.applied[r] += 1
        s.dirty = True
        if self.tables.rule_kind[r] is RuleKind.DESTROY:
            self._split(s, u, v)

    def _split(self, s: Structure, u: int, v: int) -> None:
        """The destroy rule on edge u-v has fired: the larger part stays ``s`` (the part with
        ``s``'s first member on a tie), a part of one module is freed, a part of two or more
        becomes a new structure (no seed)."""
        m = self.m
        s.edges.discard((min(u, v), max(u, v)))
        du = port_between((0, 0), (int(round(m.pos[v, 0] - m.pos[u, 0])), int(round(m.pos[v, 1] - m.pos[u, 1]))))
        m.port_used[u, du] = False
        m.port_used[v, (du + 2) % 4] = False
        part_u = self._component(s, u)
        part_v = [mm for mm in s.members if mm not in set(part_u)]
        big, small = (part_u, part_v) if len(part_u) >= len(part_v) else (part_v, part_u)
        if len(part_u) == len(part_v) and s.members[0] in part_v:
            big, small = part_v, part_u
        small_set = set(small)
        small_edges = {e for e in s.edges if e[0] in small_set}
        s.members = big
        s.edges = {e for e in s.edges if e[0] not in small_set}
        if len(big) == 1:
            self._free_module(big[0], away_from=small[0])
            del self.structures[s.sid]
        if len(small) == 1:
            self._free_module(small[0], away_from=big[0])
        elif small:
            t = Structure(self.next_sid, s.origin, small, small_edges, seed=False,
                          decomposing=s.decomposing)
            self.next_sid += 1
            self.structures[t.sid] = t
            for mm in small:
                m.sid[mm] = t.sid
        s.dirty = True

    @staticmethod
    def _component(s: Structure, start: int) -> list[int]:
        adj: dict[int, list[int]] = {mm: [] for mm in s.members}
        for a, b in s.edges:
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
        m.sid[k] = -1
        m.node[k] = -1
        m.port_used[k] = False
        for p in range(4):
            if m.port_reserved[k, p] >= 0:
                m.port_reserved[k, p] = -1
        d = port_between((0, 0), (int(round(m.pos[k, 0] - m.pos[away_from, 0])),
                                  int(round(m.pos[k, 1] - m.pos[away_from, 1]))))
        m.start_leaving(k, d)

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
