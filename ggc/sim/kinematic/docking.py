"""Sensing and docking: what a wandering module's camera sees, which docking attempt it starts,
whether the attempt is still worth pursuing, and the construction rule it fires on contact
(docs/kinematic.md, Sensing and Docking).

A module sees module centres within ``sensor_range`` of its front face and within the field of
view (the :data:`SEEN` nearest). Seeing any module of a structure with a growth point, it is
told (a message relayed over the docked connections) where the growth point's free ports are
and plans a path to one; seeing a stationary free module, it may start a seed there if the
whole target has room. Joining comes before seeding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree  # type: ignore[import-untyped]

from ggc.layout.grid import STEP
from ggc.sim.kinematic.assembly import Assembly, DockingTables
from ggc.sim.kinematic.collision import R_DISC, cell_occupied_by_structure, disc_touches_structure
from ggc.sim.kinematic.params import DOCK_ROOM, KinematicParams
from ggc.sim.kinematic.planning import PathField, plan_path
from ggc.sim.kinematic.state import APPROACH, DOCKIN, F64, B, Modules, W, X

__all__ = ["APPROACH_OFFSET", "WALL_MARGIN", "WALL_MARGIN_LOOSE", "SEEN", "Docking",
           "target_within_walls", "target_clear_of"]

#: The approach point lies this far beyond the docking cell's centre, on the port axis.
APPROACH_OFFSET = 1.25
#: Free space a seed's whole target must leave to the walls (units): with ``seed_room``, room for
#: the approach point beyond its outermost cells (a disc APPROACH_OFFSET beyond a cell's centre);
#: without, one unit (the engine's margin before seed room was added).
WALL_MARGIN = DOCK_ROOM
WALL_MARGIN_LOOSE = 1.0
#: How many of the nearest interesting modules in range a camera considers per step.
SEEN = 6


def target_within_walls(cells: F64, side: float, margin: float) -> bool:
    """Whether unit cells centred at ``cells`` all keep ``margin`` from the walls of the
    ``side`` x ``side`` arena."""
    lo, hi = 0.5 + margin, side - 0.5 - margin
    return bool(cells.min() >= lo and cells.max() <= hi)


def target_clear_of(origin: F64, node_cell: F64, gap: float, claimed: Sequence[F64]) -> bool:
    """Whether the target placed at ``origin`` (cells ``origin + node_cell``) keeps ``gap``
    between its cells and those of the target placed at each of the ``claimed`` origins."""
    reach = 1.0 + gap
    ext = node_cell.max(axis=0) - node_cell.min(axis=0) + reach
    cells = origin + node_cell
    for o in claimed:
        if np.any(np.abs(o - origin) >= ext + 1e-9):
            continue
        other = o + node_cell
        d = np.abs(cells[:, None, :] - other[None, :, :])
        if np.any((d[..., 0] < reach - 1e-9) & (d[..., 1] < reach - 1e-9)):
            return False
    return True


class Docking:
    """The docking attempts of one world: started by :meth:`sense`, checked by
    :meth:`attempt_valid`, ended by :meth:`on_contact` (success), :meth:`abort` (counted in
    ``failed``) or :meth:`release`. ``fields`` holds the path plans of modules approaching a
    structure."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator,
                 side: float, tables: DockingTables, node_cell: F64, assembly: Assembly) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.side = side
        self.tables = tables
        self.node_cell = node_cell
        self.assembly = assembly
        self.fields: dict[int, PathField] = {}
        self.failed = 0

    # -- sensing --------------------------------------------------------------------------
    def interesting(self) -> B:
        """Modules worth docking with: every module of a structure that has a growth point (a
        member whose label has a construction rule with a free module) and is neither
        decomposing nor complete — the seen module relays the request to the growth point over
        the docked connections; only the growth points themselves without ``relay`` —, and
        stationary free modules (the seed rule) not already held for another docking."""
        m = self.m
        ok = np.zeros(m.n, dtype=bool)
        for s in self.assembly.structures.values():
            if s.dirty:
                self.assembly.refresh(s)
            if s.growth and not (s.decomposing or s.complete):
                ok[s.members if self.p.relay else s.growth] = True
        if self.tables.seed_rules:
            ok |= (m.sid < 0) & (m.beh == X) & (m.held_by < 0) & ~m.box
        return ok

    def sense(self, now: float) -> None:
        """Every wandering free module looks through its camera and may start a docking
        attempt with what it sees (in module order)."""
        m = self.m
        seekers = np.nonzero((m.beh == W) & (m.sid < 0) & ~m.box)[0]
        if not len(seekers):
            return
        interesting = self.interesting()
        if not interesting.any():
            return
        targets = np.nonzero(interesting)[0]
        cam = m.pos[seekers] + 0.5 * np.stack([np.cos(m.th[seekers]), np.sin(m.th[seekers])], axis=1)
        tree = cKDTree(m.pos[targets])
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
                v = m.pos[j] - cam[row]
                ang = math.atan2(v[1], v[0]) - m.th[i]
                ang = (ang + math.pi) % (2 * math.pi) - math.pi
                if abs(ang) > half_fov and float(np.hypot(*v)) > 1e-9:
                    continue
                seen.append(j)
            # (choice) Joining a structure comes before starting a new seed: structure modules
            # seen first (nearest first, one try per structure), then stationary free modules.
            tried: set[int] = set()
            done = False
            for j in seen:
                sj = int(m.sid[j])
                if sj >= 0 and sj not in tried:
                    tried.add(sj)
                    if self.begin(i, j, now):
                        done = True
                        break
            if not done:
                for j in seen:
                    if m.sid[j] < 0 and self.begin(i, j, now):
                        break

    # -- starting an attempt --------------------------------------------------------------
    def begin(self, i: int, j: int, now: float) -> bool:
        """Module i, wandering, has seen module j: start a docking attempt if a rule allows.

        j in a structure: j tells i (a message relayed over the structure's docked connections,
        the thesis's target robot that "determines the ideal location for the wandering robot")
        where the structure's growth points and their free ports are; i picks one (by rule
        weight, among those whose docking cell and approach point are clear) and plans a path
        round the structure to it. j a stationary free module: the seed rule."""
        m, t = self.m, self.tables
        cands: list[tuple[int, int, int, int, float]] = []  # (target module, rule, side, dir, w)
        if m.sid[j] >= 0:
            s = self.assembly.structures[int(m.sid[j])]
            for g in (s.growth if self.p.relay else [j] if j in s.growth else []):
                for r, side, d, w in t.join[int(m.label[g])]:
                    if (not m.port_used[g, d] and m.port_reserved[g, d] < 0
                            and m.node[g] == t.rule_node[r][side] and self.port_open(g, d)):
                        cands.append((g, r, side, d, w))
        elif m.held_by[j] < 0 and m.beh[j] == X and not m.box[j]:
            cands = [(j, r, 0, d, w) for r, d, w in t.seed_rules
                     if self.target_fits(j, r) and self.port_open(j, d)]
        if not cands:
            return False
        if len(cands) > 1:
            ws = np.array([c[4] for c in cands])
            pick = int(np.searchsorted(np.cumsum(ws), self.rng.random() * ws.sum(), side="right"))
            g, r, _, d, _ = cands[min(pick, len(cands) - 1)]
        else:
            g, r, _, d, _ = cands[0]
        j = g
        cell = m.pos[j] + np.array(STEP[d], dtype=np.float64)
        point = cell + APPROACH_OFFSET * np.array(STEP[d], dtype=np.float64)
        if m.sid[j] < 0:
            # A stationary free module becomes the seed's first module: it is held still and
            # squares up (its square lies inside its disc, so this overlaps nothing).
            m.held_by[j] = i
            m.box[j] = True
            m.th[j] = math.pi / 2
        else:
            m.port_reserved[j, d] = i
        m.beh[i] = APPROACH
        m.a_target[i] = j
        m.a_rule[i] = r
        m.a_dir[i] = d
        m.a_cell[i] = cell
        m.a_point[i] = point
        m.a_deadline[i] = now + self.p.approach_timeout
        m.a_sid[i] = m.sid[j]
        m.a_blocked[i] = 0
        self.fields.pop(i, None)
        if m.sid[j] >= 0:
            self.plan(i)
        return True

    def port_open(self, j: int, d: int) -> bool:
        """Whether module j's port d can be docked at: its docking cell inside the arena and
        not occupied by a structure, and room for a disc at the approach point."""
        m = self.m
        cell = m.pos[j] + np.array(STEP[d], dtype=np.float64)
        point = cell + APPROACH_OFFSET * np.array(STEP[d], dtype=np.float64)
        half = 0.5
        if not (half <= cell[0] <= self.side - half and half <= cell[1] <= self.side - half
                and R_DISC <= point[0] <= self.side - R_DISC and R_DISC <= point[1] <= self.side - R_DISC):
            return False
        return not (cell_occupied_by_structure(m.pos, m.sid, cell) or disc_touches_structure(m.pos, m.sid, point))

    def target_fits(self, j: int, r: int) -> bool:
        """Whether a seed started by module j with rule r leaves room for the whole target: in
        the arena (a choice: a module too close to a wall does not start a seed, since the
        structure could never be finished there) and, if ``seed_room`` is on, clear of every
        claimed target (:meth:`claimed_origins`; structures never move, so two overlapping
        footprints could not both be finished)."""
        origin = self.m.pos[j] - self.node_cell[self.tables.rule_node[r][0]]
        margin = WALL_MARGIN if self.p.seed_room else WALL_MARGIN_LOOSE
        if not target_within_walls(origin + self.node_cell, self.side, margin):
            return False
        return not self.p.seed_room or target_clear_of(origin, self.node_cell, self.p.seed_gap,
                                                       self.claimed_origins())

    def claimed_origins(self) -> list[F64]:
        """Origins of the targets already claimed: every structure's, and every seed's under way
        (a stationary module held for a seed)."""
        m = self.m
        origins = [np.array(st.origin) for st in self.assembly.structures.values()]
        for a in np.nonzero(((m.beh == APPROACH) | (m.beh == DOCKIN)) & (m.a_sid < 0) & (m.a_target >= 0))[0]:
            t = int(m.a_target[a])
            origins.append(m.pos[t] - self.node_cell[self.tables.rule_node[int(m.a_rule[a])][0]])
        return origins

    def plan(self, i: int) -> PathField:
        """Plan module i's path to its approach point round the target's structure (obstacles:
        structure modules and held, squared-up free modules; other free modules move and are
        left to the move rejection) and keep it in ``fields``."""
        m = self.m
        s = self.assembly.structures[int(m.sid[int(m.a_target[i])])]
        window = np.vstack([m.pos[s.members], m.pos[i][None, :]])
        obstacles = m.pos[(m.sid >= 0) | ((m.held_by >= 0) & m.box)]
        f = plan_path(m.a_point[i], window, obstacles, self.side)
        self.fields[i] = f
        return f

    # -- during and after an attempt ------------------------------------------------------
    def attempt_valid(self, i: int) -> bool:
        """Whether module i's docking attempt can still succeed: the target is still in the
        same structure, which neither decomposes nor is complete, and the port is free (or,
        for a seed, the stationary module is still held for i). The target's label may change
        meanwhile (RSGP's communication rules move the growth point back and forth): the rule
        is chosen on contact."""
        m = self.m
        j = int(m.a_target[i])
        if m.a_sid[i] >= 0:
            if m.sid[j] != m.a_sid[i]:
                return False
            s = self.assembly.structures[int(m.sid[j])]
            return not (s.decomposing or s.complete or m.port_used[j, int(m.a_dir[i])])
        return bool(m.held_by[j] == i and m.sid[j] < 0)

    def contact_rule(self, i: int) -> int:
        """The construction rule module i, in contact at its docking port, fires now (-1: the
        target's label has none for that port at the moment; i waits in contact)."""
        m = self.m
        j = int(m.a_target[i])
        if m.a_sid[i] < 0:
            return int(m.a_rule[i])
        d = int(m.a_dir[i])
        for r, side, dd, _ in self.tables.join[int(m.label[j])]:
            if dd == d and m.node[j] == self.tables.rule_node[r][side]:
                return r
        return -1

    def on_contact(self, i: int) -> None:
        """Module i is in its docking cell: fire the construction rule the target's label has
        for the port now, if any (else i waits in contact)."""
        m = self.m
        r = self.contact_rule(i)
        if r < 0:
            return
        m.a_rule[i] = r
        j = int(m.a_target[i])
        d = int(m.a_dir[i])
        self.release(i)
        self.assembly.attach(i, j, r, d)

    def release(self, i: int) -> None:
        """End module i's attempt: free the reserved port, or let the held seed module go back
        to being stationary; drop the plan."""
        m = self.m
        j = int(m.a_target[i])
        d = int(m.a_dir[i])
        if m.port_reserved[j, d] == i:
            m.port_reserved[j, d] = -1
        if m.held_by[j] == i:
            m.held_by[j] = -1
            m.beh[j] = X
            m.timer[j] = self.rng.uniform(*self.p.stationary_time, 1)[0]
        m.a_target[i] = -1
        self.fields.pop(i, None)

    def abort(self, i: int) -> None:
        """Module i's attempt fails: one sliding in backs out, one approaching wanders off."""
        m = self.m
        self.failed += 1
        was_in = m.beh[i] == DOCKIN
        self.release(i)
        if was_in:
            m.start_leaving(i, int(m.a_dir[i]))
        else:
            m.beh[i] = W
            m.timer[i] = self.rng.uniform(*self.p.wander_time, 1)[0]
            m.th[i] = m.th[i] + math.pi  # turn away from what it failed to reach
