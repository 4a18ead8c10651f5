"""Docking in the reference controller: what a wanderer's camera sees, the request it sends, the
relay to a structure's growth point, the offer, the approach and the hello in contact.

The messages go through the world (:meth:`ggc.sim.kinematic.hal.Hal.send`), so the world's
loss and latency apply to them:

1. a wandering free module that sees (camera: range, field of view, occlusion) a module of a
   structure that can take one more module sends it a **join request** by radio; one that sees
   a stationary free module (the seed rule), a **seed request**;
2. the structure module picks one of the structure's docking offers (a growth point's free
   port, by rule weight, among those with room for the approach) and **relays** the request
   over the docked ports towards that growth point (without ``relay``: only a growth point
   seen by the camera answers, the thesis's procedure); a stationary module asked for a seed
   checks that the whole target has room there;
3. the growth point (or the stationary module, which squares up and holds still) reserves the
   port and sends the wanderer an **offer** by radio (or a **refusal**);
4. the wanderer drives to the approach point 1.25 beyond the docking cell (the world's GOTO:
   a path planned round every structure near the way), turns to face the port, squares up and
   slides in (STRAIGHT);
5. in contact it says **hello** over the port, again every :data:`HELLO_RETRY` s until the
   module it docks with fires the construction rule its label has for that port at that moment
   (the rule is chosen on contact) — then that module latches.

An attempt fails (counted in ``failed``) when the target leaves its structure, the structure
starts to decompose or is complete, the port gets used, or ``approach_timeout`` passes; a
wanderer already sliding in backs out. An offer not taken within the request timeout (its
message lost, or the wanderer gone) is withdrawn (counted in ``withdrawn``).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterator, Sequence

import numpy as np

from ggc.layout.grid import STEP
from ggc.sim.kinematic.assembly import Assembly, DockingTables, Structure
from ggc.sim.kinematic.collision import R_DISC
from ggc.sim.kinematic.hal import ARRIVED, GOTO, HOLD, RADIO, STOP, STRAIGHT, WANDER, Hal, contact
from ggc.sim.kinematic.hal import LEAVE as DRIVE_LEAVE
from ggc.sim.kinematic.params import DOCK_ROOM, KinematicParams
from ggc.sim.kinematic.state import APPROACH, DOCKIN, F64, LEAVE, Modules, W, X

__all__ = ["APPROACH_OFFSET", "WALL_MARGIN", "WALL_MARGIN_LOOSE", "HELLO_RETRY", "REFUSE_BACKOFF",
           "JOIN_REQUEST", "SEED_REQUEST", "RELAY", "OFFER", "REFUSE", "HELLO", "Docking", "Claims",
           "Occupancy", "target_within_walls", "target_clear_of"]

#: The approach point lies this far beyond the docking cell's centre, on the port axis.
APPROACH_OFFSET = 1.25
#: Free space a seed's whole target must leave to the walls (units): with ``seed_room``, room for
#: the approach point beyond its outermost cells (a disc APPROACH_OFFSET beyond a cell's centre);
#: without, one unit.
WALL_MARGIN = DOCK_ROOM
WALL_MARGIN_LOOSE = 1.0
#: How often a module in its docking cell says hello again while it waits (s).
HELLO_RETRY = 0.5
#: How long a refused wanderer waits before it asks again (s).
REFUSE_BACKOFF = 1.0

#: Message kinds (the first payload byte; assembly.PROPOSE is 7).
JOIN_REQUEST, SEED_REQUEST, RELAY, OFFER, REFUSE, HELLO = 1, 2, 3, 4, 5, 6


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


class Occupancy:
    """Where the structure modules are (they never move): a dictionary of unit cells, so that
    the docking-room checks look at the few modules nearby."""

    def __init__(self) -> None:
        self.cells: dict[tuple[int, int], list[tuple[int, float, float]]] = {}

    def add(self, i: int, x: float, y: float) -> None:
        self.cells.setdefault((math.floor(x), math.floor(y)), []).append((i, x, y))

    def remove(self, i: int, x: float, y: float) -> None:
        key = (math.floor(x), math.floor(y))
        rows = [row for row in self.cells.get(key, []) if row[0] != i]
        if rows:
            self.cells[key] = rows
        else:
            self.cells.pop(key, None)

    def near(self, x: float, y: float, r: float) -> Iterator[tuple[float, float]]:
        """Centres of the structure modules within r (per axis) of (x, y), and a few more."""
        for cx in range(math.floor(x - r), math.floor(x + r) + 1):
            for cy in range(math.floor(y - r), math.floor(y + r) + 1):
                for _, px, py in self.cells.get((cx, cy), ()):
                    yield px, py

    def cell_taken(self, x: float, y: float) -> bool:
        """Whether a structure module overlaps the unit cell centred at (x, y)."""
        return any(abs(px - x) < 0.5 and abs(py - y) < 0.5 for px, py in self.near(x, y, 1.0))

    def disc_touches(self, x: float, y: float) -> bool:
        """Whether a turning module's disc at (x, y) would overlap a structure module."""
        for px, py in self.near(x, y, 0.5 + R_DISC):
            gx, gy = max(abs(px - x) - 0.5, 0.0), max(abs(py - y) - 0.5, 0.0)
            if gx * gx + gy * gy < R_DISC ** 2:
                return True
        return False


