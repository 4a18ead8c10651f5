"""The kinematic world: a bounded square arena, unit-square modules, fixed time steps.

:class:`World` owns the parts and runs one step; each part is its own module:

* :mod:`~ggc.sim.kinematic.state` — the per-module arrays (positions, headings, footprints,
  behaviours, labels, ports, docking attempts);
* :mod:`~ggc.sim.kinematic.collision` — footprints, overlap tests, move rejection, placement;
* :mod:`~ggc.sim.kinematic.motion` — wandering and standing still, steering, sliding;
* :mod:`~ggc.sim.kinematic.docking` — camera, docking attempts, the rule chosen on contact
  (path plans in :mod:`~ggc.sim.kinematic.planning`);
* :mod:`~ggc.sim.kinematic.assembly` — the rule tables, structures, rule application,
  completion;
* :mod:`~ggc.sim.kinematic.asa` — broadcasts and decomposition.

One :meth:`World.step`:

1. free modules switch between wandering (W) and stationary (X) when their timers run out;
2. wanderers look through their camera (range, field of view) and read the labels of the
   modules they see; one that sees any module of a structure with a growth point is told
   (a message relayed over the docked connections) where the growth point's free port is and
   plans a path there round the structure; one that sees a stationary free module (the seed
   rule) starts a seed if the whole target has room there; joining comes before seeding;
3. every free module proposes a motion (differential drive with a heading random walk, or
   steering to its docking pose along its plan, or sliding into / out of a port); moves that
   would overlap another module or leave the arena are rejected (repeated until the
   configuration is overlap-free), found with a k-d tree (scipy.spatial.cKDTree);
4. a module that reaches its docking cell fires the construction rule its target's label has
   for that port on contact (or waits in contact until it has one);
5. communication and destroy rules fire on structure edges at ``rule_rate`` x weight; a
   destroy frees a module, which slides out of its port and drives off;
6. ASA broadcasts at MSI, 2 MSI, ... (ggc.sim.engine's decision logic, docs/semantics.md §5).

``rng`` is the only source of randomness, and the parts draw from it in this order.
"""

from __future__ import annotations

import math

import numpy as np

from ggc.layout.grid import direction_between as port_between
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.asa import SeedBroadcasts
from ggc.sim.kinematic.assembly import Assembly, Structure, docking_tables
from ggc.sim.kinematic.collision import overlapping_pairs, place_modules, reject_overlapping_moves
from ggc.sim.kinematic.docking import Docking
from ggc.sim.kinematic.embedding import Embedding, embed, embed_backtracking
from ggc.sim.kinematic.motion import Motion
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import F64, I64, B, Modules
from ggc.sim.model import build_model

__all__ = ["World"]


