"""Motion: free modules alternate wandering (W) and standing still (X); each step every free
module proposes a move — a differential drive with a heading random walk, steering to its
docking pose along its plan, or sliding into or out of a port — and, once the moves are
resolved (:func:`ggc.sim.kinematic.collision.reject_overlapping_moves`), the behaviours that
the new positions complete move on.
"""

from __future__ import annotations

import math

import numpy as np

from ggc.layout.grid import STEP
from ggc.sim.kinematic.collision import R_DISC, footprint_clear
from ggc.sim.kinematic.docking import APPROACH_OFFSET, Docking
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import APPROACH, DOCKIN, F64, LEAVE, B, Modules, W, X

__all__ = ["APPROACH_TOL", "REPLAN_BLOCKED", "Motion"]

#: How close to the approach point counts as there.
APPROACH_TOL = 0.2
#: Steps an approaching module may be blocked before it plans its path again.
REPLAN_BLOCKED = 15


class Motion:
    """The moves of one world's free modules (structures never move)."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator,
                 side: float, docking: Docking) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.side = side
        self.docking = docking

    def start_idle(self) -> None:
        """Every module starts wandering or stationary (even odds), with a random time left."""
        m, n = self.m, self.m.n
        wander = self.rng.random(n) < 0.5
        m.beh[:] = np.where(wander, W, X)
        m.timer[:] = np.where(wander, self.rng.uniform(*self.p.wander_time, n),
                              self.rng.uniform(*self.p.stationary_time, n))

    def timers(self, dt: float) -> None:
        """Free idle modules whose time in W or X has run out switch to the other."""
        m = self.m
        m.timer -= dt
        free_idle = (m.sid < 0) & ((m.beh == W) | (m.beh == X)) & (m.held_by < 0)
        flip = free_idle & (m.timer <= 0)
        if flip.any():
            to_x = flip & (m.beh == W)
            to_w = flip & (m.beh == X)
            m.beh[to_x] = X
            m.beh[to_w] = W
            m.timer[to_x] = self.rng.uniform(*self.p.stationary_time, int(to_x.sum()))
            m.timer[to_w] = self.rng.uniform(*self.p.wander_time, int(to_w.sum()))

    # -- proposals ------------------------------------------------------------------------
    def propose(self, dt: float, now: float) -> tuple[F64, F64, B]:
        """The moves every free module would make over ``dt``: new positions, headings and
        footprints (copies; the module arrays keep the current ones). An attempt found
        invalid or past its deadline is aborted here."""
        m, p = self.m, self.p
        pos = m.pos.copy()
        th = m.th.copy()
        box = m.box.copy()
        free = m.sid < 0
        wand = free & (m.beh == W) & ~m.box
        if wand.any():
            k = int(wand.sum())
            turn = self.rng.normal(0.0, p.turn_noise * math.sqrt(dt), k)
            bounce = m.bounced[wand]
            turn = np.where(bounce, self.rng.uniform(-math.pi, math.pi, k), turn)
            th[wand] = m.th[wand] + turn
            step = p.speed * dt
            pos[wand, 0] += step * np.cos(th[wand])
            pos[wand, 1] += step * np.sin(th[wand])
        # Idle squares (released seed targets, modules done leaving) return to discs when clear.
        idle_box = free & m.box & ((m.beh == W) | (m.beh == X)) & (m.held_by < 0)
        box[idle_box] = False
        for i in np.nonzero(free & ((m.beh == APPROACH) | (m.beh == DOCKIN) | (m.beh == LEAVE)))[0]:
            self._propose_one(int(i), dt, now, pos, th, box)
        m.bounced[:] = False
        return pos, th, box

    def _propose_one(self, i: int, dt: float, now: float, pos: F64, th: F64, box: B) -> None:
        m, p = self.m, self.p
        b = m.beh[i]
        if b == LEAVE:
            if m.l_slid[i] >= 0.25 and footprint_clear(m.pos, m.box, self.side, i, m.pos[i], False):
                box[i] = False  # out of the port and clear: a disc again, free to turn
                return
            d = int(m.l_dir[i])
            pos[i] += p.speed * dt * np.array(STEP[d], dtype=np.float64)
            return
        if b in (APPROACH, DOCKIN) and (not self.docking.attempt_valid(i) or now > m.a_deadline[i]):
            self.docking.abort(i)
            if m.beh[i] == LEAVE:
                pos[i] = m.pos[i]
            return
        if b == APPROACH:
            v = m.a_point[i] - m.pos[i]
            dist = float(np.hypot(*v))
            goal = self.waypoint(i)
            if dist <= APPROACH_TOL:
                d = int(m.a_dir[i])
                want = math.atan2(-STEP[d][1], -STEP[d][0])
                err = (want - m.th[i] + math.pi) % (2 * math.pi) - math.pi
                if abs(err) <= p.turn_rate * dt:
                    pos[i] = m.a_point[i]
                    th[i] = want
                    box[i] = True  # square to the port: slides in from here
                else:
                    th[i] = m.th[i] + math.copysign(p.turn_rate * dt, err)
                return
            v = goal - m.pos[i]
            gdist = float(np.hypot(*v))
            want = math.atan2(v[1], v[0])
            err = (want - m.th[i] + math.pi) % (2 * math.pi) - math.pi
            turn = max(-p.turn_rate * dt, min(p.turn_rate * dt, err))
            th[i] = m.th[i] + turn
            if m.bounced[i]:  # blocked last step: a random detour
                th[i] = m.th[i] + self.rng.uniform(-1.5, 1.5)
                err = 0.0
            if abs(err) < 0.35:  # else turn on the spot (a differential drive can)
                stepv = min(p.speed * dt, gdist)
                pos[i] = m.pos[i] + stepv * np.array([math.cos(th[i]), math.sin(th[i])])
            return
        # DOCKIN: slide along the axis into the docking cell.
        v = m.a_cell[i] - m.pos[i]
        dist = float(np.hypot(*v))
        stepv = min(p.speed * dt, dist)
        if dist > 0:
            pos[i] = m.pos[i] + v * (stepv / dist)
        if dist - stepv < 1e-6:
            pos[i] = m.a_cell[i]

    def waypoint(self, i: int) -> F64:
        """Where approaching module i steers now: along its planned path when it is docking
        with a structure (planned again after REPLAN_BLOCKED steps blocked), else (a seed's
        stationary module) round the target module."""
        m = self.m
        f = self.docking.fields.get(i)
        if f is not None:
            if m.bounced[i]:
                m.a_blocked[i] += 1
                if m.a_blocked[i] >= REPLAN_BLOCKED:  # something in the way: plan again
                    m.a_blocked[i] = 0
                    f = self.docking.plan(i)
            else:
                m.a_blocked[i] = 0
            wp = f.waypoint(m.pos[i])
            if wp is not None:
                return wp
        return self._waypoint_round(i)

    def _waypoint_round(self, i: int) -> F64:
        """Where an approaching module steers now: straight to the approach point once it is
        in front of the port, else first out to the side of the target and round it (so that
        it does not push against the target it wants to reach)."""
        m = self.m
        d = int(m.a_dir[i])
        u = np.array(STEP[d], dtype=np.float64)
        q = np.array((-u[1], u[0]))
        j = int(m.a_target[i])
        rel = m.pos[i] - m.pos[j]
        a, lat = float(rel @ u), float(rel @ q)
        front = 1.0 + APPROACH_OFFSET
        if a >= front - 0.6 or abs(lat) < 0.3 and a > 1.5:
            return np.asarray(m.a_point[i], dtype=np.float64)
        lo, hi = R_DISC + 0.05, self.side - R_DISC - 0.05
        for side in ((1.0, -1.0) if lat >= 0 else (-1.0, 1.0)):
            if abs(lat) < 1.9 or side * lat < 0:
                wp = m.pos[j] + max(a, -1.0) * u + side * 2.1 * q
            else:
                wp = m.pos[j] + front * u + side * 2.1 * q
            if lo <= wp[0] <= hi and lo <= wp[1] <= hi:
                return np.asarray(wp, dtype=np.float64)
        return np.asarray(m.a_point[i], dtype=np.float64)

    # -- after the moves ------------------------------------------------------------------
    def after_motion(self, moved: F64) -> None:
        """With the resolved moves applied (``moved``: distance per module): an approaching
        module squared to its port slides in, one in its docking cell makes contact, a leaving
        one out of its port wanders off, one blocked for 2 s tries another way out."""
        m = self.m
        for ii in np.nonzero((m.sid < 0) & ((m.beh == APPROACH) | (m.beh == DOCKIN) | (m.beh == LEAVE)))[0]:
            i = int(ii)
            b = m.beh[i]
            if b == APPROACH and m.box[i]:
                m.beh[i] = DOCKIN
            elif b == DOCKIN and np.array_equal(m.pos[i], m.a_cell[i]):
                self.docking.on_contact(i)
            elif b == LEAVE:
                if not m.box[i]:
                    m.beh[i] = W
                    m.timer[i] = self.rng.uniform(*self.p.wander_time, 1)[0]
                elif moved[i] > 0:
                    m.l_slid[i] += moved[i]
                    m.l_stuck[i] = 0.0
                else:
                    m.l_stuck[i] += self.p.dt
                    if m.l_stuck[i] > 2.0:  # blocked: another way out, towards the middle
                        c = self.side / 2 - m.pos[i]
                        w = np.array([max(0.1, float(c @ np.array(st)) + 1.0) for st in STEP])
                        w[int(m.l_dir[i])] = 0.0
                        m.l_dir[i] = int(np.searchsorted(np.cumsum(w), self.rng.random() * w.sum(),
                                                         side="right").clip(0, 3))
                        m.l_stuck[i] = 0.0
