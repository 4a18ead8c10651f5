"""The kinematic world: a bounded square arena, unit-square modules, fixed time steps.

State lives in numpy arrays indexed by module (positions, headings, behaviour, labels); the
few structures are Python objects. One :meth:`World.step`:

1. free modules switch between wandering (W) and stationary (X) when their timers run out;
2. wanderers look through their camera (range, field of view) and read the labels of the
   modules they see; one that sees any module of a structure with a growth point is told
   (a message relayed over the docked connections) where the growth point's free port is and
   plans a path there round the structure; one that sees a stationary free module (the seed
   rule) starts a seed if the whole target has room there; joining comes before seeding;
3. every free module proposes a motion (differential drive with a heading random walk, or
   steering to its docking pose along its plan, or sliding into / out of a port); moves that would overlap
   another module or leave the arena are rejected (repeated until the configuration is
   overlap-free), found with a k-d tree (scipy.spatial.cKDTree);
4. a module that reaches its docking cell fires the construction rule its target's label has
   for that port on contact (or waits in contact until it has one);
5. communication and destroy rules fire on structure edges at ``rule_rate`` x weight; a
   destroy frees a module, which slides out of its port and drives off;
6. ASA broadcasts at MSI, 2 MSI, ... (ggc.sim.engine's decision logic, SEMANTICS.md §5).

Footprints: a free module that turns is its circumscribed disc (radius √2/2), so that no
heading lets its square overlap anything; a module sliding along a port axis, held still for a
docking, or in a structure is its axis-aligned unit square. Structures never move (as in the
thesis's Player/Stage runs): a structure's cells are its origin plus the target embedding.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree  # type: ignore[import-untyped]

from ggc.diagnostics import Diagnostic, GgcError
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.engine import ASAParams
from ggc.sim.kinematic.embedding import STEP, Embedding, embed, embed_backtracking, port_between
from ggc.sim.kinematic.params import DOCK_ROOM, KinematicParams
from ggc.sim.model import build_model, is_target_shape

__all__ = ["World", "Structure", "R_DISC", "X", "W", "APPROACH", "DOCKIN", "LEAVE", "DOCKED"]

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
B = npt.NDArray[np.bool_]

#: Radius of a turning module's footprint: the disc circumscribing its unit square.
R_DISC = math.sqrt(2.0) / 2.0
#: Centre distance below which two footprints may overlap (2 R_DISC, with a margin).
_NEAR = 2.0 * R_DISC + 1e-6
_EPS = 1e-9
#: The approach point lies this far beyond the docking cell's centre, on the port axis.
APPROACH_OFFSET = 1.25
#: Free space a seed's whole target must leave to the walls (units): with ``seed_room``, room for
#: the approach point beyond its outermost cells (a disc APPROACH_OFFSET beyond a cell's centre);
#: without, one unit (the engine's margin before seed room was added).
WALL_MARGIN = DOCK_ROOM
WALL_MARGIN_LOOSE = 1.0
#: How close to the approach point counts as there.
APPROACH_TOL = 0.2
#: How many of the nearest interesting modules in range a camera considers per step.
SEEN = 6
#: Spacing of the lattice on which an approaching module plans its path round a structure,
#: and the clearance (beyond touching) the plan keeps from structure modules (units).
PLAN_H = 0.5
PLAN_CLEAR = 0.08
#: Margin of the planning window round the structure, the mover and the approach point.
PLAN_MARGIN = 2.5
#: How far ahead along its plan an approaching module steers (units).
LOOKAHEAD = 1.0
#: Steps an approaching module may be blocked before it plans its path again.
REPLAN_BLOCKED = 15

# Behaviours.
X, W, APPROACH, DOCKIN, LEAVE, DOCKED = 0, 1, 2, 3, 4, 5
BEHAVIOUR_NAMES = ("stationary", "wandering", "approaching", "docking", "leaving", "docked")


@dataclass(slots=True)
class Structure:
    """A connected group of docked modules, stationary at ``origin`` (the world position of the
    embedding's cell (0, 0))."""

    sid: int
    origin: tuple[float, float]
    members: list[int]
    edges: set[tuple[int, int]]
    seed: bool
    decomposing: bool = False
    #: Reversal stack order of the members' attachments (for "leaves first").
    complete: bool = False
    dirty: bool = True
    #: Enabled in-structure rules: (rule index, module a, module b) with a on lhs[0].
    enabled: list[tuple[int, int, int]] = field(default_factory=list)
    weights: list[float] = field(default_factory=list)
    rate: float = 0.0
    #: Members whose label has a construction rule with a free module (its growth points).
    growth: list[int] = field(default_factory=list)


class World:
    """One trial's world. ``rng`` is the only source of randomness."""

    def __init__(self, rs: RuleSet, n: int, params: KinematicParams, seed: int,
                 asa: ASAParams | None = None, embedding: Embedding | None = None) -> None:
        self.rs = rs
        self.n = n
        self.p = params
        self.asa = asa
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.side = params.arena_side(n)
        self.time = 0.0
        self.steps = 0
        if embedding is None:
            embedding = embed(rs.target) if params.embedding == "auto" else embed_backtracking(rs.target)
        self.emb = embedding
        self.node_index = {v: i for i, v in enumerate(rs.target.nodes)}
        self.node_cell = np.array(embedding.cells, dtype=np.float64).reshape(-1, 2)
        self.model = build_model(rs)
        self._compile_rules()
        # Per-module state.
        self.pos = np.zeros((n, 2))
        self.th = self.rng.uniform(-math.pi, math.pi, n)
        self.box = np.zeros(n, dtype=bool)
        self.beh = np.zeros(n, dtype=np.int64)
        self.timer = np.zeros(n)
        self.label = np.full(n, self.label_code[rs.free_label], dtype=np.int64)
        self.sid = np.full(n, -1, dtype=np.int64)
        self.node = np.full(n, -1, dtype=np.int64)
        self.port_used = np.zeros((n, 4), dtype=bool)
        self.port_reserved = np.full((n, 4), -1, dtype=np.int64)
        self.held_by = np.full(n, -1, dtype=np.int64)
        self.distance = np.zeros(n)
        self.bounced = np.zeros(n, dtype=bool)
        # Docking attempt of module i (valid while beh is APPROACH or DOCKIN).
        self.a_target = np.full(n, -1, dtype=np.int64)
        self.a_rule = np.full(n, -1, dtype=np.int64)
        self.a_dir = np.zeros(n, dtype=np.int64)  # port of the target, world direction
        self.a_cell = np.zeros((n, 2))
        self.a_point = np.zeros((n, 2))
        self.a_deadline = np.zeros(n)
        self.a_sid = np.full(n, -1, dtype=np.int64)  # the target's structure (-1: a seed)
        self.a_blocked = np.zeros(n, dtype=np.int64)  # consecutive steps blocked while approaching
        self.a_wp = np.zeros((n, 2))  # current waypoint of the planned path
        #: Path plans of modules approaching a structure: module -> distance field.
        self._fields: dict[int, _Field] = {}
        # Leaving: direction and distance slid so far.
        self.l_dir = np.zeros(n, dtype=np.int64)
        self.l_slid = np.zeros(n)
        self.l_stuck = np.zeros(n)
        self.structures: dict[int, Structure] = {}
        self._next_sid = 0
        # Metrics.
        self.failed_dockings = 0
        self.dockings = 0
        self.applied = np.zeros(len(rs.rules), dtype=np.int64)
        self.messages_sent = 0
        self.messages_received = 0
        self.completed = False
        self.complete_sid = -1
        self._place_initial()

    # -- rule tables ----------------------------------------------------------------------
    def _compile_rules(self) -> None:
        rs = self.rs
        self.labels = rs.labels
        self.label_code = {lab: i for i, lab in enumerate(self.labels)}
        code = self.label_code
        free = code[rs.free_label]
        n_lab = len(self.labels)
        # Construction with a free module, per structure label: (rule, side of the structure
        # module, world direction of the port, weight).
        self.join: list[list[tuple[int, int, int, float]]] = [[] for _ in range(n_lab)]
        self.seed_rules: list[tuple[int, int, float]] = []  # (rule, direction u -> v, weight)
        self.inner: dict[tuple[int, int], list[tuple[int, bool]]] = {}
        for i, r in enumerate(rs.rules):
            a, b = code[r.lhs[0]], code[r.lhs[1]]
            if r.kind is RuleKind.CONSTRUCT:
                edge = r.provenance.edge
                if edge is None or edge[0] not in self.node_index or edge[1] not in self.node_index:
                    raise GgcError(Diagnostic(
                        f"rule r{r.id} does not say which target edge it builds; the kinematic "
                        "engine needs it to place modules", "no-provenance",
                        hint="simulate the .gg source, or a rules.json written by ggc compile"))
                cu = self.emb.cell_of(edge[0])
                cv = self.emb.cell_of(edge[1])
                d_uv = port_between(cu, cv)
                if a == free and b == free:
                    self.seed_rules.append((i, d_uv, float(r.weight)))
                elif b == free:
                    self.join[a].append((i, 0, d_uv, float(r.weight)))
                elif a == free:
                    self.join[b].append((i, 1, (d_uv + 2) % 4, float(r.weight)))
                else:
                    raise GgcError(Diagnostic(
                        f"rule r{r.id} joins two structures ({r.lhs[0]} and {r.lhs[1]}); the "
                        "kinematic engine keeps structures stationary and only docks free "
                        "modules", "unsupported-rule"))
            else:
                self.inner.setdefault((a, b), []).append((i, False))
                if a != b:
                    self.inner.setdefault((b, a), []).append((i, True))
                else:
                    self.inner[(a, b)].append((i, True))
        self.has_join = np.array([bool(j) for j in self.join], dtype=bool)
        self.free_code = free
        self.rule_lhs = [(code[r.lhs[0]], code[r.lhs[1]]) for r in rs.rules]
        self.rule_rhs = [(code[r.rhs[0]], code[r.rhs[1]]) for r in rs.rules]
        self.rule_kind = [r.kind for r in rs.rules]
        self.rule_rev = [r.reverse_of is not None for r in rs.rules]
        self.rule_weight = [float(r.weight) for r in rs.rules]
        self.rule_edge = [r.provenance.edge for r in rs.rules]
        #: Target node indices of a construction rule's two sides (-1: not a construction).
        self.rule_node = [(self.node_index[e[0]], self.node_index[e[1]])
                          if e is not None and r.kind is RuleKind.CONSTRUCT else (-1, -1)
                          for r, e in zip(rs.rules, self.rule_edge)]

    # -- set-up ---------------------------------------------------------------------------
    def _place_initial(self) -> None:
        n, side = self.n, self.side
        lo, hi = R_DISC + 0.01, side - R_DISC - 0.01
        placed: list[tuple[float, float]] = []
        grid: dict[tuple[int, int], list[int]] = {}
        for i in range(n):
            for _ in range(10_000):
                x, y = self.rng.uniform(lo, hi, 2)
                gx, gy = int(x // _NEAR), int(y // _NEAR)
                ok = True
                for ax in (gx - 1, gx, gx + 1):
                    for ay in (gy - 1, gy, gy + 1):
                        for j in grid.get((ax, ay), ()):
                            px, py = placed[j]
                            if (px - x) ** 2 + (py - y) ** 2 < _NEAR ** 2:
                                ok = False
                if ok:
                    break
            else:
                raise GgcError(Diagnostic(f"cannot place {n} modules in a {side:g} x {side:g} arena",
                                          "arena-too-small", hint="enlarge the arena"))
            grid.setdefault((gx, gy), []).append(i)
            placed.append((float(x), float(y)))
        self.pos[:] = np.array(placed)
        wander = self.rng.random(n) < 0.5
        self.beh[:] = np.where(wander, W, X)
        self.timer[:] = np.where(wander, self._draw(self.p.wander_time, n), self._draw(self.p.stationary_time, n))

    def _draw(self, rng_: tuple[float, float], k: int) -> F64:
        return self.rng.uniform(rng_[0], rng_[1], k)

    # -- geometry -------------------------------------------------------------------------
    def _conflicts(self, pos: F64, box: B, movers: B) -> B:
        """Modules among ``movers`` whose footprint (at ``pos``, square where ``box``) overlaps
        another's or leaves the arena."""
        bad = np.zeros(self.n, dtype=bool)
        half = np.where(box, 0.5, R_DISC)
        side = self.side
        out = ((pos[:, 0] < half - _EPS) | (pos[:, 0] > side - half + _EPS)
               | (pos[:, 1] < half - _EPS) | (pos[:, 1] > side - half + _EPS))
        bad |= out & movers
        pairs = cKDTree(pos).query_pairs(_NEAR, output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            keep = movers[i] | movers[j]
            i, j = i[keep], j[keep]
            hit = _overlap(pos[i], box[i], pos[j], box[j])
            bad[i[hit & movers[i]]] = True
            bad[j[hit & movers[j]]] = True
        return bad

    def overlaps(self) -> list[tuple[int, int]]:
        """Every pair of modules whose footprints overlap now (empty: the invariant holds)."""
        pairs = cKDTree(self.pos).query_pairs(_NEAR, output_type="ndarray")
        if not len(pairs):
            return []
        i, j = pairs[:, 0], pairs[:, 1]
        hit = _overlap(self.pos[i], self.box[i], self.pos[j], self.box[j])
        return [(int(a), int(b)) for a, b in zip(i[hit], j[hit])]

    def _clear(self, k: int, at: F64, as_box: bool) -> bool:
        """Whether module k's footprint at ``at`` would overlap nothing (and is in the arena)."""
        half = 0.5 if as_box else R_DISC
        if not (half - _EPS <= at[0] <= self.side - half + _EPS and half - _EPS <= at[1] <= self.side - half + _EPS):
            return False
        d = np.abs(self.pos - at)
        near = np.nonzero((d[:, 0] < _NEAR) & (d[:, 1] < _NEAR))[0]
        near = near[near != k]
        if not len(near):
            return True
        hit = _overlap(np.broadcast_to(at, (len(near), 2)), np.full(len(near), as_box),
                       self.pos[near], self.box[near])
        return not bool(hit.any())

    def _target_fits(self, j: int, r: int) -> bool:
        """Whether a seed started by module j with rule r leaves room for the whole target: in
        the arena (a choice: a module too close to a wall does not start a seed, since the
        structure could never be finished there) and, if ``seed_room`` is on, clear of every
        existing structure's target footprint (structures never move, so two overlapping
        footprints could not both be finished)."""
        origin = self.pos[j] - self.node_cell[self.rule_node[r][0]]
        cells = origin + self.node_cell
        margin = WALL_MARGIN if self.p.seed_room else WALL_MARGIN_LOOSE
        lo, hi = 0.5 + margin, self.side - 0.5 - margin
        if not (cells.min() >= lo and cells.max() <= hi):
            return False
        if self.p.seed_room:
            reach = 1.0 + self.p.seed_gap
            ext = self.node_cell.max(axis=0) - self.node_cell.min(axis=0) + reach
            origins = [np.array(st.origin) for st in self.structures.values()]
            # Seeds under way (a stationary module held for a seed) have claimed theirs too.
            for a in np.nonzero(((self.beh == APPROACH) | (self.beh == DOCKIN)) & (self.a_sid < 0)
                                & (self.a_target >= 0))[0]:
                t = int(self.a_target[a])
                origins.append(self.pos[t] - self.node_cell[self.rule_node[int(self.a_rule[a])][0]])
            for o in origins:
                if np.any(np.abs(o - origin) >= ext + 1e-9):
                    continue
                other = o + self.node_cell
                d = np.abs(cells[:, None, :] - other[None, :, :])
                if np.any((d[..., 0] < reach - 1e-9) & (d[..., 1] < reach - 1e-9)):
                    return False
        return True

    def _structure_near(self, point: F64) -> bool:
        """Whether a disc at ``point`` would overlap a structure module."""
        d = np.abs(self.pos - point)
        gx = np.maximum(d[:, 0] - 0.5, 0.0)
        gy = np.maximum(d[:, 1] - 0.5, 0.0)
        return bool(np.any((gx * gx + gy * gy < R_DISC ** 2) & (self.sid >= 0)))

    def _cell_occupied(self, cell: F64) -> bool:
        d = np.abs(self.pos - cell)
        return bool(np.any((d[:, 0] < 0.5) & (d[:, 1] < 0.5) & (self.sid >= 0)))

    # -- one step -------------------------------------------------------------------------
    def step(self) -> None:
        p = self.p
        dt = p.dt
        self.time = (self.steps + 1) * dt
        self.steps += 1
        self._timers(dt)
        self._sense()
        old_pos = self.pos.copy()
        old_th = self.th.copy()
        old_box = self.box.copy()
        new_pos, new_th, new_box = self._propose(dt)
        movers = np.any(new_pos != old_pos, axis=1) | (new_box != old_box)
        # Reject until overlap-free: reverting only ever restores an overlap-free footprint.
        for _ in range(64):
            bad = self._conflicts(new_pos, new_box, movers)
            if not bad.any():
                break
            new_pos[bad] = old_pos[bad]
            new_box[bad] = old_box[bad]
            new_th[bad & old_box] = old_th[bad & old_box]
            movers &= ~bad
            self.bounced |= bad
        moved = np.hypot(*(new_pos - old_pos).T)
        self.distance += moved
        self.pos, self.th, self.box = new_pos, new_th, new_box
        self._after_motion(moved)
        self._inner_rules(dt)
        if self.asa is not None:
            self._maybe_broadcast(dt)

    def _timers(self, dt: float) -> None:
        self.timer -= dt
        free_idle = (self.sid < 0) & ((self.beh == W) | (self.beh == X)) & (self.held_by < 0)
        flip = free_idle & (self.timer <= 0)
        if flip.any():
            to_x = flip & (self.beh == W)
            to_w = flip & (self.beh == X)
            self.beh[to_x] = X
            self.beh[to_w] = W
            self.timer[to_x] = self._draw(self.p.stationary_time, int(to_x.sum()))
            self.timer[to_w] = self._draw(self.p.wander_time, int(to_w.sum()))

    # -- sensing and docking decisions ----------------------------------------------------
    def _interesting(self) -> B:
        """Modules worth docking with: every module of a structure that has a growth point (a
        member whose label has a construction rule with a free module) and is neither
        decomposing nor complete — the seen module relays the request to the growth point over
        the docked connections —, and stationary free modules (the seed rule) not already held
        for another docking."""
        ok = np.zeros(self.n, dtype=bool)
        for s in self.structures.values():
            if s.dirty:
                self._refresh(s)
            if s.growth and not (s.decomposing or s.complete):
                ok[s.members if self.p.relay else s.growth] = True
        if self.seed_rules:
            ok |= (self.sid < 0) & (self.beh == X) & (self.held_by < 0) & ~self.box
        return ok

    def _sense(self) -> None:
        seekers = np.nonzero((self.beh == W) & (self.sid < 0) & ~self.box)[0]
        if not len(seekers):
            return
        interesting = self._interesting()
        if not interesting.any():
            return
        targets = np.nonzero(interesting)[0]
        cam = self.pos[seekers] + 0.5 * np.stack([np.cos(self.th[seekers]), np.sin(self.th[seekers])], axis=1)
        tree = cKDTree(self.pos[targets])
        k = min(SEEN, len(targets))
        dist, idx = tree.query(cam, k=k, distance_upper_bound=self.p.sensor_range)
        dist = dist.reshape(len(seekers), k)
        idx = idx.reshape(len(seekers), k)
        half_fov = self.p.fov / 2
        for row in np.nonzero(np.isfinite(dist[:, 0]))[0]:
            i = int(seekers[row])
            seen: list[int] = []
            for col in range(k):
                if not math.isfinite(dist[row, col]):
                    break
                j = int(targets[idx[row, col]])
                if j == i:
                    continue
                v = self.pos[j] - cam[row]
                ang = math.atan2(v[1], v[0]) - self.th[i]
                ang = (ang + math.pi) % (2 * math.pi) - math.pi
                if abs(ang) > half_fov and float(np.hypot(*v)) > 1e-9:
                    continue
                seen.append(j)
            # (choice) Joining a structure comes before starting a new seed: structure modules
            # seen first (nearest first, one try per structure), then stationary free modules.
            tried: set[int] = set()
            done = False
            for j in seen:
                sj = int(self.sid[j])
                if sj >= 0 and sj not in tried:
                    tried.add(sj)
                    if self._begin_docking(i, j):
                        done = True
                        break
            if not done:
                for j in seen:
                    if self.sid[j] < 0 and self._begin_docking(i, j):
                        break

    def _begin_docking(self, i: int, j: int) -> bool:
        """Module i, wandering, has seen module j: start a docking attempt if a rule allows.

        j in a structure: j tells i (a message relayed over the structure's docked connections,
        the thesis's target robot that "determines the ideal location for the wandering robot")
        where the structure's growth points and their free ports are; i picks one (by rule
        weight, among those whose docking cell and approach point are clear) and plans a path
        round the structure to it. j a stationary free module: the seed rule."""
        cands: list[tuple[int, int, int, int, float]] = []  # (target module, rule, side, dir, w)
        if self.sid[j] >= 0:
            s = self.structures[int(self.sid[j])]
            for g in (s.growth if self.p.relay else [j] if j in s.growth else []):
                for r, side, d, w in self.join[int(self.label[g])]:
                    if (not self.port_used[g, d] and self.port_reserved[g, d] < 0
                            and self.node[g] == self.rule_node[r][side] and self._port_open(g, d)):
                        cands.append((g, r, side, d, w))
        elif self.held_by[j] < 0 and self.beh[j] == X and not self.box[j]:
            cands = [(j, r, 0, d, w) for r, d, w in self.seed_rules
                     if self._target_fits(j, r) and self._port_open(j, d)]
        if not cands:
            return False
        if len(cands) > 1:
            ws = np.array([c[4] for c in cands])
            pick = int(np.searchsorted(np.cumsum(ws), self.rng.random() * ws.sum(), side="right"))
            g, r, _, d, _ = cands[min(pick, len(cands) - 1)]
        else:
            g, r, _, d, _ = cands[0]
        j = g
        cell = self.pos[j] + np.array(STEP[d], dtype=np.float64)
        point = cell + APPROACH_OFFSET * np.array(STEP[d], dtype=np.float64)
        if self.sid[j] < 0:
            # A stationary free module becomes the seed's first module: it is held still and
            # squares up (its square lies inside its disc, so this overlaps nothing).
            self.held_by[j] = i
            self.box[j] = True
            self.th[j] = math.pi / 2
        else:
            self.port_reserved[j, d] = i
        self.beh[i] = APPROACH
        self.a_target[i] = j
        self.a_rule[i] = r
        self.a_dir[i] = d
        self.a_cell[i] = cell
        self.a_point[i] = point
        self.a_deadline[i] = self.time + self.p.approach_timeout
        self.a_sid[i] = self.sid[j]
        self.a_blocked[i] = 0
        self._fields.pop(i, None)
        if self.sid[j] >= 0:
            self._plan(i)
        return True

    def _port_open(self, j: int, d: int) -> bool:
        """Whether module j's port d can be docked at: its docking cell inside the arena and
        not occupied by a structure, and room for a disc at the approach point."""
        cell = self.pos[j] + np.array(STEP[d], dtype=np.float64)
        point = cell + APPROACH_OFFSET * np.array(STEP[d], dtype=np.float64)
        half = 0.5
        if not (half <= cell[0] <= self.side - half and half <= cell[1] <= self.side - half
                and R_DISC <= point[0] <= self.side - R_DISC and R_DISC <= point[1] <= self.side - R_DISC):
            return False
        return not (self._cell_occupied(cell) or self._structure_near(point))

    def _attempt_valid(self, i: int) -> bool:
        """Whether module i's docking attempt can still succeed: the target is still in the
        same structure, which neither decomposes nor is complete, and the port is free (or,
        for a seed, the stationary module is still held for i). The target's label may change
        meanwhile (RSGP's communication rules move the growth point back and forth): the rule
        is chosen on contact."""
        j = int(self.a_target[i])
        if self.a_sid[i] >= 0:
            if self.sid[j] != self.a_sid[i]:
                return False
            s = self.structures[int(self.sid[j])]
            return not (s.decomposing or s.complete or self.port_used[j, int(self.a_dir[i])])
        return bool(self.held_by[j] == i and self.sid[j] < 0)

    def _contact_rule(self, i: int) -> int:
        """The construction rule module i, in contact at its docking port, fires now (-1: the
        target's label has none for that port at the moment; i waits in contact)."""
        j = int(self.a_target[i])
        if self.a_sid[i] < 0:
            return int(self.a_rule[i])
        d = int(self.a_dir[i])
        for r, side, dd, _ in self.join[int(self.label[j])]:
            if dd == d and self.node[j] == self.rule_node[r][side]:
                return r
        return -1

    def _release(self, i: int) -> None:
        j = int(self.a_target[i])
        d = int(self.a_dir[i])
        if self.port_reserved[j, d] == i:
            self.port_reserved[j, d] = -1
        if self.held_by[j] == i:
            self.held_by[j] = -1
            self.beh[j] = X
            self.timer[j] = self._draw(self.p.stationary_time, 1)[0]
        self.a_target[i] = -1
        self._fields.pop(i, None)

    def _abort(self, i: int) -> None:
        self.failed_dockings += 1
        was_in = self.beh[i] == DOCKIN
        self._release(i)
        if was_in:
            self._leave(i, int(self.a_dir[i]))
        else:
            self.beh[i] = W
            self.timer[i] = self._draw(self.p.wander_time, 1)[0]
            self.th[i] = self.th[i] + math.pi  # turn away from what it failed to reach

    def _leave(self, i: int, d: int) -> None:
        self.beh[i] = LEAVE
        self.box[i] = True
        self.th[i] = math.atan2(STEP[d][1], STEP[d][0])
        self.l_dir[i] = d
        self.l_slid[i] = 0.0
        self.l_stuck[i] = 0.0

    # -- motion ---------------------------------------------------------------------------
    def _propose(self, dt: float) -> tuple[F64, F64, B]:
        p = self.p
        pos = self.pos.copy()
        th = self.th.copy()
        box = self.box.copy()
        free = self.sid < 0
        wand = free & (self.beh == W) & ~self.box
        if wand.any():
            k = int(wand.sum())
            turn = self.rng.normal(0.0, p.turn_noise * math.sqrt(dt), k)
            bounce = self.bounced[wand]
            turn = np.where(bounce, self.rng.uniform(-math.pi, math.pi, k), turn)
            th[wand] = self.th[wand] + turn
            step = p.speed * dt
            pos[wand, 0] += step * np.cos(th[wand])
            pos[wand, 1] += step * np.sin(th[wand])
        # Idle squares (released seed targets, modules done leaving) return to discs when clear.
        idle_box = free & self.box & ((self.beh == W) | (self.beh == X)) & (self.held_by < 0)
        box[idle_box] = False
        for i in np.nonzero(free & ((self.beh == APPROACH) | (self.beh == DOCKIN) | (self.beh == LEAVE)))[0]:
            self._propose_one(int(i), dt, pos, th, box)
        self.bounced[:] = False
        return pos, th, box

    def _propose_one(self, i: int, dt: float, pos: F64, th: F64, box: B) -> None:
        p = self.p
        b = self.beh[i]
        if b == LEAVE:
            if self.l_slid[i] >= 0.25 and self._clear(i, self.pos[i], False):
                box[i] = False  # out of the port and clear: a disc again, free to turn
                return
            d = int(self.l_dir[i])
            pos[i] += p.speed * dt * np.array(STEP[d], dtype=np.float64)
            return
        if b in (APPROACH, DOCKIN) and (not self._attempt_valid(i) or self.time > self.a_deadline[i]):
            self._abort(i)
            if self.beh[i] == LEAVE:
                pos[i] = self.pos[i]
            return
        if b == APPROACH:
            v = self.a_point[i] - self.pos[i]
            dist = float(np.hypot(*v))
            goal = self._waypoint(i)
            if dist <= APPROACH_TOL:
                d = int(self.a_dir[i])
                want = math.atan2(-STEP[d][1], -STEP[d][0])
                err = (want - self.th[i] + math.pi) % (2 * math.pi) - math.pi
                if abs(err) <= p.turn_rate * dt:
                    pos[i] = self.a_point[i]
                    th[i] = want
                    box[i] = True  # square to the port: slides in from here
                else:
                    th[i] = self.th[i] + math.copysign(p.turn_rate * dt, err)
                return
            v = goal - self.pos[i]
            gdist = float(np.hypot(*v))
            want = math.atan2(v[1], v[0])
            err = (want - self.th[i] + math.pi) % (2 * math.pi) - math.pi
            turn = max(-p.turn_rate * dt, min(p.turn_rate * dt, err))
            th[i] = self.th[i] + turn
            if self.bounced[i]:  # blocked last step: a random detour
                th[i] = self.th[i] + self.rng.uniform(-1.5, 1.5)
                err = 0.0
            if abs(err) < 0.35:  # else turn on the spot (a differential drive can)
                stepv = min(p.speed * dt, gdist)
                pos[i] = self.pos[i] + stepv * np.array([math.cos(th[i]), math.sin(th[i])])
            return
        # DOCKIN: slide along the axis into the docking cell.
        v = self.a_cell[i] - self.pos[i]
        dist = float(np.hypot(*v))
        stepv = min(p.speed * dt, dist)
        if dist > 0:
            pos[i] = self.pos[i] + v * (stepv / dist)
        if dist - stepv < 1e-6:
            pos[i] = self.a_cell[i]

    def _waypoint(self, i: int) -> F64:
        """Where an approaching module steers now: along its planned path when it is docking
        with a structure, else (a seed's stationary module) round the target module."""
        f = self._fields.get(i)
        if f is not None:
            if self.bounced[i]:
                self.a_blocked[i] += 1
                if self.a_blocked[i] >= REPLAN_BLOCKED:  # something in the way: plan again
                    self.a_blocked[i] = 0
                    f = self._plan(i)
            else:
                self.a_blocked[i] = 0
            wp = f.waypoint(self.pos[i]) if f is not None else None
            if wp is not None:
                return wp
        return self._waypoint_round(i)

    def _plan(self, i: int) -> _Field | None:
        """Plan module i's path to its approach point: a breadth-first distance field on a
        lattice (spacing PLAN_H, anchored at the approach point) over a window round the
        target's structure, the mover and the approach point; lattice points where a disc
        would come within PLAN_CLEAR of a structure module or a held module, or leave the
        arena, are blocked. Other free modules move and are left to the move rejection."""
        j = int(self.a_target[i])
        s = self.structures[int(self.sid[j])]
        goal = self.a_point[i]
        pts = np.vstack([self.pos[s.members], self.pos[i][None, :], goal[None, :]])
        lo = np.maximum(pts.min(axis=0) - PLAN_MARGIN, R_DISC)
        hi = np.minimum(pts.max(axis=0) + PLAN_MARGIN, self.side - R_DISC)
        k_lo = np.ceil((lo - goal) / PLAN_H - 1e-9).astype(np.int64)
        k_hi = np.floor((hi - goal) / PLAN_H + 1e-9).astype(np.int64)
        base = goal + k_lo * PLAN_H
        nx, ny = int(k_hi[0] - k_lo[0]) + 1, int(k_hi[1] - k_lo[1]) + 1
        gx = base[0] + PLAN_H * np.arange(nx)
        gy = base[1] + PLAN_H * np.arange(ny)
        # Obstacles: structure modules and held (squared-up) free modules in the window.
        obst = (self.sid >= 0) | ((self.held_by >= 0) & self.box)
        reach = 0.5 + R_DISC + PLAN_CLEAR
        inwin = obst & np.all(self.pos >= lo - reach, axis=1) & np.all(self.pos <= hi + reach, axis=1)
        free = np.ones((nx, ny), dtype=bool)
        for c in self.pos[inwin]:
            dx = np.maximum(np.abs(gx - c[0]) - 0.5, 0.0)
            dy = np.maximum(np.abs(gy - c[1]) - 0.5, 0.0)
            free &= (dx[:, None] ** 2 + dy[None, :] ** 2) >= (R_DISC + PLAN_CLEAR) ** 2
        gi, gj = int(-k_lo[0]), int(-k_lo[1])
        free[gi, gj] = True  # the approach point is clear (checked when the attempt began)
        dist = np.full((nx, ny), np.inf)
        dist[gi, gj] = 0.0
        front = np.zeros((nx, ny), dtype=bool)
        front[gi, gj] = True
        level = 0.0
        while front.any():
            level += 1.0
            grow = front.copy()
            grow[1:, :] |= front[:-1, :]
            grow[:-1, :] |= front[1:, :]
            grow[:, 1:] |= front[:, :-1]
            grow[:, :-1] |= front[:, 1:]
            diag = np.zeros_like(front)  # diagonal steps only where they cut no corner
            diag[1:, 1:] |= front[:-1, :-1] & free[:-1, 1:] & free[1:, :-1]
            diag[:-1, :-1] |= front[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
            diag[1:, :-1] |= front[:-1, 1:] & free[:-1, :-1] & free[1:, 1:]
            diag[:-1, 1:] |= front[1:, :-1] & free[1:, 1:] & free[:-1, :-1]
            front = (grow | diag) & free & np.isinf(dist)
            dist[front] = level
        f = _Field(base, dist, goal.copy())
        self._fields[i] = f
        return f

    def _waypoint_round(self, i: int) -> F64:
        """Where an approaching module steers now: straight to the approach point once it is
        in front of the port, else first out to the side of the target and round it (so that
        it does not push against the target it wants to reach)."""
        d = int(self.a_dir[i])
        u = np.array(STEP[d], dtype=np.float64)
        q = np.array((-u[1], u[0]))
        j = int(self.a_target[i])
        rel = self.pos[i] - self.pos[j]
        a, lat = float(rel @ u), float(rel @ q)
        front = 1.0 + APPROACH_OFFSET
        if a >= front - 0.6 or abs(lat) < 0.3 and a > 1.5:
            return np.asarray(self.a_point[i], dtype=np.float64)
        lo, hi = R_DISC + 0.05, self.side - R_DISC - 0.05
        for side in ((1.0, -1.0) if lat >= 0 else (-1.0, 1.0)):
            if abs(lat) < 1.9 or side * lat < 0:
                wp = self.pos[j] + max(a, -1.0) * u + side * 2.1 * q
            else:
                wp = self.pos[j] + front * u + side * 2.1 * q
            if lo <= wp[0] <= hi and lo <= wp[1] <= hi:
                return np.asarray(wp, dtype=np.float64)
        return np.asarray(self.a_point[i], dtype=np.float64)

    def _after_motion(self, moved: F64) -> None:
        for ii in np.nonzero((self.sid < 0) & ((self.beh == APPROACH) | (self.beh == DOCKIN) | (self.beh == LEAVE)))[0]:
            i = int(ii)
            b = self.beh[i]
            if b == APPROACH and self.box[i]:
                self.beh[i] = DOCKIN
            elif b == DOCKIN and np.array_equal(self.pos[i], self.a_cell[i]):
                r = self._contact_rule(i)
                if r >= 0:
                    self.a_rule[i] = r
                    self._dock(i)
            elif b == LEAVE:
                if not self.box[i]:
                    self.beh[i] = W
                    self.timer[i] = self._draw(self.p.wander_time, 1)[0]
                elif moved[i] > 0:
                    self.l_slid[i] += moved[i]
                    self.l_stuck[i] = 0.0
                else:
                    self.l_stuck[i] += self.p.dt
                    if self.l_stuck[i] > 2.0:  # blocked: another way out, towards the middle
                        c = self.side / 2 - self.pos[i]
                        w = np.array([max(0.1, float(c @ np.array(st)) + 1.0) for st in STEP])
                        w[int(self.l_dir[i])] = 0.0
                        self.l_dir[i] = int(np.searchsorted(np.cumsum(w), self.rng.random() * w.sum(),
                                                            side="right").clip(0, 3))
                        self.l_stuck[i] = 0.0
        # Squares that turned back into discs outside LEAVE (idle ones) need nothing more.

    # -- rule application -----------------------------------------------------------------
    def _dock(self, i: int) -> None:
        """Module i has reached its docking cell: the construction rule fires on contact."""
        j = int(self.a_target[i])
        r = int(self.a_rule[i])
        d = int(self.a_dir[i])
        self._release(i)
        lhs = self.rule_lhs[r]
        rhs = self.rule_rhs[r]
        edge = self.rule_edge[r]
        assert edge is not None
        if self.sid[j] < 0:
            # Seed: j takes side 0 (node u), i side 1 (node v).
            s = Structure(self._next_sid, (0.0, 0.0), [j], set(), seed=True)
            self._next_sid += 1
            self.structures[s.sid] = s
            nu = self.node_index[edge[0]]
            s.origin = (float(self.pos[j, 0] - self.node_cell[nu, 0]), float(self.pos[j, 1] - self.node_cell[nu, 1]))
            self.sid[j] = s.sid
            self.node[j] = nu
            self.beh[j] = DOCKED
            self.label[j] = rhs[0]
            self.label[i] = rhs[1]
            self.node[i] = self.node_index[edge[1]]
            side_j = 0
        else:
            s = self.structures[int(self.sid[j])]
            side_j = 0 if lhs[0] == self.label[j] and lhs[1] == self.free_code else 1
            self.label[j] = rhs[side_j]
            self.label[i] = rhs[1 - side_j]
            self.node[i] = self.node_index[edge[1 - side_j]]
        self.sid[i] = s.sid
        self.beh[i] = DOCKED
        self.box[i] = True
        self.th[i] = math.pi / 2
        self.port_used[j, d] = True
        self.port_used[i, (d + 2) % 4] = True
        s.members.append(i)
        s.edges.add((min(i, j), max(i, j)))
        s.dirty = True
        self.applied[r] += 1
        self.dockings += 1
        if len(s.members) == self.model.target_size:
            self._check_complete(s)

    def _check_complete(self, s: Structure) -> None:
        idx = {m: k for k, m in enumerate(s.members)}
        edges = [(idx[a], idx[b]) for a, b in s.edges]
        if is_target_shape(self.model, list(range(len(s.members))), edges):
            s.complete = True
            if not self.completed:
                self.completed = True
                self.complete_sid = s.sid

    def _refresh(self, s: Structure) -> None:
        s.growth = [m for m in s.members if self.has_join[self.label[m]]]
        s.enabled = []
        s.weights = []
        for a, b in sorted(s.edges):
            for r, swapped in self.inner.get((int(self.label[a]), int(self.label[b])), ()):
                if s.decomposing and not self.rule_rev[r]:
                    continue
                u, v = (b, a) if swapped else (a, b)
                s.enabled.append((r, u, v))
                s.weights.append(self.rule_weight[r])
        if s.complete:
            s.enabled, s.weights = [], []
        if s.decomposing:
            s.weights = [1.0] * len(s.enabled)
            scale = self.p.decompose_rate
        else:
            # Per rule: its weight times the rate of its kind; kept as one weighted list.
            s.weights = [w * (self.p.detach_rate if self.rule_kind[r] is RuleKind.DESTROY else self.p.rule_rate)
                         for w, (r, _, _) in zip(s.weights, s.enabled)]
            scale = 1.0
        s.rate = float(sum(s.weights)) * scale
        s.dirty = False

    def _inner_rules(self, dt: float) -> None:
        if not self.structures:
            return
        sids = sorted(self.structures)
        for sid in sids:
            s = self.structures[sid]
            if s.dirty:
                self._refresh(s)
        rates = np.array([self.structures[sid].rate for sid in sids])
        if not rates.any():
            return
        fire = self.rng.random(len(sids)) < -np.expm1(-rates * dt)
        for k in np.nonzero(fire)[0]:
            t = self.structures.get(sids[k])
            if t is None or t.dirty or not t.enabled:
                continue
            s = t
            ws = np.cumsum(s.weights)
            pick = int(np.searchsorted(ws, self.rng.random() * ws[-1], side="right"))
            r, u, v = s.enabled[min(pick, len(s.enabled) - 1)]
            self._apply_inner(s, r, u, v)

    def _apply_inner(self, s: Structure, r: int, u: int, v: int) -> None:
        rhs = self.rule_rhs[r]
        self.label[u] = rhs[0]
        self.label[v] = rhs[1]
        self.applied[r] += 1
        s.dirty = True
        if self.rule_kind[r] is RuleKind.DESTROY:
            self._split(s, u, v)

    def _split(self, s: Structure, u: int, v: int) -> None:
        s.edges.discard((min(u, v), max(u, v)))
        du = port_between((0, 0), (int(round(self.pos[v, 0] - self.pos[u, 0])), int(round(self.pos[v, 1] - self.pos[u, 1]))))
        self.port_used[u, du] = False
        self.port_used[v, (du + 2) % 4] = False
        part_u = self._component(s, u)
        part_v = [m for m in s.members if m not in set(part_u)]
        big, small = (part_u, part_v) if len(part_u) >= len(part_v) else (part_v, part_u)
        if len(part_u) == len(part_v) and s.members[0] in part_v:
            big, small = part_v, part_u
        small_set = set(small)
        small_edges = {e for e in s.edges if e[0] in small_set}
        s.members = big
        s.edges = {e for e in s.edges if e[0] not in small_set}
        if len(big) == 1:
            self._free_module(big[0], s, away_from=small[0])
            del self.structures[s.sid]
        if len(small) == 1:
            self._free_module(small[0], None, away_from=big[0])
        elif small:
            t = Structure(self._next_sid, s.origin, small, small_edges, seed=False,
                          decomposing=s.decomposing)
            self._next_sid += 1
            self.structures[t.sid] = t
            for m in small:
                self.sid[m] = t.sid
        s.dirty = True

    def _component(self, s: Structure, start: int) -> list[int]:
        adj: dict[int, list[int]] = {m: [] for m in s.members}
        for a, b in s.edges:
            adj[a].append(b)
            adj[b].append(a)
        seen = [start]
        mark = {start}
        for m in seen:
            for w in adj[m]:
                if w not in mark:
                    mark.add(w)
                    seen.append(w)
        return seen

    def _free_module(self, m: int, s: Structure | None, away_from: int) -> None:
        """Module m leaves its structure: free label already set by the rule; it slides out."""
        self.sid[m] = -1
        self.node[m] = -1
        self.port_used[m] = False
        for k in range(4):
            if self.port_reserved[m, k] >= 0:
                self.port_reserved[m, k] = -1
        d = port_between((0, 0), (int(round(self.pos[m, 0] - self.pos[away_from, 0])),
                                  int(round(self.pos[m, 1] - self.pos[away_from, 1]))))
        self._leave(m, d)

    # -- ASA --------------------------------------------------------------------------------
    def _maybe_broadcast(self, dt: float) -> None:
        assert self.asa is not None
        k = int(math.floor(self.time / self.asa.msi + 1e-9))
        prev = int(math.floor((self.time - dt) / self.asa.msi + 1e-9))
        if k > prev and k >= 1:
            self.broadcast()

    def broadcast(self) -> None:
        """Every live seed broadcasts its size (ggc.sim.engine's ASA decisions, §5)."""
        from ggc.sim.engine import _broadcast

        assert self.asa is not None
        sids = sorted(self.structures)
        view = _SeedView(self, sids)
        sent, received = _broadcast(view, self.asa)  # type: ignore[arg-type]
        self.messages_sent += sent
        self.messages_received += received
        for c in np.nonzero(view.cdecomp)[0]:
            s = self.structures[sids[int(c)]]
            if not s.complete and not s.decomposing:
                s.decomposing = True
                s.dirty = True

    # -- observations -------------------------------------------------------------------------
    def histogram(self) -> dict[int, int]:
        h: dict[int, int] = {}
        in_struct = 0
        for s in self.structures.values():
            h[len(s.members)] = h.get(len(s.members), 0) + 1
            in_struct += len(s.members)
        if self.n - in_struct:
            h[1] = h.get(1, 0) + self.n - in_struct
        return h

    def live_seeds(self) -> int:
        return sum(1 for s in self.structures.values() if s.seed and len(s.members) >= 2)

    def largest(self) -> int:
        return max((len(s.members) for s in self.structures.values()), default=1)

    def check_invariants(self) -> list[str]:
        """What is wrong with the configuration now (empty: every invariant holds)."""
        out: list[str] = []
        for a, b in self.overlaps():
            out.append(f"modules {a} and {b} overlap")
        members = sum(len(s.members) for s in self.structures.values())
        if members + int(np.sum(self.sid < 0)) != self.n:
            out.append("module count not conserved")
        for s in self.structures.values():
            for m in s.members:
                if self.sid[m] != s.sid:
                    out.append(f"module {m} is listed in structure {s.sid} but marked {self.sid[m]}")
                want = np.array(s.origin) + self.node_cell[self.node[m]]
                if np.max(np.abs(self.pos[m] - want)) > 1e-6:
                    out.append(f"module {m} is not at its embedding cell")
            for a, b in s.edges:
                d = self.pos[b] - self.pos[a]
                if abs(abs(d[0]) + abs(d[1]) - 1.0) > 1e-6 or min(abs(d[0]), abs(d[1])) > 1e-6:
                    out.append(f"docked pair {a}-{b} is not in adjacent cells")
                    continue
                k = port_between((0, 0), (int(round(d[0])), int(round(d[1]))))
                if not (self.port_used[a, k] and self.port_used[b, (k + 2) % 4]):
                    out.append(f"docked pair {a}-{b} is not at facing ports")
                ea = self.node_cell[self.node[b]] - self.node_cell[self.node[a]]
                if not np.allclose(ea, d):
                    out.append(f"docked pair {a}-{b} differs from the embedding")
                if not any(set(e) == {self.rs.target.nodes[self.node[a]], self.rs.target.nodes[self.node[b]]}
                           for e in self.rs.target.edges):
                    out.append(f"docked pair {a}-{b} is not a target edge")
        return out


class _Field:
    """A planned path: lattice distances (in lattice steps) to the approach point."""

    __slots__ = ("base", "dist", "goal")

    def __init__(self, base: F64, dist: F64, goal: F64) -> None:
        self.base = base
        self.dist = dist
        self.goal = goal

    def waypoint(self, at: F64) -> F64 | None:
        """Where to steer from ``at``: of the reachable lattice points within LOOKAHEAD, the
        one nearest the goal along the plan (ties: the nearest to ``at``); the goal itself
        once it is that close (None: nothing of the plan is within reach)."""
        if float(np.hypot(*(at - self.goal))) <= LOOKAHEAD:
            return np.asarray(self.goal, dtype=np.float64)
        nx, ny = self.dist.shape
        rel = (at - self.base) / PLAN_H
        r = LOOKAHEAD / PLAN_H
        lo = np.maximum(np.floor(rel - r).astype(np.int64), 0)
        hi = np.minimum(np.ceil(rel + r).astype(np.int64) + 1, (nx, ny))
        if np.any(lo >= hi):
            return None
        sub = self.dist[lo[0]:hi[0], lo[1]:hi[1]]
        ii = np.arange(lo[0], hi[0])[:, None] - rel[0]
        jj = np.arange(lo[1], hi[1])[None, :] - rel[1]
        d2 = ii * ii + jj * jj
        score = np.where(d2 <= r * r, sub, np.inf)
        if not np.isfinite(score).any():
            return None
        score = score + 1e-3 * d2  # ties: the nearest
        m = np.unravel_index(int(np.argmin(score)), score.shape)
        return np.asarray(self.base + PLAN_H * np.array([lo[0] + m[0], lo[1] + m[1]]), dtype=np.float64)


class _SeedView:
    """The structures as the arrays ggc.sim.engine's broadcast decisions read."""

    def __init__(self, world: World, sids: list[int]) -> None:
        self.n = len(sids)
        self._rng = world.rng
        ss = [world.structures[s] for s in sids]
        self.cseed = np.array([1 if s.seed else 0 for s in ss], dtype=np.int32)
        self.csize = np.array([len(s.members) for s in ss], dtype=np.int32)
        self.cdecomp = np.zeros(self.n, dtype=np.int32)

    def next_double(self) -> float:
        return float(self._rng.random())


def _overlap(pa: F64, ba: B, pb: F64, bb: B) -> B:
    """Whether footprints overlap (discs of radius R_DISC, or axis-aligned unit squares)."""
    d = np.abs(pa - pb)
    both_box = ba & bb
    both_disc = ~ba & ~bb
    box_box = (d[:, 0] < 1.0 - _EPS) & (d[:, 1] < 1.0 - _EPS)
    disc_disc = d[:, 0] ** 2 + d[:, 1] ** 2 < (2 * R_DISC) ** 2 - _EPS
    gx = np.maximum(d[:, 0] - 0.5, 0.0)
    gy = np.maximum(d[:, 1] - 0.5, 0.0)
    disc_box = gx * gx + gy * gy < R_DISC ** 2 - _EPS
    return np.where(both_box, box_box, np.where(both_disc, disc_disc, disc_box))


Recorder = Callable[[World], None]