class World:
    """One trial's world: the rule set ``rs`` run by ``n`` modules in a ``side`` x ``side``
    arena, ``time`` seconds and ``steps`` steps in. ``rng`` is the only source of randomness.

    ``embedding`` (default: :func:`embed` or, with ``params.embedding`` "backtracking",
    :func:`embed_backtracking`) places the target's nodes on the grid.
    """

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
        #: Grid cell of each target node (indexed as ``rs.target.nodes``).
        self.node_cell: F64 = np.array(embedding.cells, dtype=np.float64).reshape(-1, 2)
        model = build_model(rs)
        self.tables = docking_tables(rs, embedding)
        self.modules = Modules(n, self.rng.uniform(-math.pi, math.pi, n), self.tables.free)
        self.assembly = Assembly(self.modules, params, self.rng, self.tables, model, self.node_cell)
        self.docking = Docking(self.modules, params, self.rng, self.side, self.tables, self.node_cell,
                               self.assembly)
        self.motion = Motion(self.modules, params, self.rng, self.side, self.docking)
        self.broadcasts = SeedBroadcasts(asa, self.rng, self.assembly) if asa is not None else None
        self.modules.pos[:] = place_modules(self.rng, n, self.side)
        self.motion.start_idle()

    def step(self) -> None:
        """Advance the world by one time step ``params.dt``."""
        m = self.modules
        dt = self.p.dt
        self.time = (self.steps + 1) * dt
        self.steps += 1
        self.motion.timers(dt)
        self.docking.sense(self.time)
        # Copies before the proposals: aborting an attempt there changes the arrays in place.
        old_pos, old_th, old_box = m.pos.copy(), m.th.copy(), m.box.copy()
        new_pos, new_th, new_box = self.motion.propose(dt, self.time)
        m.bounced |= reject_overlapping_moves(old_pos, old_th, old_box, new_pos, new_th, new_box, self.side)
        moved = np.hypot(*(new_pos - old_pos).T)
        m.distance += moved
        m.pos, m.th, m.box = new_pos, new_th, new_box
        self.motion.after_motion(moved)
        self.assembly.fire_rules(dt)
        if self.broadcasts is not None:
            self.broadcasts.after_step(self.time, dt)

    # -- what the engine, the animation and the tests read -------------------------------
    @property
    def pos(self) -> F64:
        """Module centres."""
        return self.modules.pos

    @property
    def th(self) -> F64:
        """Module headings (rad)."""
        return self.modules.th

    @property
    def box(self) -> B:
        """Whether a module's footprint is its unit square (else its disc)."""
        return self.modules.box

    @property
    def beh(self) -> I64:
        """Module behaviours (ggc.sim.kinematic.state.X, W, ...)."""
        return self.modules.beh

    @property
    def sid(self) -> I64:
        """Each module's structure (-1: free)."""
        return self.modules.sid

    @property
    def distance(self) -> F64:
        """Distance each module has driven."""
        return self.modules.distance

    @property
    def structures(self) -> dict[int, Structure]:
        """The structures, by id."""
        return self.assembly.structures

    @property
    def applied(self) -> I64:
        """Applications per rule (indexed as ``rs.rules``)."""
        return self.assembly.applied

    @property
    def dockings(self) -> int:
        return self.assembly.dockings

    @property
    def failed_dockings(self) -> int:
        return self.docking.failed

    @property
    def completed(self) -> bool:
        """Whether some structure has completed the target."""
        return self.assembly.completed

    @property
    def complete_sid(self) -> int:
        """The first structure that completed the target (-1: none yet)."""
        return self.assembly.complete_sid

    @property
    def messages_sent(self) -> int:
        return self.broadcasts.sent if self.broadcasts is not None else 0

    @property
    def messages_received(self) -> int:
        return self.broadcasts.received if self.broadcasts is not None else 0

    def histogram(self) -> dict[int, int]:
        """Structure size -> how many (free modules count as size 1)."""
        return self.assembly.histogram()

    def live_seeds(self) -> int:
        """Seeds of two modules or more."""
        return self.assembly.live_seeds()

    def largest(self) -> int:
        """Members of the largest structure (1 without structures)."""
        return self.assembly.largest()

    # -- invariants -----------------------------------------------------------------------
    def overlaps(self) -> list[tuple[int, int]]:
        """Every pair of modules whose footprints overlap now (empty: the invariant holds)."""
        return overlapping_pairs(self.modules.pos, self.modules.box)

    def check_invariants(self) -> list[str]:
        """What is wrong with the configuration now (empty: every invariant holds)."""
        m = self.modules
        out: list[str] = []
        for a, b in self.overlaps():
            out.append(f"modules {a} and {b} overlap")
        members = sum(len(s.members) for s in self.structures.values())
        if members + int(np.sum(m.sid < 0)) != self.n:
            out.append("module count not conserved")
        for s in self.structures.values():
            for k in s.members:
                if m.sid[k] != s.sid:
                    out.append(f"module {k} is listed in structure {s.sid} but marked {m.sid[k]}")
                want = np.array(s.origin) + self.node_cell[m.node[k]]
                if np.max(np.abs(m.pos[k] - want)) > 1e-6:
                    out.append(f"module {k} is not at its embedding cell")
            for a, b in s.edges:
                d = m.pos[b] - m.pos[a]
                if abs(abs(d[0]) + abs(d[1]) - 1.0) > 1e-6 or min(abs(d[0]), abs(d[1])) > 1e-6:
                    out.append(f"docked pair {a}-{b} is not in adjacent cells")
                    continue
                p = port_between((0, 0), (int(round(d[0])), int(round(d[1]))))
                if not (m.port_used[a, p] and m.port_used[b, (p + 2) % 4]):
                    out.append(f"docked pair {a}-{b} is not at facing ports")
                ea = self.node_cell[m.node[b]] - self.node_cell[m.node[a]]
                if not np.allclose(ea, d):
                    out.append(f"docked pair {a}-{b} differs from the embedding")
                nodes = self.rs.target.nodes
                if not any(set(e) == {nodes[m.node[a]], nodes[m.node[b]]} for e in self.rs.target.edges):
                    out.append(f"docked pair {a}-{b} is not a target edge")
        return out