class Claims:
    """The origins of the targets already claimed (every structure's, every seed's under way),
    bucketed so that a seed-room check looks at the claims within reach only."""

    def __init__(self, node_cell: F64, gap: float) -> None:
        self.bucket = float(node_cell.max(axis=0).max() - node_cell.min(axis=0).min()) + 2.0 + gap
        self.where: dict[Hashable, tuple[tuple[int, int], F64]] = {}
        self.buckets: dict[tuple[int, int], dict[Hashable, F64]] = {}

    def _key(self, origin: F64) -> tuple[int, int]:
        return (math.floor(origin[0] / self.bucket), math.floor(origin[1] / self.bucket))

    def add(self, key: Hashable, origin: F64) -> None:
        b = self._key(origin)
        self.where[key] = (b, origin)
        self.buckets.setdefault(b, {})[key] = origin

    def remove(self, key: Hashable) -> None:
        got = self.where.pop(key, None)
        if got is not None:
            rows = self.buckets[got[0]]
            del rows[key]
            if not rows:
                del self.buckets[got[0]]

    def near(self, origin: F64) -> list[F64]:
        """The claimed origins that could come within reach of a target at ``origin``, in the
        order they were claimed within each bucket."""
        bx, by = self._key(origin)
        out: list[F64] = []
        for kx in (bx - 1, bx, bx + 1):
            for ky in (by - 1, by, by + 1):
                out.extend(self.buckets.get((kx, ky), {}).values())
        return out


