"""The reference controller: every module's decisions, made in Python for all modules at once,
through the world's HAL (:mod:`ggc.sim.kinematic.hal`).

It is ggc's docking protocol as docs/kinematic.md describes it — wander and stand still, ask
what the camera sees, relay to the growth point, offer, approach, hello in contact, rules on
docked pairs by proposal, ASA — with the modules' messages travelling through the world (so
its loss and latency apply). It keeps the whole world's bookkeeping in one place (structures,
reservations, claimed targets), which a module's own controller would hold in pieces, and it
applies every rule on both sides in the same step: it is the reference that a compiled
controller running the same protocol is tested against, not a controller to flash.

The parts, each its own module: :mod:`~ggc.sim.kinematic.state` (the per-module arrays),
:mod:`~ggc.sim.kinematic.motion` (W/X timers), :mod:`~ggc.sim.kinematic.docking` (requests,
relay, offers, attempts), :mod:`~ggc.sim.kinematic.assembly` (the docking tables, structures,
rules), :mod:`~ggc.sim.kinematic.asa` (broadcasts). One :meth:`ReferenceController.step`:
arrivals (a module out of its port wanders off; one at its approach point slides in; one in
its docking cell says hello), the messages delivered this step, the W/X timers, attempts past
their deadline, the cameras' requests, the rules whose clocks ran out, ASA's broadcast; then
the structures changed in the step are refreshed and the attempts on them checked. ``rng`` is
the controller's one source of randomness, drawn from in this order.
"""

from __future__ import annotations

import struct

import numpy as np

from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.asa import SeedBroadcasts
from ggc.sim.kinematic.assembly import PROPOSE, Assembly, compile_docking_tables
from ggc.sim.kinematic.docking import (
    HELLO,
    JOIN_REQUEST,
    OFFER,
    REFUSE,
    RELAY,
    SEED_REQUEST,
    Claims,
    Docking,
    Occupancy,
)
from ggc.sim.kinematic.embedding import Embedding
from ggc.sim.kinematic.hal import Hal
from ggc.sim.kinematic.motion import Behaviour
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import W, Modules
from ggc.sim.model import build_model

__all__ = ["ReferenceController"]

#: How many times the end of a step refreshes structures and checks attempts at most (an
#: aborted attempt frees a port, which changes its structure once more).
_SETTLE_ROUNDS = 8


class ReferenceController:
    """The decisions of ``hal.n`` modules running ``rs`` (placed on ``embedding``)."""

    def __init__(self, rs: RuleSet, embedding: Embedding, params: KinematicParams, seed: int,
                 asa: ASAParams | None, hal: Hal, side: float) -> None:
        self.p = params
        self.hal = hal
        self.tables = compile_docking_tables(rs, embedding)
        node_cell = np.array(embedding.cells, dtype=np.float64).reshape(-1, 2)
        model = build_model(rs)
        self.m = Modules(hal.n, self.tables.free)
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.occupancy = Occupancy()
        self.claims = Claims(node_cell, params.seed_gap)
        self.assembly = Assembly(self.m, params, self.rng, self.tables, model, node_cell, hal,
                                 self.claims, self.occupancy)
        # Long enough for a request, its relay over every member and the answer.
        timeout = 1.0 + (model.target_size + 2) * (params.latency_steps + 1) * params.dt
        self.docking = Docking(self.m, params, self.rng, side, self.tables, node_cell, self.assembly,
                               hal, self.claims, self.occupancy, timeout)
        self.behaviour = Behaviour(self.m, params, self.rng, hal)
        self.broadcasts = SeedBroadcasts(asa, self.rng, self.assembly, params.loss) if asa is not None else None

    def start(self) -> None:
        """The first commands: every module wanders or stands still, showing the free label."""
        self.behaviour.start_idle()
        self._outputs()

    def step(self) -> None:
        """Decide for every module in the step ending at ``hal.time``."""
        now = self.hal.time
        self.behaviour.arrivals()
        self.docking.arrivals(now)
        self._deliver(now)
        self.behaviour.timers(self.p.dt)
        self.docking.expire(now)
        self.docking.sense(now)
        self.assembly.fire_due(now)
        if self.broadcasts is not None:
            self.broadcasts.after_step(now, self.p.dt)
        for _ in range(_SETTLE_ROUNDS):
            changed = self.assembly.flush(now)
            if not changed:
                break
            self.docking.check_structures(changed)
        self._outputs()

    def _outputs(self) -> None:
        m = self.m
        self.hal.led[:] = m.label
        self.hal.cam_on[:] = (m.beh == W) & (m.sid < 0)

    def _deliver(self, now: float) -> None:
        d, a = self.docking, self.assembly
        for msg in self.hal.inbox():
            to, src = int(msg["dst"]), int(msg["src"])
            data = msg["data"].tobytes()
            kind = data[0]
            if kind == JOIN_REQUEST:
                d.on_join_request(to, src, now)
            elif kind == SEED_REQUEST:
                d.on_seed_request(to, src, now)
            elif kind == RELAY:
                port, wanderer, g, rule = struct.unpack_from("<xxBxiiH", data)
                d.on_relay(to, wanderer, g, rule, port, now)
            elif kind == OFFER:
                d.on_offer(to, src, now)
            elif kind == REFUSE:
                d.on_refuse(to, now)
            elif kind == HELLO:
                d.on_hello(to, src)
            elif kind == PROPOSE:
                rule, u, _ = struct.unpack_from("<xxHii", data)
                a.on_propose(to, u, rule)

    # -- what the engine reads -----------------------------------------------------------------
    def killed(self, k: int) -> None:
        """Module k has been removed from the world."""
        self.docking.killed(k)
        self.assembly.killed(k)
        self.m.beh[k] = W

    def live_seeds(self) -> int:
        return self.assembly.live_seeds()

    @property
    def failed_dockings(self) -> int:
        return self.docking.failed

    @property
    def dockings(self) -> int:
        return self.assembly.dockings

    @property
    def applied(self) -> np.ndarray:
        return self.assembly.applied

    @property
    def messages_sent(self) -> int:
        return self.broadcasts.sent if self.broadcasts is not None else 0

    @property
    def messages_received(self) -> int:
        return self.broadcasts.received if self.broadcasts is not None else 0
