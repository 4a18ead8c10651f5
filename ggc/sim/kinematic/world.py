"""The kinematic world: a bounded square arena, unit-square modules, fixed time steps, and the
controller that decides for them.

The world is physics and the world's side of the HAL (:mod:`ggc.sim.kinematic.hal`), in C
(``_world.c``, loaded by :mod:`ggc.sim.kinematic.native`): motion (the drive primitives),
collisions (no two footprints ever overlap), the camera (range, field of view, occlusion),
docking latches, and message delivery with loss and latency. A controller decides for every
module through the HAL, once per step for all modules: the Python
:class:`~ggc.sim.kinematic.reference.ReferenceController` by default, or any object with the
same ``start`` / ``step`` methods (a compiled firmware controller).

One :meth:`World.step`: the world fills every module's HAL inputs (``sense``), the controller
decides, the world applies the outputs and moves (``act``), then the invariants are checked
(:meth:`World.check_invariants`: no overlap, latches two-sided at facing faces, labels
consistent across every docked pair, no rule applied on one side only).

What the engine reports — structures and their sizes, completion — is read from the latches,
whatever the controller.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np
import numpy.typing as npt

from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.embedding import Embedding, embed, embed_backtracking
from ggc.sim.kinematic.hal import RADIO, Hal
from ggc.sim.kinematic.native import WorldKernel
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.reference import ReferenceController
from ggc.sim.model import SimModel, build_model, is_target_shape

__all__ = ["World", "Controller", "InvariantViolation", "docked_label_pairs", "HANDSHAKE_WINDOW"]

#: How long (s) the two sides of one rule application may report it apart before it counts as
#: applied on one side only (a controller commits one side first; the reference both at once).
HANDSHAKE_WINDOW = 30.0
#: The exploration behind the docked-label check stops at this many states (the check is then
#: skipped: the pairs seen so far would not be all).
LABEL_PAIR_STATES = 50_000


class Controller(Protocol):
    """What decides for every module, once per step, through the HAL."""

    def start(self) -> None: ...

    def step(self) -> None: ...


class InvariantViolation(RuntimeError):
    """The world broke one of its invariants (a bug in ggc or in the controller)."""

    def __init__(self, errors: list[str]) -> None:
        super().__init__("; ".join(errors[:5]))
        self.errors = errors


def docked_label_pairs(rs: RuleSet, max_states: int = LABEL_PAIR_STATES) -> npt.NDArray[np.bool_] | None:
    """Which label codes may be docked together: ``out[a, b]`` is true when some configuration
    reachable from ``|V|`` free modules has modules labelled a and b docked to each other
    (explored with ggc.model; None when the exploration would exceed ``max_states``)."""
    from ggc.model.explore import explore
    from ggc.model.types import ComponentTypes

    types = ComponentTypes(rs)
    found = explore(types, rs.target.size, max_states=max_states)
    if found.truncated:
        return None
    n = types.tables.n_labels
    out = np.zeros((n, n), dtype=bool)
    for labels, adj in zip(types.labels, types.adj):
        for u, nbrs in enumerate(adj):
            for v in nbrs:
                out[labels[u], labels[v]] = True
    return out


class _Ledger:
    """The rule applications the modules report, paired side with side: an application whose
    other side has not been reported within HANDSHAKE_WINDOW was applied on one side only."""

    def __init__(self, steps: int) -> None:
        self.window = steps
        #: (rule, module, partner) -> (role, step) of a side not yet matched.
        self.open: dict[tuple[int, int, int], tuple[int, int]] = {}

    def record(self, step: int, rows: list[tuple[int, int, int, int]]) -> None:
        for i, rule, role, partner in rows:
            other = self.open.pop((rule, partner, i), None)
            if other is not None and other[0] != role:
                continue
            if other is not None:
                self.open[(rule, partner, i)] = other
            self.open[(rule, i, partner)] = (role, step)

    def overdue(self, step: int, alive: npt.NDArray[np.uint8]) -> list[str]:
        out = []
        for (rule, i, partner), (_, since) in self.open.items():
            if step - since > self.window and alive[i] and partner >= 0 and alive[partner]:
                out.append(f"rule index {rule} applied by module {i} but not by its partner {partner}")
        return out

    def pending(self) -> set[tuple[int, int]]:
        """The pairs with an application in flight."""
        return {(min(i, p), max(i, p)) for _, i, p in self.open}


class World:
    """One trial's world: the rule set ``rs`` run by ``n`` modules in a ``side`` x ``side``
    arena, ``time`` seconds and ``steps`` steps in.

    ``embedding`` (default: :func:`embed` or, with ``params.embedding`` "backtracking",
    :func:`embed_backtracking`) places the target's nodes on the grid; ``controller`` makes the
    controller from the world's HAL (default: the reference controller).
    """

    def __init__(self, rs: RuleSet, n: int, params: KinematicParams, seed: int,
                 asa: ASAParams | None = None, embedding: Embedding | None = None,
                 controller: Callable[[World], Controller] | None = None) -> None:
        self.rs = rs
        self.n = n
        self.p = params
        self.asa = asa
        self.side = params.arena_side(n)
        self.time = 0.0
        self.steps = 0
        if embedding is None:
            embedding = embed(rs.target) if params.embedding == "auto" else embed_backtracking(rs.target)
        self.emb = embedding
        self.model: SimModel = build_model(rs)
        self.kernel = WorldKernel(n, self.side, params, seed)
        self.kernel.place()
        self.hal = Hal(self.kernel, seed)
        self.controller: Controller = (controller(self) if controller is not None else
                                       ReferenceController(rs, embedding, params, seed, asa, self.hal, self.side))
        self._pairs = docked_label_pairs(rs) if params.check_invariants else None
        self._ledger = _Ledger(int(math.ceil(HANDSHAKE_WINDOW / params.dt)))
        self._components: tuple[int, list[list[int]]] | None = None
        self.completed = False
        #: Applications per rule (indexed as ``rs.rules``; the side-0 reports) and dockings
        #: (latches engaged).
        self.applied = np.zeros(len(rs.rules), dtype=np.int64)
        self.dockings = 0
        self.controller.start()

    def step(self) -> None:
        """Advance the world by one time step ``params.dt``."""
        self.hal.time = (self.steps + 1) * self.p.dt
        self.kernel.sense()
        self.controller.step()
        reports = self._reports()
        self.kernel.act()
        self.steps += 1
        self.time = self.steps * self.p.dt
        self._ledger.record(self.steps, reports)
        for _, rule, role, _ in reports:
            if role == 0:
                self.applied[rule] += 1
        latched = self.kernel.latched_pairs()
        self.dockings += len(latched)
        if latched and not self.completed:
            self._check_completion()
        if self.p.check_invariants:
            errors = self.check_invariants()
            if errors:
                raise InvariantViolation([f"t={self.time:.1f} s: {e}" for e in errors])

    def _reports(self) -> list[tuple[int, int, int, int]]:
        """What the modules applied this step, each with its partner (the module at the port
        it reported), the telemetry cleared for the next step."""
        h = self.hal
        rows = []
        for ii in np.nonzero(h.applied_rule >= 0)[0]:
            i = int(ii)
            port = int(h.applied_port[i])
            partner = -1
            if port != RADIO:
                partner = int(h.link[i, port])
                if partner < 0:
                    partner = self.kernel.touching(i, port)
            rows.append((i, int(h.applied_rule[i]), int(h.applied_role[i]), partner))
        h.applied_rule[:] = -1
        return rows

    def _check_completion(self) -> None:
        for a, _ in self.kernel.latched_pairs():
            comp = self._component_of(a)
            if len(comp) == self.model.target_size:
                idx = {mm: k for k, mm in enumerate(comp)}
                edges = [(idx[x], idx[int(y)]) for x in comp for y in self.hal.link[x] if y > x]
                if is_target_shape(self.model, list(range(len(comp))), edges):
                    self.completed = True
                    return

    def _component_of(self, a: int) -> list[int]:
        link = self.hal.link
        seen = [a]
        mark = {a}
        for x in seen:
            for y in link[x]:
                yy = int(y)
                if yy >= 0 and yy not in mark:
                    mark.add(yy)
                    seen.append(yy)
        return seen

    # -- what the engine, the animation and the tests read ------------------------------
    @property
    def pos(self) -> npt.NDArray[np.float64]:
        """Module centres (a copy)."""
        return np.stack([self.kernel.x, self.kernel.y], axis=1)

    @property
    def th(self) -> npt.NDArray[np.float64]:
        """Module headings (rad)."""
        return self.kernel.th

    @property
    def box(self) -> npt.NDArray[np.uint8]:
        """Whether a module's footprint is its unit square (else its disc)."""
        return self.kernel.box

    @property
    def distance(self) -> npt.NDArray[np.float64]:
        """Distance each module has driven."""
        return self.kernel.distance

    def components(self) -> list[list[int]]:
        """The latched groups of two or more modules, each in ascending order, by least member."""
        version = self.kernel.link_version
        if self._components is None or self._components[0] != version:
            from scipy.sparse import coo_matrix  # type: ignore[import-untyped]
            from scipy.sparse.csgraph import connected_components  # type: ignore[import-untyped]

            link = self.hal.link
            a, d = np.nonzero(link >= 0)
            b = link[a, d]
            g = coo_matrix((np.ones(len(a)), (a, b)), shape=(self.n, self.n))
            _, lab = connected_components(g, directed=False)
            order = np.argsort(lab, kind="stable")
            cuts = np.flatnonzero(np.diff(lab[order])) + 1
            groups = [grp.tolist() for grp in np.split(order, cuts) if len(grp) >= 2]
            groups.sort(key=lambda grp: grp[0])
            self._components = (version, groups)
        return self._components[1]

    def histogram(self) -> dict[int, int]:
        """Structure size -> how many (free modules count as size 1)."""
        h: dict[int, int] = {}
        inside = 0
        for grp in self.components():
            h[len(grp)] = h.get(len(grp), 0) + 1
            inside += len(grp)
        alive = int(self.kernel.alive.sum())
        if alive - inside:
            h[1] = h.get(1, 0) + alive - inside
        return h

    def largest(self) -> int:
        """Members of the largest structure (1 without structures)."""
        return max((len(g) for g in self.components()), default=1)

    @property
    def failed_dockings(self) -> int:
        """Docking attempts that failed (as the controller counts them)."""
        return int(getattr(self.controller, "failed_dockings", 0))

    @property
    def messages_sent(self) -> int:
        """ASA broadcasts sent (as the controller counts them)."""
        return int(getattr(self.controller, "messages_sent", 0))

    @property
    def messages_received(self) -> int:
        return int(getattr(self.controller, "messages_received", 0))

    def live_seeds(self) -> int:
        """Seeds of two modules or more (the controller's count when it keeps one, else the
        latched groups)."""
        count = getattr(self.controller, "live_seeds", None)
        return int(count()) if count is not None else len(self.components())

    def kill(self, i: int) -> None:
        """Remove module i from the world now (a failure): its latches release, it is no longer
        seen, sent to or collided with."""
        k = self.kernel
        k.alive[i] = 0
        for d in range(4):
            j = int(k.link[i, d])
            if j >= 0:
                k.link[j, (d + 2) % 4] = -1
                k.link[i, d] = -1
        k.bump_link_version()
        k.drop_plan(i)
        killed = getattr(self.controller, "killed", None)
        if killed is not None:
            killed(i)

    # -- invariants -----------------------------------------------------------------------
    def check_invariants(self) -> list[str]:
        """What is wrong with the world now (empty: every invariant holds): overlapping
        footprints, one-sided latches, latched pairs not at facing faces, modules outside the
        arena, docked pairs whose labels no reachable configuration docks together (unless a
        rule application between them is in flight), rules applied on one side only."""
        out = [f"modules {a} and {b}: {what}" if b >= 0 else f"module {a}: {what}"
               for what, a, b in self.kernel.check()]
        if self._pairs is not None:
            link, led = self.hal.link, self.hal.led
            a, d = np.nonzero(link >= 0)
            b = link[a, d]
            keep = a < b
            a, b = a[keep], b[keep]
            bad = ~self._pairs[led[a].astype(np.int64), led[b].astype(np.int64)]
            if bad.any():
                pending = self._ledger.pending()
                for x, y in zip(a[bad], b[bad]):
                    if (int(x), int(y)) not in pending:
                        out.append(f"docked modules {x} and {y} show labels {self.rs.labels[led[x]]} and "
                                   f"{self.rs.labels[led[y]]}, which are never docked together")
        out.extend(self._ledger.overdue(self.steps, self.hal.alive))
        return out