class Docking:
    """The docking requests, offers and attempts of one world (module ``i``'s attempt in the
    ``a_*`` arrays of :class:`~ggc.sim.kinematic.state.Modules`)."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator,
                 side: float, tables: DockingTables, node_cell: F64, assembly: Assembly, hal: Hal,
                 claims: Claims, occupancy: Occupancy, request_timeout: float) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.side = side
        self.tables = tables
        self.node_cell = node_cell
        self.assembly = assembly
        self.hal = hal
        self.claims = claims
        self.occupancy = occupancy
        self.request_timeout = request_timeout
        self.failed = 0
        self.withdrawn = 0
        #: The modules with an attempt (offered or under way) on each structure.
        self.by_sid: dict[int, set[int]] = {}

    # -- the camera and the requests ---------------------------------------------------------
    def sense(self, now: float) -> None:
        """Every wandering free module with nothing asked and nothing offered looks at what its
        camera sees and asks the nearest module that may take it: a structure module first,
        else a stationary free module (the seed rule)."""
        m, hal = self.m, self.hal
        rows = np.nonzero((hal.cam_n > 0) & (m.beh == W) & (m.sid < 0) & (m.a_target < 0)
                          & (m.asked_until <= now) & (hal.box == 0))[0]
        if not len(rows):
            return
        k = hal.cam_who.shape[1]
        who = hal.cam_who[rows]
        valid = np.arange(k)[None, :] < hal.cam_n[rows][:, None]
        safe = np.where(valid, who, 0)
        joins = valid & self.assembly.accepting[safe]
        seeds = np.zeros_like(joins)
        if self.tables.seed_rules:
            seeds = (valid & (m.beh[safe] == X) & (m.sid[safe] < 0) & (m.held_by[safe] < 0)
                     & (m.a_target[safe] < 0) & (hal.box[safe] == 0))
        for r in np.nonzero(joins.any(axis=1) | seeds.any(axis=1))[0]:
            i = int(rows[r])
            if joins[r].any():
                j, kind = int(who[r, int(np.argmax(joins[r]))]), JOIN_REQUEST
            else:
                j, kind = int(who[r, int(np.argmax(seeds[r]))]), SEED_REQUEST
            hal.send(i, RADIO, hal.pack("<B", kind), dst=j)
            m.asked_until[i] = now + self.request_timeout

    # -- answering ------------------------------------------------------------------------------
    def on_join_request(self, j: int, i: int, now: float) -> None:
        """Structure module j is asked by wanderer i: it picks an offer of its structure (only its
        own without ``relay``) with room for the approach and relays it to the growth point."""
        m = self.m
        s = self.assembly.structures.get(int(m.sid[j]))
        if s is not None:
            self.assembly.fresh(s, now)
        if s is None or not self.assembly.accepting[j]:
            self._refuse(j, i, now)
            return
        cands = [o for o in s.offers if (self.p.relay or o[0] == j) and self.port_open(o[0], o[3])]
        if not cands:
            self._refuse(j, i, now)
            return
        if len(cands) > 1:
            ws = np.array([c[4] for c in cands])
            pick = int(np.searchsorted(np.cumsum(ws), self.rng.random() * ws.sum(), side="right"))
            g, r, _, d, _ = cands[min(pick, len(cands) - 1)]
        else:
            g, r, _, d, _ = cands[0]
        self.on_relay(j, i, g, r, d, now)

    def on_relay(self, k: int, i: int, g: int, r: int, d: int, now: float) -> None:
        """Member k holds wanderer i's request for growth point g's port d: it passes it on
        towards g, or, being g, offers the port."""
        s = self.assembly.structures.get(int(self.m.sid[k]))
        if s is None:
            return
        port = self.assembly.route(s, g, k)
        if port == -1:
            self._offer_port(g, i, r, d, s, now)
        elif port >= 0:
            self.hal.send(k, port, self.hal.pack("<BxBxiiH", RELAY, d, i, g, r))

    def _offer_port(self, g: int, i: int, r: int, d: int, s: Structure, now: float) -> None:
        m = self.m
        self.assembly.fresh(s, now)
        ok = (not (s.decomposing or s.complete) and not m.port_used[g, d]
              and m.port_reserved[g, d] < 0 and self._free_to_dock(i)
              and any(dd == d and m.node[g] == self.tables.rule_node[rr][side]
                      for rr, side, dd, _ in self.tables.join[int(m.label[g])])
              and self.port_open(g, d))
        if not ok:
            self._refuse(g, i, now)
            return
        m.port_reserved[g, d] = i
        self.assembly.touch(s)
        self._offered(i, g, r, d, s.sid, now)
        self.hal.send(g, RADIO, self.hal.pack("<B", OFFER), dst=i)

    def on_seed_request(self, j: int, i: int, now: float) -> None:
        """Stationary free module j is asked by wanderer i for a seed: it picks a seed rule (by
        weight) whose target has room here and whose port has room for the approach, squares up
        and holds still, and offers the port."""
        m, hal = self.m, self.hal
        if not (m.beh[j] == X and m.sid[j] < 0 and m.held_by[j] < 0 and m.a_target[j] < 0
                and hal.box[j] == 0 and self._free_to_dock(i)):
            self._refuse(j, i, now)
            return
        cands = [(r, d, w) for r, d, w in self.tables.seed_rules if self.target_fits(j, r) and self.port_open(j, d)]
        if not cands:
            self._refuse(j, i, now)
            return
        if len(cands) > 1:
            ws = np.array([c[2] for c in cands])
            pick = int(np.searchsorted(np.cumsum(ws), self.rng.random() * ws.sum(), side="right"))
            r, d, _ = cands[min(pick, len(cands) - 1)]
        else:
            r, d, _ = cands[0]
        m.held_by[j] = i
        hal.drive(j, HOLD)
        self._offered(i, j, r, d, -1, now)
        self.claims.add(("a", i), self._seed_origin(j, r))
        hal.send(j, RADIO, hal.pack("<B", OFFER), dst=i)

    def _free_to_dock(self, i: int) -> bool:
        m = self.m
        return bool(m.sid[i] < 0 and m.a_target[i] < 0 and (m.beh[i] == W or m.beh[i] == X))

    def _offered(self, i: int, j: int, r: int, d: int, sid: int, now: float) -> None:
        m = self.m
        step = np.array(STEP[d], dtype=np.float64)
        cell = np.array((self.hal.x[j], self.hal.y[j])) + step
        m.a_target[i] = j
        m.a_rule[i] = r
        m.a_dir[i] = d
        m.a_cell[i] = cell
        m.a_point[i] = cell + APPROACH_OFFSET * step
        m.a_deadline[i] = now + self.request_timeout
        m.a_sid[i] = sid
        m.a_hello[i] = 0.0
        if sid >= 0:
            self.by_sid.setdefault(sid, set()).add(i)

    def _refuse(self, j: int, i: int, now: float) -> None:
        self.hal.send(j, RADIO, self.hal.pack("<B", REFUSE), dst=i)

    def on_refuse(self, i: int, now: float) -> None:
        """Wanderer i was refused: it may ask again after REFUSE_BACKOFF."""
        if self.m.a_target[i] < 0:
            self.m.asked_until[i] = now + REFUSE_BACKOFF

    def on_offer(self, i: int, j: int, now: float) -> None:
        """Wanderer i is offered the port of module j: it starts its approach if it is still free
        and the offer stands (else the offer is withdrawn)."""
        m = self.m
        if m.a_target[i] != j or m.beh[i] not in (W, X) or m.sid[i] >= 0:
            return
        if not self.attempt_valid(i):
            self.withdraw(i)
            return
        m.beh[i] = APPROACH
        m.a_deadline[i] = now + self.p.approach_timeout
        d = int(m.a_dir[i])
        self.hal.drive(i, GOTO, float(m.a_point[i, 0]), float(m.a_point[i, 1]),
                       math.atan2(-STEP[d][1], -STEP[d][0]))

    # -- seed room and docking room ------------------------------------------------------------
    def _seed_origin(self, j: int, r: int) -> F64:
        return np.array((self.hal.x[j], self.hal.y[j])) - self.node_cell[self.tables.rule_node[r][0]]

    def port_open(self, j: int, d: int) -> bool:
        """Whether module j's port d can be docked at: its docking cell inside the arena and
        not occupied by a structure, and room for a disc at the approach point."""
        cx, cy = float(self.hal.x[j]) + STEP[d][0], float(self.hal.y[j]) + STEP[d][1]
        px, py = cx + APPROACH_OFFSET * STEP[d][0], cy + APPROACH_OFFSET * STEP[d][1]
        side = self.side
        if not (0.5 <= cx <= side - 0.5 and 0.5 <= cy <= side - 0.5
                and R_DISC <= px <= side - R_DISC and R_DISC <= py <= side - R_DISC):
            return False
        return not (self.occupancy.cell_taken(cx, cy) or self.occupancy.disc_touches(px, py))

    def target_fits(self, j: int, r: int) -> bool:
        """Whether a seed started by module j with rule r leaves room for the whole target: in
        the arena (a choice: a module too close to a wall does not start a seed, since the
        structure could never be finished there) and, if ``seed_room`` is on, clear of every
        claimed target (structures never move, so two overlapping targets could not both be
        finished)."""
        origin = self._seed_origin(j, r)
        margin = WALL_MARGIN if self.p.seed_room else WALL_MARGIN_LOOSE
        if not target_within_walls(origin + self.node_cell, self.side, margin):
            return False
        return not self.p.seed_room or target_clear_of(origin, self.node_cell, self.p.seed_gap,
                                                       self.claims.near(origin))

    # -- during and after an attempt ---------------------------------------------------------
    def attempt_valid(self, i: int) -> bool:
        """Whether module i's docking attempt can still succeed: the target is still in the
        same structure, which neither decomposes nor is complete, and the port is free (or,
        for a seed, the stationary module is still held for i). The target's label may change
        meanwhile (RSGP's communication rules move the growth point back and forth): the rule
        is chosen on contact."""
        m = self.m
        j = int(m.a_target[i])
        if j < 0 or not self.hal.alive[j]:
            return False
        if m.a_sid[i] >= 0:
            s = self.assembly.structures.get(int(m.a_sid[i]))
            if s is None or m.sid[j] != m.a_sid[i]:
                return False
            return not (s.decomposing or s.complete or m.port_used[j, int(m.a_dir[i])])
        return bool(m.held_by[j] == i and m.sid[j] < 0)

    def arrivals(self, now: float) -> None:
        """Approaching modules that reached their approach point slide in; those that reached
        their docking cell say hello (and again every HELLO_RETRY s while they wait)."""
        m, hal = self.m, self.hal
        arrived = (hal.flags & ARRIVED) != 0
        at_point = np.nonzero(arrived & (m.beh == APPROACH))[0]
        in_cell = np.nonzero((m.beh == DOCKIN) & (arrived | ((m.a_hello > 0) & (m.a_hello <= now))))[0]
        for ii in at_point:
            i = int(ii)
            m.beh[i] = DOCKIN
            hal.drive(i, STRAIGHT, float(m.a_cell[i, 0]), float(m.a_cell[i, 1]))
        for ii in in_cell:
            i = int(ii)
            port = (int(m.a_dir[i]) + 2) % 4
            if not contact(hal.ports[i:i + 1], port)[0]:
                self.abort(i)
                continue
            hal.send(i, port, hal.pack("<B", HELLO))
            m.a_hello[i] = now + HELLO_RETRY

    def on_hello(self, j: int, i: int) -> None:
        """Module j hears module i in contact: it fires the construction rule its label has for
        that port now, if any (else i waits in contact)."""
        m = self.m
        if m.a_target[i] != j or m.beh[i] != DOCKIN or not self.attempt_valid(i):
            return
        r = self.contact_rule(i)
        if r < 0:
            return
        d = int(m.a_dir[i])
        self.release(i)
        self.assembly.attach(i, j, r, d)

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

    def expire(self, now: float) -> None:
        """Attempts past their deadline fail; offers not taken in time are withdrawn."""
        m = self.m
        late = (m.a_target >= 0) & (m.a_deadline < now)
        for ii in np.nonzero(late)[0]:
            i = int(ii)
            if m.beh[i] in (APPROACH, DOCKIN):
                self.abort(i)
            else:
                self.withdraw(i)

    def check_structures(self, sids: Sequence[int]) -> None:
        """The attempts on structures that changed or went this step fail where they can no
        longer succeed."""
        m = self.m
        for sid in sids:
            for i in sorted(self.by_sid.get(sid, ())):
                if m.a_sid[i] == sid and m.a_target[i] >= 0 and not self.attempt_valid(i):
                    if m.beh[i] in (APPROACH, DOCKIN):
                        self.abort(i)
                    else:
                        self.withdraw(i)

    def release(self, i: int) -> None:
        """End module i's attempt: free the reserved port, or let the held seed module go back
        to being stationary."""
        m, hal = self.m, self.hal
        j = int(m.a_target[i])
        d = int(m.a_dir[i])
        sid = int(m.a_sid[i])
        if sid >= 0:
            self.by_sid.get(sid, set()).discard(i)
        if j >= 0 and m.port_reserved[j, d] == i:
            m.port_reserved[j, d] = -1
            s = self.assembly.structures.get(int(m.sid[j]))
            if s is not None:
                self.assembly.touch(s)
        if j >= 0 and m.held_by[j] == i:
            m.held_by[j] = -1
            if hal.alive[j] and m.sid[j] < 0:
                m.beh[j] = X
                m.timer[j] = self.rng.uniform(*self.p.stationary_time)
                hal.drive(j, STOP)
        if sid < 0:
            self.claims.remove(("a", i))
        m.a_target[i] = -1
        m.a_hello[i] = 0.0

    def withdraw(self, i: int) -> None:
        """An offer to module i that it did not take is withdrawn."""
        self.withdrawn += 1
        self.release(i)

    def abort(self, i: int) -> None:
        """Module i's attempt fails: one in or at its docking port backs out along the port's
        axis, one still approaching wanders off from where it is."""
        m, hal = self.m, self.hal
        self.failed += 1
        was_in = m.beh[i] == DOCKIN
        self.release(i)
        if was_in:
            m.beh[i] = LEAVE
            hal.drive(i, DRIVE_LEAVE, arg=int(m.a_dir[i]))
        else:
            m.beh[i] = W
            m.timer[i] = self.rng.uniform(*self.p.wander_time)
            hal.drive(i, WANDER)

    def killed(self, k: int) -> None:
        """Module k is gone: its own attempt ends, and so do the attempts on it."""
        m = self.m
        if m.a_target[k] >= 0:
            self.release(k)
        for i in np.nonzero(m.a_target == k)[0]:
            ii = int(i)
            if m.beh[ii] in (APPROACH, DOCKIN):
                self.abort(ii)
            else:
                self.withdraw(ii)
