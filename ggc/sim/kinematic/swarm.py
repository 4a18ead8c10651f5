"""The kinematic world that runs the compiled module controller (docs/kinematic.md, "The
firmware world"): every decision of every module comes from ``ggc_step_all`` (one call per
step for all modules, :mod:`ggc.sim.kinematic.controller`); the world is the HAL's other side.

One :meth:`SwarmWorld.step`:

1. the HAL's inputs: the clock, each module's pose, the progress of its drive command, which
   of its ports touch another module's face and which are latched, what its camera sees (LED
   colours, tags, bearings, ranges) and the messages due;
2. the controller steps every module;
3. the checks on what the modules did (no rule applied on one side only);
4. the connectors: a latch closes only where both halves consent (one asks, the other asks or
   has armed its port) and the faces touch; unlatching opens both halves;
5. the messages: on a latched port they arrive at the next step exactly when the latch still
   holds then; by radio they arrive ``latency`` later, each lost with probability ``loss``;
6. motion: the drive commands (wander, stop, hold, go to a docking pose round the structures,
   leave), moves that would overlap or leave the arena rejected;
7. the checks on the world (no overlap; every latch two-sided between touching faces; the
   states of every latched pair an edge the rule set can make).

``rng`` (a numpy generator seeded with the trial's seed) is the world's only source of
randomness; each module's controller has its own, seeded from it.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.ndimage import label  # type: ignore[import-untyped]
from scipy.sparse import coo_matrix  # type: ignore[import-untyped]
from scipy.sparse.csgraph import connected_components  # type: ignore[import-untyped]
from scipy.spatial import cKDTree  # type: ignore[import-untyped]

from ggc.layout.grid import STEP
from ggc.sim.kinematic.collision import (
    R_DISC,
    footprint_clear,
    overlapping_pairs,
    place_modules,
    reject_overlapping_moves,
)
from ggc.sim.kinematic.controller import (
    BROADCAST,
    DRIVE_CARRY,
    DRIVE_GOTO,
    DRIVE_HOLD,
    DRIVE_LEAVE,
    DRIVE_STOP,
    DRIVE_WANDER,
    HAL_IN,
    HAL_OUT,
    INBOX_MAX,
    RADIO,
    SEEN_MAX,
    STATUS_BUSY,
    STATUS_DONE,
    STATUS_FAILED,
    Config,
    Controller,
    check_assemblable,
)
from ggc.sim.kinematic.drive import (
    APPROACH_FAR,
    APPROACH_OFFSET,
    APPROACH_STEP,
    APPROACH_TOL,
    GOTO_STUCK,
    LEAVE_DIST,
    LEAVE_STUCK,
    LINE_FAR,
    LINE_LEGS,
    LINE_TRIES,
    PLAN_AROUND,
    REPLAN_BLOCKED,
    TOUCH_TOL,
    wander,
)
from ggc.sim.kinematic.native_world import NativeWorld
from ggc.sim.kinematic.neighbours import CellIndex, align_target
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.planning import LOOKAHEAD, PLAN_CLEAR, PLAN_MARGIN, PLAN_WIDEST, PathField, plan_path
from ggc.sim.kinematic.rigid import move_rigidly, plan_carry

__all__ = ["SwarmWorld", "InvariantError", "Breach", "Carry", "APPROACH_OFFSET"]

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]

_STEP = np.array(STEP, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Carry:
    """A pilot's CARRY command: its goal (the docking cell, units), the orientation it must
    reach (0-3), its docking port; the waypoints still ahead (None: not planned yet), how far
    the structure has turned towards the next quarter turn (rad), the steps it has been
    blocked since it last moved and how long it has been blocked in all (s)."""

    goal: tuple[float, float]
    o: int
    port: int
    path: tuple[tuple[float, float], ...] | None = None
    turned: float = 0.0
    blocked: int = 0
    stuck: float = 0.0


class InvariantError(AssertionError):
    """A world invariant failed (the first violation of a step)."""


@dataclass(frozen=True, slots=True)
class Breach:
    """What failed at which step, between which modules."""

    step: int
    what: str
    modules: tuple[int, ...]


def _heading_of(o: npt.NDArray[Any]) -> F64:
    """The heading (rad) of a module whose N port faces world direction ``o`` (0-3 = N E S W)."""
    return np.asarray(math.pi / 2 - (o % 4) * (math.pi / 2), dtype=np.float64)


def _orientation(th: F64) -> I64:
    return np.asarray(np.round((math.pi / 2 - th) / (math.pi / 2)).astype(np.int64) % 4)


def _wrap(a: F64) -> F64:
    return np.asarray((a + math.pi) % (2 * math.pi) - math.pi)


class SwarmWorld:
    """``n`` modules running ``controller`` in a ``side`` x ``side`` arena.

    ``loss`` (probability) and ``latency`` (s) apply to radio messages; ``radio_range`` (units,
    None: the whole arena) bounds broadcasts. ``check`` runs the invariant checks every step:
    ``"raise"`` stops at the first violation (:class:`InvariantError`), ``"record"`` collects
    them in ``violations``, ``"off"`` skips them. A rule set whose constructions the protocol
    cannot carry out is a :class:`~ggc.diagnostics.GgcError` (:func:`check_assemblable`).
    """

    def __init__(self, controller: Controller, n: int, params: KinematicParams, seed: int,
                 config: Config | None = None, loss: float = 0.0, latency: float = 0.0,
                 radio_range: float | None = None, check: str = "raise") -> None:
        if not 0.0 <= loss <= 1.0:
            raise ValueError(f"loss is a probability in [0, 1], not {loss}")
        if check not in ("raise", "record", "off"):
            raise ValueError(f"check is 'raise', 'record' or 'off', not {check!r}")
        check_assemblable(controller.tables)
        self.ctl = controller
        self.n = n
        self.p = params
        self.loss = loss
        self.latency_steps = max(0, int(round(latency / params.dt)))
        self.radio_range = radio_range
        self.check = check
        self.violations: list[Breach] = []
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.side = params.arena_side(n)
        self.time = 0.0
        self.steps = 0
        t = controller.tables
        self.n_nodes = 0
        #: (rule, role, state) -> the state afterwards, from the tables.
        self._after = {(e["rule"], e["role"], e["own"]): e["new_own"] for e in t["entries"]}
        self._connects = {e["rule"] for e in t["entries"] if e["action"] == "connect"}
        self._final_rules = {e["rule"] for e in t["entries"] if e["final"]}
        self.pos: F64 = place_modules(self.rng, n, self.side)
        self.th: F64 = self.rng.uniform(-math.pi, math.pi, n)
        self.box = np.zeros(n, dtype=bool)
        self.alive = np.ones(n, dtype=bool)
        #: link[i, p]: the module latched at own port p of i (-1: none).
        self.link = np.full((n, 4), -1, dtype=np.int64)
        self.distance = np.zeros(n)
        # The running drive command of each module and its progress.
        self.d_mode = np.full(n, DRIVE_STOP, dtype=np.int64)
        self.d_status = np.full(n, STATUS_BUSY, dtype=np.int64)
        self.d_goal = np.zeros((n, 2))
        self.d_o = np.zeros(n, dtype=np.int64)
        self.d_phase = np.zeros(n, dtype=np.int64)
        self.d_blocked = np.zeros(n, dtype=np.int64)
        self.d_stuck = np.zeros(n)
        self.d_slid = np.zeros(n)
        #: GOTO: the approach point lies d_reach (units) from the docking cell in world
        #: direction d_from.
        self.d_reach = np.full(n, APPROACH_OFFSET)
        self.d_from = np.zeros(n, dtype=np.int64)
        self.d_dir = np.zeros(n, dtype=np.int64)
        self.d_port = np.zeros(n, dtype=np.int64)
        #: GOTO along a corridor (:meth:`_corridor`): the slide's further legs outward from the
        #: first (d_from, d_reach), d_bends of them, each a world direction and a length; d_leg:
        #: the leg the slide is on (0: the last, into the docking cell).
        self.d_bends = np.zeros(n, dtype=np.int64)
        self.d_leg = np.zeros(n, dtype=np.int64)
        self.d_bend_dir = np.zeros((n, LINE_LEGS - 1), dtype=np.int64)
        self.d_bend_len = np.zeros((n, LINE_LEGS - 1))
        self.bounced = np.zeros(n, dtype=bool)
        self.plans: dict[int, PathField] = {}
        #: The cell list of this step's positions, for motion's neighbour queries.
        self._near = CellIndex(self.pos)
        self.modules = np.zeros(n * controller.module_size, dtype=np.uint8)
        seeds = self.rng.integers(1, 2 ** 32, n, dtype=np.uint64).astype(np.uint32)
        self.config = config if config is not None else Config()
        if self.config.arena is None:
            self.config = replace(self.config, arena=self.side)
        controller.init(self.modules, seeds, self.config)
        self.hal_in = np.zeros(n, dtype=HAL_IN)
        self.hal_out = np.zeros(n, dtype=HAL_OUT)
        self.hal_out["led"] = 0xFFFFFF
        self._queue: dict[int, list[npt.NDArray[Any]]] = defaultdict(list)
        self.state = np.full(n, int(t["free_state"]), dtype=np.int64)
        #: Each module's state as the rules applied on both sides of a pair make it.
        self.ledger = self.state.copy()
        #: made[i, p]: the latch at i's port p was closed by a construction rule.
        self.made = np.zeros((n, 4), dtype=bool)
        self.mode = np.zeros(n, dtype=np.int64)
        #: Applications per rule number, counted once per pair.
        self.applied: dict[int, int] = defaultdict(int)
        self.sent = self.lost = self.delivered = self.dropped = 0
        self.completed = False
        self.completed_size = 0
        # -- the native world's state (native_world.py) --
        #: The world's per-step work in C; None (GGC_SIM_PYTHON=1, or set by a caller): the
        #: Python methods below, which give the same results.
        self.native: NativeWorld | None = None if os.environ.get("GGC_SIM_PYTHON") == "1" else NativeWorld(self)
        if params.occlusion and self.native is None:
            raise ValueError("camera occlusion needs the native world (GGC_SIM_PYTHON=1 is set)")
        # -- joins: the structures their pilots carry (_move_structures) --
        #: pilot -> its running CARRY command.
        self.carries: dict[int, Carry] = {}
        #: Whether the rule set has a join (a construction of two non-free states): only then
        #: can a CARRY command come.
        self.joins = any(e["action"] == "connect" and not e["connected"] and e["own"] != t["free_state"]
                         and e["partner"] != t["free_state"] for e in t["entries"])

    # -- the step ---------------------------------------------------------------------------
    def step(self) -> None:
        """Advance the world by one time step ``params.dt``."""
        self.steps += 1
        self.time = self.steps * self.p.dt
        self._fill_inputs()
        before = self.link.copy()
        self.ctl.step_all(self.modules, self.hal_in, self.hal_out)
        out = self.hal_out
        self.state = out["state"].astype(np.int64)
        self.mode = out["mode"].astype(np.int64)
        self._check_applications()
        self._connectors()
        self._post_messages()
        self._drive_commands()
        self._move()
        self._move_structures()
        self._check_world(before)

    def kill(self, i: int) -> None:
        """Module ``i`` stops for good (its battery died): its latches open, it leaves the
        arena, messages to it are lost."""
        self.alive[i] = False
        for p in range(4):
            j = int(self.link[i, p])
            if j >= 0:
                self.made[j, self.link[j] == i] = False
                self.link[j, self.link[j] == i] = -1
        self.link[i] = -1
        self.made[i] = False
        self.plans.pop(i, None)

    # -- 1. inputs --------------------------------------------------------------------------
    def _facing_port(self, j: I64, d: I64) -> I64:
        """Own port of module j whose world direction is d."""
        return np.asarray((d - _orientation(self.th[j])) % 4)

    def _contacts(self) -> npt.NDArray[np.uint8]:
        """Bit p of module i: i's own port p touches a square module's face."""
        n = self.n
        contact = np.zeros(n, dtype=np.uint8)
        sq = np.nonzero(self.box & self.alive)[0]
        if len(sq) < 2:
            return contact
        o = _orientation(self.th[sq])
        pts = (self.pos[sq][None, :, :] + _STEP[(np.arange(4)[:, None] + o[None, :]) % 4]).reshape(-1, 2)
        dist, _ = cKDTree(self.pos[sq]).query(pts, k=1, distance_upper_bound=TOUCH_TOL)
        hit = np.isfinite(dist).reshape(4, len(sq))
        for p in range(4):
            contact[sq[hit[p]]] |= np.uint8(1 << p)
        return contact

    def _latched_bits(self) -> npt.NDArray[np.uint8]:
        bits = np.zeros(self.n, dtype=np.uint8)
        for p in range(4):
            bits |= np.where(self.link[:, p] >= 0, np.uint8(1 << p), np.uint8(0)).astype(np.uint8)
        return bits

    def _fill_inputs(self) -> None:
        if self.native is not None:
            self.native.inputs(self)
            self._deliver()
            return
        hin = self.hal_in
        hin["now"] = np.uint32(int(round(self.time * 1000.0)) & 0xFFFFFFFF)
        hin["x"] = np.round(self.pos[:, 0] * 1000.0).astype(np.int32)
        hin["y"] = np.round(self.pos[:, 1] * 1000.0).astype(np.int32)
        hin["heading"] = np.round(_wrap(self.th) * 1000.0).astype(np.int16)
        hin["drive_status"] = self.d_status.astype(np.uint8)
        hin["contact"] = self._contacts()
        hin["latched"] = self._latched_bits()
        self._camera()
        self._deliver()

    def _camera(self) -> None:
        """What each live module whose camera is on sees: of its SEEN_MAX + 2 nearest live
        modules (itself among them) to its camera point, half a unit ahead, within the sensor
        range, the others in its field of view, the first SEEN_MAX. The native world finds the
        same nearest in its grid (and, with occlusion, none hidden behind another). The angles
        are libm's (math), as the native world's are: numpy's vector cos, sin and arctan2 may
        differ from them in the last bit."""
        if self.native is not None:
            self.native.camera(self)
            return
        hin = self.hal_in
        hin["n_seen"] = 0
        looking = np.nonzero((self.hal_out["camera"] == 1) & self.alive)[0]
        others = np.nonzero(self.alive)[0]
        if not len(looking) or len(others) < 2:
            return
        ths = self.th[looking].tolist()
        fwd = np.array([[math.cos(t), math.sin(t)] for t in ths], dtype=np.float64).reshape(-1, 2)
        cam = self.pos[looking] + 0.5 * fwd
        k = min(SEEN_MAX + 2, len(others))
        dist, idx = cKDTree(self.pos[others]).query(cam, k=k, distance_upper_bound=self.p.sensor_range)
        found = np.isfinite(dist.reshape(len(looking), k))
        j = others[np.minimum(idx.reshape(len(looking), k), len(others) - 1)]
        v = self.pos[j] - self.pos[looking][:, None, :]
        angle = np.array([math.atan2(y, x) for x, y in zip(v[..., 0].ravel().tolist(), v[..., 1].ravel().tolist())],
                         dtype=np.float64).reshape(found.shape)
        bearing = _wrap(angle - self.th[looking][:, None])
        ok = found & (j != looking[:, None]) & (np.abs(bearing) <= self.p.fov / 2)
        rank = np.cumsum(ok, axis=1) - 1
        ok &= rank < SEEN_MAX
        rows, cols = np.nonzero(ok)
        who, slot, seen = looking[rows], rank[rows, cols], j[rows, cols]
        sight = hin["seen"]
        sight["rgb"][who, slot] = self.hal_out["led"][seen]
        sight["id"][who, slot] = seen
        sight["bearing"][who, slot] = np.round(bearing[rows, cols] * 1000.0).astype(np.int16)
        rng = np.hypot(v[rows, cols, 0], v[rows, cols, 1])
        sight["range"][who, slot] = np.minimum(np.round(rng * 1000.0), 0xFFFF).astype(np.uint16)
        hin["n_seen"][looking] = ok.sum(axis=1).astype(np.uint8)

    def _deliver(self) -> None:
        """This step's messages into the inboxes (at most INBOX_MAX each, in the order they were
        queued; the rest dropped): a stable sort by receiver and each message's rank among its
        receiver's from the group starts (the native world delivers in C)."""
        hin = self.hal_in
        hin["n_in"] = 0
        due = self._queue.pop(self.steps, [])
        if not due:
            return
        if self.native is not None:
            self.native.deliver(self, due)
            return
        msgs = np.concatenate(due)
        dst = msgs["dst"]
        ok = self.alive[dst]
        wired = msgs["port"] < 4
        # A wired message arrives only over the latch it was sent through, still closed.
        port = np.minimum(msgs["port"], 3)
        ok &= ~wired | (self.link[dst, port] == msgs["src"])
        if not ok.all():
            msgs, dst = msgs[ok], dst[ok]
        if not len(msgs):
            return
        order = np.argsort(dst, kind="stable")
        dst = dst[order]
        counts = np.bincount(dst, minlength=self.n)
        start = np.cumsum(counts) - counts
        rank = np.arange(len(dst)) - start[dst]
        keep = rank < INBOX_MAX
        kept = int(np.count_nonzero(keep))
        self.dropped += len(dst) - kept
        self.delivered += kept
        hin["inbox"][dst[keep], rank[keep]] = msgs[order[keep]]
        hin["n_in"] = np.minimum(counts, INBOX_MAX).astype(np.uint8)

    # -- 3. what the modules did -------------------------------------------------------------
    def _violation(self, what: str, modules: tuple[int, ...]) -> None:
        v = Breach(self.steps, what, modules)
        if self.check == "raise":
            raise InvariantError(f"step {v.step}: {v.what} (modules {v.modules})")
        self.violations.append(v)

    def _check_applications(self) -> None:
        """Every rule applied this step was applied by both modules of a latched pair, as the two
        sides of the same rule, through the ports facing each other."""
        out = self.hal_out
        did = np.nonzero((out["applied_rule"] > 0) & self.alive)[0]
        final = False
        after: dict[int, int] = {}
        for i in did.tolist():
            rule, role, p = int(out["applied_rule"][i]), int(out["applied_role"][i]), int(out["applied_port"][i])
            j = int(self.link[i, p]) if p < 4 else -1
            if j < 0:
                if self.check != "off":
                    self._violation("rule applied without a latched partner", (i,))
                continue
            q = int(np.nonzero(self.link[j] == i)[0][0])
            if self.check != "off" and not (int(out["applied_rule"][j]) == rule
                                            and int(out["applied_role"][j]) == 1 - role
                                            and int(out["applied_port"][j]) == q):
                self._violation(f"rule {rule} applied on one side only", (i, j))
            if role == 0:
                self.applied[rule] += 1
            final |= rule in self._final_rules
            after[i] = self._after.get((rule, role, int(self.ledger[i])), -1)
            if rule in self._connects:
                self.made[i, p] = True
        for i, st in after.items():
            self.ledger[i] = st
        if final:
            self._check_complete()

    def _check_complete(self) -> None:
        """Completion: a connected structure of exactly the target's size that applied the
        final rule."""
        i, p = np.nonzero(self.link >= 0)
        j = self.link[i, p]
        g = coo_matrix((np.ones(len(i)), (i, j)), shape=(self.n, self.n))
        _, comp = connected_components(g, directed=False)
        size = np.bincount(comp)
        out = self.hal_out
        for k in np.nonzero((out["applied_rule"] > 0) & self.alive)[0].tolist():
            if int(out["applied_rule"][k]) in self._final_rules:
                self.completed = True
                self.completed_size = int(size[comp[k]])

    # -- 4. connectors ----------------------------------------------------------------------
    def _connectors(self) -> None:
        if self.native is not None:
            self.native.connectors(self)
            return
        out = self.hal_out
        for i in np.nonzero((out["unlatch"] != 0) & self.alive)[0].tolist():
            for p in range(4):
                if out["unlatch"][i] & (1 << p) and self.link[i, p] >= 0:
                    j = int(self.link[i, p])
                    self.made[j, self.link[j] == i] = False
                    self.link[j, self.link[j] == i] = -1
                    self.link[i, p] = -1
                    self.made[i, p] = False
        asking = np.nonzero((out["latch"] != 0) & self.alive)[0]
        if not len(asking):
            return
        sq = np.nonzero(self.box & self.alive)[0]
        tree = cKDTree(self.pos[sq])
        for i in asking.tolist():
            for p in range(4):
                if not out["latch"][i] & (1 << p) or self.link[i, p] >= 0 or not self.box[i]:
                    continue
                d = int((p + _orientation(self.th[i:i + 1])[0]) % 4)
                dist, k = tree.query(self.pos[i] + _STEP[d], k=1, distance_upper_bound=TOUCH_TOL)
                if not math.isfinite(dist):
                    continue
                j = int(sq[k])
                q = int(self._facing_port(np.array([j]), np.array([(d + 2) % 4]))[0])
                consent = (int(out["arm"][j]) | int(out["latch"][j])) & (1 << q)
                if consent and self.link[j, q] < 0:
                    self.link[i, p] = j
                    self.link[j, q] = i

    # -- 5. messages ------------------------------------------------------------------------
    def _post_messages(self) -> None:
        """The messages of this step's outboxes into the queue: the wired ones for the next
        step, the radio ones (broadcasts expanded, each lost with probability ``loss``)
        ``latency`` later."""
        parts = self.native.outbox(self) if self.native is not None else None
        sent, wired, radio = parts if parts is not None else self._outbox()
        self.sent += sent
        if len(wired):
            self._queue[self.steps + 1].append(wired)
        if len(radio):
            radio = self._expand_broadcasts(radio)
            if self.loss > 0 and len(radio):
                kept = self.rng.random(len(radio)) >= self.loss
                self.lost += int((~kept).sum())
                radio = radio[kept]
            if len(radio):
                radio["port"] = RADIO
                self._queue[self.steps + 1 + self.latency_steps].append(radio)

    def _outbox(self) -> tuple[int, npt.NDArray[Any], npt.NDArray[Any]]:
        """How many messages the live modules sent (in module and outbox order), the wired ones
        whose port is latched (addressed to the partner at its facing port) and the radio ones."""
        out = self.hal_out
        senders = np.nonzero((out["n_out"] > 0) & self.alive)[0]
        counts = out["n_out"][senders].astype(np.int64)
        rows = np.repeat(senders, counts)
        cols = np.concatenate([np.arange(c) for c in counts.tolist()]) if len(senders) else np.zeros(0, np.int64)
        msgs = out["outbox"][rows, cols].copy()
        wired = msgs["port"] < 4
        w = msgs[wired]
        src = rows[wired]
        j = self.link[src, w["port"].astype(np.int64)]
        ok = j >= 0
        w, src, j = w[ok], src[ok], j[ok]
        q = np.array([int(np.nonzero(self.link[jj] == ss)[0][0]) for jj, ss in zip(j.tolist(), src.tolist())],
                     dtype=np.int64)
        w["dst"] = j.astype(np.uint32)
        w["port"] = q.astype(np.uint8)
        return len(msgs), w, msgs[~wired]

    def _expand_broadcasts(self, radio: npt.NDArray[Any]) -> npt.NDArray[Any]:
        """The unicasts, then for each broadcast in turn a copy to every live module within
        ``radio_range`` of its sender (every live module without a range) but the sender, in
        module order. Linear in the copies made: one repeat for all broadcasts, and with a range
        the candidates from one KD-tree ball query, kept by the exact distance test."""
        if self.native is not None:
            return self.native.expand(self, radio)
        bcast = radio["dst"] == BROADCAST
        uni: npt.NDArray[Any] = radio[~bcast]
        if not bcast.any():
            return uni
        b = radio[bcast]
        src = b["src"].astype(np.int64)
        to = np.nonzero(self.alive)[0]
        if self.radio_range is None:
            rows = np.repeat(np.arange(len(b)), len(to))
            dst = np.tile(to, len(b))
        else:
            r = self.radio_range
            # The ball's slack only widens the candidates; the test below is the exact one.
            near = cKDTree(self.pos[to]).query_ball_point(self.pos[src], r * (1.0 + 1e-9) + 1e-12,
                                                           return_sorted=True)
            rows = np.repeat(np.arange(len(b)), [len(c) for c in near])
            dst = to[np.concatenate(near).astype(np.int64)] if len(rows) else np.zeros(0, dtype=np.int64)
            d = self.pos[dst] - self.pos[src[rows]]
            inside = np.hypot(d[:, 0], d[:, 1]) <= r
            rows, dst = rows[inside], dst[inside]
        other = dst != src[rows]
        copies = b[rows[other]]
        copies["dst"] = dst[other].astype(np.uint32)
        out: npt.NDArray[Any] = np.concatenate([uni, copies])
        return out

    # -- 6. motion --------------------------------------------------------------------------
    def _drive_commands(self) -> None:
        if self.native is not None:
            self.native.drive_commands(self)
            return
        out = self.hal_out
        new = np.nonzero((out["drive_new"] == 1) & self.alive)[0]
        for i in new.tolist():
            mode = int(out["drive"][i])
            self.d_mode[i] = mode
            self.d_status[i] = STATUS_BUSY
            self.d_phase[i] = 0
            self.d_blocked[i] = 0
            self.d_stuck[i] = 0.0
            self.d_slid[i] = 0.0
            self.d_bends[i] = 0
            self.d_leg[i] = 0
            self.plans.pop(i, None)
            if mode in (DRIVE_HOLD, DRIVE_GOTO):
                self.d_o[i] = int(out["goal_o"][i]) % 4
            self.d_port[i] = int(out["port"][i]) % 4
            if mode == DRIVE_GOTO:
                goal = np.array([out["goal_x"][i], out["goal_y"][i]], dtype=np.float64) / 1000.0
                self.d_goal[i] = goal
                inside = self._inside(goal, 0.5)
                line = self._line_up(i) if inside else None
                if line is not None:
                    self.d_from[i], self.d_reach[i] = line
                elif not inside or self._corridor(i) is None:
                    self.d_status[i] = STATUS_FAILED
            elif mode == DRIVE_LEAVE:
                self.d_dir[i] = (int((self.d_port[i] + _orientation(self.th[i:i + 1])[0]) % 4) + 2) % 4

    def _inside(self, pt: F64, half: float) -> bool:
        return bool(np.all(pt >= half) and np.all(pt <= self.side - half))

    def _approach_point(self, i: int) -> F64:
        """Where module i lines up for its docking cell (:meth:`_line_up`, :meth:`_corridor`)."""
        return self._corner(i, int(self.d_bends[i]) + 1)

    def _corner(self, i: int, k: int) -> F64:
        """Corner k of module i's slide: 0 the docking cell, 1 the end of the first leg (the
        one into the cell), ..., d_bends + 1 the approach point."""
        if k == 0:
            return np.asarray(self.d_goal[i], dtype=np.float64)
        c = self.d_goal[i] + self.d_reach[i] * _STEP[self.d_from[i]]
        for j in range(k - 1):
            c = c + self.d_bend_len[i, j] * _STEP[self.d_bend_dir[i, j]]
        return np.asarray(c, dtype=np.float64)

    def _leg_dir(self, i: int, k: int) -> int:
        """The world direction of leg k of module i's slide, from its inner end outwards."""
        return int(self.d_from[i]) if k == 0 else int(self.d_bend_dir[i, k - 1])

    def _plan(self, i: int, ap: F64) -> PathField:
        """Module i's path plan to ``ap`` round the square modules and the ones standing still.
        Its window covers the module, ``ap`` and the obstacles within PLAN_AROUND of ``ap``;
        where it holds no way to the module (a long structure, or another one between), it
        grows (PLAN_MARGIN, then doubling, to PLAN_WIDEST) until it does or covers the arena."""
        here = self.pos[i]
        still = self.box | (self.d_mode == DRIVE_STOP) | (self.d_status != STATUS_BUSY)
        obstacles = self.pos[still & self.alive & (np.arange(self.n) != i)].reshape(-1, 2)
        # The window covers the obstacles round the goal as well: a structure wider than
        # the margin round the module and the goal could not be planned round.
        near = obstacles[np.abs(obstacles - ap).max(axis=1) <= PLAN_AROUND]
        window = np.vstack([here[None, :], near])
        plan = plan_path(ap, window, obstacles, self.side)
        pts = np.vstack([window, ap[None, :]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        extra = 0.0
        while plan.waypoint(here) is None and extra < PLAN_WIDEST:
            if bool(np.all(lo - extra - PLAN_MARGIN <= R_DISC) and np.all(hi + extra + PLAN_MARGIN >= self.side - R_DISC)):
                break  # the window covers the arena already
            extra = PLAN_MARGIN if extra == 0.0 else 2.0 * extra
            plan = plan_path(ap, np.vstack([window, (lo - extra)[None, :], (hi + extra)[None, :]]), obstacles,
                             self.side)
        return plan

    def _line_up(self, i: int) -> tuple[int, float] | None:
        """Where module i lines up for its docking cell: the world direction (0-3) from the cell
        and the distance (None: nowhere). First on the docking port's axis, away from the
        partner; where that is blocked (a docking cell in a pocket of the target, which a
        compact layout makes), across the axis, the nearer side first: the last stretch is slid
        as a square, so that the module arrives facing its partner either way (the connector
        closes on touching faces). Along each direction the nearest point from APPROACH_OFFSET
        out to APPROACH_FAR where a disc (with the path plans' clearance) is inside the arena
        and clear of every square module, the corridor from there to the cell being clear for
        a sliding square. The growth point cannot see this, so the drive reports FAILED at once
        rather than after GOTO_STUCK."""
        axis = (int(self.d_port[i]) + int(self.d_o[i])) % 4
        goal = self.d_goal[i]
        side = [(axis + 1) % 4, (axis + 3) % 4]
        side.sort(key=lambda d: -float(_STEP[d] @ (self.pos[i] - goal)))
        still = self.box & self.alive & (np.arange(self.n) != i)
        sq = self.pos[still]
        rel = sq - goal
        for d in [(axis + 2) % 4, *side]:
            out = _STEP[d]
            along = rel @ out
            across = np.abs(rel @ np.array([out[1], -out[0]]))
            beside = across < 1.0 - TOUCH_TOL  # the goal is given to the HAL's resolution
            reach = APPROACH_OFFSET
            while reach <= APPROACH_FAR + 1e-9:
                if np.any(beside & (along > -1.0 + TOUCH_TOL) & (along < reach + 1.0 - TOUCH_TOL)):
                    break
                pt = goal + reach * out
                if self._inside(pt, R_DISC + PLAN_CLEAR):
                    gap = np.maximum(np.abs(sq - pt) - 0.5, 0.0)
                    if not np.any((gap ** 2).sum(axis=1) < (R_DISC + PLAN_CLEAR) ** 2):
                        return d, reach
                reach += APPROACH_STEP
        return None

    def _lattice(self, i: int, centre: F64) -> tuple[F64, F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """The slide lattice round ``centre``: spacing APPROACH_STEP, LINE_FAR (units) each way
        on both axes. Its x and y coordinates, where a square (module i) may stand on it (inside
        the arena, clear of every other square module, as :meth:`_line_up`'s corridor), and where
        a disc fits with the path plans' clearance (as :meth:`_line_up`'s approach point)."""
        h = APPROACH_STEP
        k = int(round(LINE_FAR / h))
        sq = self.pos[self.box & self.alive & (np.arange(self.n) != i)]
        sq = sq[np.abs(sq - centre).max(axis=1) <= LINE_FAR + 1.5]
        off = h * np.arange(-k, k + 1)
        gx, gy = centre[0] + off, centre[1] + off
        dx = np.abs(sq[:, 0, None] - gx[None, :])
        dy = np.abs(sq[:, 1, None] - gy[None, :])
        beside = 1.0 - TOUCH_TOL
        sq_hit = ((dx < beside)[:, :, None] & (dy < beside)[:, None, :]).any(axis=0)
        ex, ey = np.maximum(dx - 0.5, 0.0), np.maximum(dy - 0.5, 0.0)
        disc_hit = ((ex ** 2)[:, :, None] + (ey ** 2)[:, None, :] < (R_DISC + PLAN_CLEAR) ** 2).any(axis=0)

        def within(v: F64, half: float) -> npt.NDArray[np.bool_]:
            return np.asarray((v >= half) & (v <= self.side - half))

        sq_free = within(gx, 0.5)[:, None] & within(gy, 0.5)[None, :] & ~sq_hit
        disc = within(gx, R_DISC + PLAN_CLEAR)[:, None] & within(gy, R_DISC + PLAN_CLEAR)[None, :] & ~disc_hit
        return gx, gy, sq_free, disc

    @staticmethod
    def _reached(disc: npt.NDArray[np.bool_], seeds: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
        """The points of ``disc`` connected (4-neighbours within ``disc``) to one of ``seeds``."""
        parts, _ = label(disc)
        return np.asarray(disc & np.isin(parts, parts[seeds & disc]))

    @staticmethod
    def _border(size: int) -> npt.NDArray[np.bool_]:
        edge = np.zeros((size, size), dtype=bool)
        edge[[0, -1], :] = True
        edge[:, [0, -1]] = True
        return edge

    @staticmethod
    def _slides(free: npt.NDArray[np.bool_], goal: npt.NDArray[np.bool_], dirs: list[int]) -> list[list[tuple[int, int]]]:
        """The slides from the lattice's centre to points of ``goal``, through points of ``free``:
        each a list of legs (world direction, lattice steps) from the centre out, fewest legs
        first (at most LINE_LEGS), then the fewest steps, then the order found (the legs out of
        each point in the order ``dirs``)."""
        size = len(free)
        k = size // 2
        ok, want = free.tolist(), goal.tolist()
        level = [[-1] * size for _ in range(size)]
        steps = [[0] * size for _ in range(size)]
        parent: dict[tuple[int, int], tuple[int, int, int, int]] = {}
        level[k][k] = 0
        frontier = [(k, k)]
        found: list[tuple[int, int, int]] = []
        for legs in range(1, LINE_LEGS + 1):
            nxt: list[tuple[int, int]] = []
            here: list[tuple[int, int, int]] = []
            for a, b in frontier:
                for d in dirs:
                    sa, sb = int(_STEP[d][0]), int(_STEP[d][1])
                    t = 1
                    while True:
                        u, v = a + t * sa, b + t * sb
                        if not (0 <= u < size and 0 <= v < size and ok[u][v]):
                            break
                        if 0 <= level[u][v] < legs:
                            break  # reached with fewer legs: its own moves cover the rest
                        if level[u][v] < 0:
                            level[u][v] = legs
                            steps[u][v] = steps[a][b] + t
                            parent[(u, v)] = (a, b, d, t)
                            nxt.append((u, v))
                            if want[u][v]:
                                here.append((steps[u][v], u, v))
                        t += 1
            here.sort(key=lambda c: c[0])
            found += here
            frontier = nxt
        paths = []
        for _, u, v in found:
            path: list[tuple[int, int]] = []
            q = (u, v)
            while q != (k, k):
                a, b, d, t = parent[q]
                path.append((d, t))
                q = (a, b)
            path.reverse()
            paths.append(path)
        return paths

    def _corridor(self, i: int) -> PathField | None:
        """A line-up that follows a corridor, where :meth:`_line_up` finds none (a docking cell
        at the end of a corridor one module wide, or round a bend of it) or its approach point
        is out of the module's reach: the slide is a polyline of axis moves on the slide lattice
        round the docking cell (:meth:`_lattice`, :meth:`_slides`) from an approach point where
        a disc fits and that a disc can reach from the module without touching a square module;
        of those, the first (at most LINE_TRIES) whose path plan reaches the module. Sets the
        module's line-up and returns that plan, or returns None and leaves the line-up as it
        was."""
        goal = self.d_goal[i]
        axis = (int(self.d_port[i]) + int(self.d_o[i])) % 4
        side = [(axis + 1) % 4, (axis + 3) % 4]
        side.sort(key=lambda d: -float(_STEP[d] @ (self.pos[i] - goal)))
        gx, gy, free, disc = self._lattice(i, goal)
        size = len(gx)
        if not free[size // 2, size // 2]:
            return None
        # The points a disc can reach from the module: those connected to the points within
        # LOOKAHEAD of it on both axes (it may stand inside a pocket), or, where there are none
        # (it stands beyond the lattice), to the lattice's border.
        seeds = disc & (np.abs(gx - self.pos[i, 0]) <= LOOKAHEAD)[:, None] & (
            np.abs(gy - self.pos[i, 1]) <= LOOKAHEAD)[None, :]
        if not seeds.any():
            seeds = self._border(size)
        saved = (int(self.d_from[i]), float(self.d_reach[i]), int(self.d_bends[i]), int(self.d_leg[i]),
                 self.d_bend_dir[i].copy(), self.d_bend_len[i].copy())
        h = APPROACH_STEP
        for path in self._slides(free, self._reached(disc, seeds), [(axis + 2) % 4, *side, axis])[:LINE_TRIES]:
            self.d_from[i], self.d_reach[i] = path[0][0], h * path[0][1]
            self.d_bends[i] = self.d_leg[i] = len(path) - 1
            for j, (d, t) in enumerate(path[1:]):
                self.d_bend_dir[i, j], self.d_bend_len[i, j] = d, h * t
            plan = self._plan(i, self._approach_point(i))
            if plan.waypoint(self.pos[i]) is not None:
                return plan
        self.d_from[i], self.d_reach[i], self.d_bends[i], self.d_leg[i] = saved[:4]
        self.d_bend_dir[i], self.d_bend_len[i] = saved[4], saved[5]
        return None

    def _align(self, i: int) -> None:
        """The connectors' guides: the goal, given to the HAL's resolution, becomes exactly the
        cell beside the square module it docks with (when that one is square already)."""
        axis = (int(self.d_port[i]) + int(self.d_o[i])) % 4
        c = self.d_goal[i] + _STEP[axis]
        j = align_target(self._near, self.pos, self.box, self.alive, i, c)
        if j >= 0:
            self.d_goal[i] = self.pos[j] - _STEP[axis]

    def _move(self) -> None:
        if self.native is not None:
            self.native.move(self)
            return
        p = self.p
        dt = p.dt
        old_pos, old_th, old_box = self.pos.copy(), self.th.copy(), self.box.copy()
        pos, th, box = self.pos.copy(), self.th.copy(), self.box.copy()
        # Motion's neighbour queries (the guides, the slide test) from one cell list: self.pos
        # stays as it is until the step's moves are accepted below.
        self._near = CellIndex(self.pos)
        docked = (self.link >= 0).any(axis=1) | ~self.alive
        busy = (self.d_status == STATUS_BUSY) & ~docked
        wand = busy & (self.d_mode == DRIVE_WANDER)
        if wand.any():
            wander(self.rng, p, wand, self.th, self.bounced, pos, th, box)
            for i in np.nonzero(wand & self.box)[0].tolist():
                if not footprint_clear(self.pos, self.box, self.side, i, self.pos[i], False, self._near):
                    self._slide_clear(i, pos, th, box)
        for i in np.nonzero(busy & (self.d_mode == DRIVE_HOLD))[0].tolist():
            target = float(_heading_of(np.array(self.d_o[i])))
            err = float(_wrap(np.array(target - self.th[i])))
            if abs(err) <= p.turn_rate * dt:
                th[i] = target
                box[i] = True
            else:
                th[i] = self.th[i] + math.copysign(p.turn_rate * dt, err)
        for i in np.nonzero(busy & (self.d_mode == DRIVE_GOTO))[0].tolist():
            self._goto(i, pos, th, box)
        for i in np.nonzero(busy & (self.d_mode == DRIVE_LEAVE))[0].tolist():
            if self.d_slid[i] >= LEAVE_DIST:
                box[i] = False  # a disc again, where that fits
            else:
                pos[i] = self.pos[i] + p.speed * dt * _STEP[self.d_dir[i]]
        live = np.nonzero(self.alive)[0]
        lp, lt, lb = pos[live], th[live], box[live]
        rejected = reject_overlapping_moves(old_pos[live], old_th[live], old_box[live], lp, lt, lb, self.side)
        pos[live], th[live], box[live] = lp, lt, lb
        self.bounced[:] = False
        self.bounced[live] = rejected
        moved = np.hypot(*(pos - old_pos).T)
        self.distance += moved
        self.pos, self.th, self.box = pos, th, box
        self._progress(moved, busy)

    # -- 6b. joins: a pilot carries its whole structure ------------------------------------
    def _move_structures(self) -> None:
        """The CARRY commands (a structure's pilot drives the whole structure to a docking pose,
        docs/firmware.md "Joining two structures"): each pilot's structure (the modules latched
        to it, directly or not) turns a quarter turn about the pilot once it could have turned
        that far at ``turn_rate``, until the pilot faces the goal orientation, then slides at
        ``speed`` along a path planned round the modules that stand still to the approach point
        on the docking port's axis and along the axis into the docking cell. Every move is
        rigid (:func:`~ggc.sim.kinematic.rigid.move_rigidly`: every latch kept, none onto
        another module or out of the arena); a structure blocked ``REPLAN_BLOCKED`` steps plans
        again, one blocked ``GOTO_STUCK`` seconds in all, or with no free way, reports FAILED.
        Only the pilot's command moves a structure."""
        if not self.joins:
            return
        out = self.hal_out
        for i in np.nonzero((out["drive_new"] == 1) & (out["drive"] == DRIVE_CARRY) & self.alive)[0].tolist():
            goal = (float(out["goal_x"][i]) / 1000.0, float(out["goal_y"][i]) / 1000.0)
            self.carries[i] = Carry(goal, int(out["goal_o"][i]) % 4, int(out["port"][i]) % 4)
        for i in sorted(self.carries):
            if not self.alive[i] or self.d_mode[i] != DRIVE_CARRY or self.d_status[i] != STATUS_BUSY:
                del self.carries[i]
                continue
            self.carries[i] = self._carry(i, self.carries[i])

    def _members(self, i: int) -> I64:
        """Module i and every module latched to it, directly or not, ascending."""
        seen = {i}
        todo = [i]
        while todo:
            for j in self.link[todo.pop()].tolist():
                if j >= 0 and j not in seen:
                    seen.add(j)
                    todo.append(j)
        return np.array(sorted(seen), dtype=np.int64)

    def _carry(self, i: int, c: Carry) -> Carry:
        """One step of pilot i's CARRY ``c``; returns its new progress."""
        p = self.p
        members = self._members(i)
        o = int(_orientation(self.th[i:i + 1])[0])
        if o != c.o:
            turned = c.turned + p.turn_rate * p.dt
            if turned < math.pi / 2:
                return replace(c, turned=turned)
            # The N port's world direction falls by one per counter-clockwise quarter turn.
            k = 1 if (o - c.o) % 4 in (1, 2) else -1
            if self._carry_to(members, None, k, i):
                return replace(c, turned=0.0)
            return self._carry_blocked(i, replace(c, turned=turned))
        if c.path is None or c.blocked >= REPLAN_BLOCKED:
            path = self._plan_carry(i, c, members)
            if path is None:
                self.d_status[i] = STATUS_FAILED
                return c
            c = replace(c, path=path, blocked=0)
        assert c.path is not None
        if not c.path:
            self.d_status[i] = STATUS_DONE
            return c
        v = np.array(c.path[0]) - self.pos[i]
        dist = float(np.hypot(*v))
        step = p.speed * p.dt
        if dist <= step:
            if self._carry_to(members, v, 0, i):
                rest = c.path[1:]
                if not rest:
                    self.d_status[i] = STATUS_DONE
                return replace(c, path=rest, blocked=0)
        elif self._carry_to(members, step * v / dist, 0, i):
            return replace(c, blocked=0)
        return self._carry_blocked(i, replace(c, blocked=c.blocked + 1))

    def _plan_carry(self, i: int, c: Carry, members: I64) -> tuple[tuple[float, float], ...] | None:
        """The waypoints of pilot i's carry (:func:`~ggc.sim.kinematic.rigid.plan_carry`) round
        the modules that stand still; the goal is first made exactly the cell beside the square
        module it faces (the connectors' guides). None: no way is free."""
        axis = (c.port + c.o) % 4
        goal = np.array(c.goal)
        face = goal + _STEP[axis]
        near = np.nonzero(self.alive & self.box & (np.abs(self.pos - face).max(axis=1) < 0.25))[0]
        near = near[~np.isin(near, members)]
        if len(near):
            goal = self.pos[int(near[0])] - _STEP[axis]
        still = self.alive & (self.box | (self.d_mode == DRIVE_STOP) | (self.d_status != STATUS_BUSY))
        path = plan_carry(self.pos, self.box, still, members, i, goal, _STEP[(axis + 2) % 4], self.side)
        if path is None:
            return None
        return tuple((float(x), float(y)) for x, y in path)

    def _carry_to(self, members: I64, shift: F64 | None, turns: int, pivot: int) -> bool:
        """Move ``members`` rigidly (a quarter turn about ``pivot`` or a translation); whether
        the move was made."""
        mv = move_rigidly(self.pos, self.th, self.box, self.alive, members, self.side, shift, turns, pivot)
        if mv is None:
            return False
        pos, th = self.pos.copy(), self.th.copy()
        moved = np.hypot(*(mv.pos - pos[members]).T)
        pos[members], th[members] = mv.pos, mv.th
        self.pos, self.th = pos, th
        self.distance[members] += moved
        return True

    def _carry_blocked(self, i: int, c: Carry) -> Carry:
        stuck = c.stuck + self.p.dt
        if stuck >= GOTO_STUCK:
            self.d_status[i] = STATUS_FAILED
        return replace(c, stuck=stuck)

    def _slide_clear(self, i: int, pos: F64, th: F64, box: npt.NDArray[np.bool_]) -> None:
        """A wandering square that cannot turn into a disc where it is (a failed approach or
        leave left it beside a structure) slides as a square along an axis, away from the
        squares round it (a random axis after a rejected move), until the disc fits: else it
        would stay there, in the way of the docking cells it touches, for good."""
        near = np.nonzero(self.box & self.alive & (np.abs(self.pos - self.pos[i]).max(axis=1) < 1.5))[0]
        near = near[near != i]
        if self.bounced[i] or not len(near):
            d = int(self.rng.integers(0, 4))
        else:
            d = self._escape(i)
            if d < 0:
                d = int(np.argmax(_STEP @ (self.pos[i] - self.pos[near].mean(axis=0))))
        pos[i] = self.pos[i] + self.p.speed * self.p.dt * _STEP[d]
        th[i] = self.th[i]
        box[i] = True

    def _escape(self, i: int) -> int:
        """The world direction in which square i leaves a pocket (-1: none): the first leg of
        the slide (:meth:`_slides`, legs out in the order N E S W) to the nearest point where a
        disc fits and from where a disc reaches the slide lattice's border (the open world
        beyond), rather than into a dead end of the corridor it is in."""
        gx, _, free, disc = self._lattice(i, self.pos[i])
        if not free[len(gx) // 2, len(gx) // 2]:
            return -1
        paths = self._slides(free, self._reached(disc, self._border(len(gx))), [0, 1, 2, 3])
        return paths[0][0][0] if paths else -1

    def _goto(self, i: int, pos: F64, th: F64, box: npt.NDArray[np.bool_]) -> None:
        p = self.p
        dt = p.dt
        here = self.pos[i]
        target_th = float(_heading_of(np.array(self.d_o[i])))
        if self.d_phase[i] == 0:
            ap = self._approach_point(i)
            if float(np.hypot(*(here - ap))) <= APPROACH_TOL:
                self.d_phase[i] = 1
                self.plans.pop(i, None)
                return
            if i not in self.plans or self.d_blocked[i] >= REPLAN_BLOCKED:
                plan = self._plan(i, ap)
                if i not in self.plans and plan.waypoint(here) is None:
                    # The approach point is out of reach (in a pocket whose mouth is narrower
                    # than a disc, or where the plan's lattice finds no way between a structure
                    # and a wall): another line-up, once per GOTO.
                    other = self._corridor(i)
                    if other is not None:
                        plan, ap = other, self._approach_point(i)
                self.plans[i] = plan
                self.d_blocked[i] = 0
            wp = self.plans[i].waypoint(here)
            if wp is None:
                # Too close to a structure for the plan's lattice: head for the point itself
                # (rejected moves count towards giving up).
                wp = ap
            v = wp - here
            if self.box[i] and not footprint_clear(self.pos, self.box, self.side, i, here, False, self._near):
                # A square too close to others to turn: it slides towards its way first.
                step = min(p.speed * dt, float(np.hypot(*v)))
                pos[i] = here + step * v / max(float(np.hypot(*v)), 1e-12)
                return
            want = math.atan2(v[1], v[0])
            err = float(_wrap(np.array(want - self.th[i])))
            turn = max(-p.turn_rate * dt, min(p.turn_rate * dt, err))
            th[i] = self.th[i] + turn
            box[i] = False
            if abs(err) < math.pi / 4:
                step = min(p.speed * dt, float(np.hypot(*v)))
                pos[i] = here + step * np.array([math.cos(th[i]), math.sin(th[i])])
        elif self.d_phase[i] == 1:
            self._align(i)
            err = float(_wrap(np.array(target_th - self.th[i])))
            if abs(err) <= p.turn_rate * dt:
                th[i] = target_th
                box[i] = True
                self.d_phase[i] = 2
            else:
                th[i] = self.th[i] + math.copysign(p.turn_rate * dt, err)
        else:
            self._align(i)
            th[i] = target_th
            box[i] = True
            # A slide along a corridor goes leg by leg, outermost first, each to its inner end.
            k = int(self.d_leg[i])
            while k > 0 and bool(np.all(here == self._corner(i, k))):
                k -= 1
            self.d_leg[i] = k
            to = self._corner(i, k)
            v = to - here
            # Onto the leg's axis first: the approach point is reached within APPROACH_TOL,
            # and a square sliding in diagonally from there hits the modules on either side
            # of a docking cell in a pocket (as wide as the square).
            out = _STEP[self._leg_dir(i, k)]
            across = v - float(v @ out) * out
            off = float(np.hypot(*across))
            if off > 1e-9:
                pos[i] = here + (across if off <= p.speed * dt else p.speed * dt * across / off)
                return
            dist = float(np.hypot(*v))
            pos[i] = to if dist <= p.speed * dt else here + p.speed * dt * v / dist

    def _progress(self, moved: F64, busy: npt.NDArray[np.bool_]) -> None:
        dt = self.p.dt
        for i in np.nonzero(busy & (self.d_mode == DRIVE_HOLD))[0].tolist():
            if self.box[i] and abs(float(_wrap(np.array(_heading_of(np.array(self.d_o[i])) - self.th[i])))) < 1e-9:
                self.d_status[i] = STATUS_DONE
        for i in np.nonzero(busy & (self.d_mode == DRIVE_GOTO))[0].tolist():
            if self.bounced[i]:
                self.d_blocked[i] += 1
                self.d_stuck[i] += dt
                if self.d_stuck[i] >= GOTO_STUCK:
                    self.d_status[i] = STATUS_FAILED
            if self.d_phase[i] == 2 and float(np.abs(self.pos[i] - self.d_goal[i]).max()) < 1e-9 and self.box[i]:
                self.d_status[i] = STATUS_DONE
        for i in np.nonzero(busy & (self.d_mode == DRIVE_LEAVE))[0].tolist():
            self.d_slid[i] += float(moved[i])
            if self.bounced[i]:
                self.d_stuck[i] += dt
            if self.d_slid[i] >= LEAVE_DIST and not self.box[i]:
                self.d_status[i] = STATUS_DONE
            elif self.d_stuck[i] >= LEAVE_STUCK:
                self.d_status[i] = STATUS_FAILED

    # -- 7. the world's invariants ----------------------------------------------------------
    def _check_world(self, before: I64) -> None:
        """``before``: the latches the modules saw this step (a latch closed this step shows its
        pair's new states only at the next)."""
        if self.check == "off":
            return
        if self.native is not None and not self.native.broken(self, before):
            return  # else the checks below name what is broken
        if self.native is not None:
            for a, b in self.native.overlapping_pairs(self):
                self._violation("overlap", (a, b))
        else:
            live = np.nonzero(self.alive)[0]
            for a, b in overlapping_pairs(self.pos[live], self.box[live]):
                self._violation("overlap", (int(live[a]), int(live[b])))
        i, p = np.nonzero(self.link >= 0)
        j = self.link[i, p]
        back = (self.link[j] == i[:, None]).sum(axis=1)
        for a, b in zip(i[back != 1].tolist(), j[back != 1].tolist()):
            self._violation("one-sided latch", (a, b))
        d = (p + _orientation(self.th[i])) % 4
        apart = np.abs(self.pos[i] + _STEP[d] - self.pos[j]).max(axis=1) if len(i) else np.zeros(0)
        bad = ~(self.box[i] & self.box[j]) | (apart >= TOUCH_TOL)
        for a, b in zip(i[bad].tolist(), j[bad].tolist()):
            self._violation("latched pair not at facing faces", (a, b))
        unmade = (before[i, p] == j) & ~self.made[i, p]
        for a, b in zip(i[unmade].tolist(), j[unmade].tolist()):
            self._violation("latched pair that no construction rule made", (a, b))
        for a in np.nonzero(self.alive & (self.state != self.ledger))[0].tolist():
            self._violation(f"state {int(self.state[a])} where the rules applied on both sides give "
                            f"{int(self.ledger[a])}", (a,))

    # -- what runs and tests read -------------------------------------------------------------
    def structures(self) -> list[list[int]]:
        """The latched structures of two or more modules, each a sorted list of modules."""
        i, p = np.nonzero(self.link >= 0)
        if not len(i):
            return []
        j = self.link[i, p]
        g = coo_matrix((np.ones(len(i)), (i, j)), shape=(self.n, self.n))
        _, comp = connected_components(g, directed=False)
        members = np.unique(np.concatenate([i, j]))
        c = comp[members]
        order = np.argsort(c, kind="stable")
        members, c = members[order], c[order]
        cuts = np.flatnonzero(np.diff(c)) + 1
        groups = [part.tolist() for part in np.split(members, cuts)]
        return sorted(groups, key=lambda s: (-len(s), s))

    def largest(self) -> int:
        """Modules in the largest structure (1 when there is none)."""
        s = self.structures()
        return len(s[0]) if s else 1
