"""ASA in the kinematic world: at MSI, 2 MSI, ... every live seed broadcasts its size, with
ggc.sim.engine's decisions (docs/semantics.md §5, the same code the well-mixed engines run); a
structure told to decompose pops reversals only (:meth:`Assembly.refresh`) and accepts no
dockings.
"""

from __future__ import annotations

import math

import numpy as np

from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.assembly import Assembly, Structure

__all__ = ["SeedBroadcasts"]


class SeedBroadcasts:
    """The broadcasts of one world; counts the messages ``sent`` and ``received``."""

    def __init__(self, asa: ASAParams, rng: np.random.Generator, assembly: Assembly) -> None:
        self.asa = asa
        self.rng = rng
        self.assembly = assembly
        self.sent = 0
        self.received = 0

    def after_step(self, time: float, dt: float) -> None:
        """Broadcast if a multiple of MSI fell in the step (time - dt, time]."""
        k = int(math.floor(time / self.asa.msi + 1e-9))
        prev = int(math.floor((time - dt) / self.asa.msi + 1e-9))
        if k > prev and k >= 1:
            self.broadcast()

    def broadcast(self) -> None:
        """Every live seed broadcasts its size (ggc.sim.engine's ASA decisions, §5); receivers
        told to decompose that are neither complete nor decomposing start to."""
        from ggc.sim.asa import broadcast as _broadcast

        structures = self.assembly.structures
        sids = sorted(structures)
        view = _SeedView([structures[s] for s in sids], self.rng)
        sent, received = _broadcast(view, self.asa)  # type: ignore[arg-type]
        self.sent += sent
        self.received += received
        for c in np.nonzero(view.cdecomp)[0]:
            s = structures[sids[int(c)]]
            if not s.complete and not s.decomposing:
                s.decomposing = True
                s.dirty = True


class _SeedView:
    """The structures as the arrays ggc.sim.engine's broadcast decisions read."""

    def __init__(self, structures: list[Structure], rng: np.random.Generator) -> None:
        self.n = len(structures)
        self._rng = rng
        self.cseed = np.array([1 if s.seed else 0 for s in structures], dtype=np.int32)
        self.csize = np.array([len(s.members) for s in structures], dtype=np.int32)
        self.cdecomp = np.zeros(self.n, dtype=np.int32)

    def next_double(self) -> float:
        return float(self._rng.random())
