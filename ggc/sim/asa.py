"""Accelerated Self-Assembly (ASA, the thesis's Algorithm 5; docs/semantics.md §5): its
parameters and the decisions of one broadcast, which every engine applies the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ggc.sim.kernel.state import KernelState

__all__ = ["ASAParams", "broadcast"]


@dataclass(frozen=True, slots=True)
class ASAParams:
    """Accelerated Self-Assembly (docs/semantics.md §5).

    ``msi``: message sending interval (frames, or time units for ``ssa``); ``mpp``: message
    propagation probability; ``psplit``: probability that a receiver of equal size decomposes.
    """

    msi: float = 50.0
    mpp: float = 1.0
    psplit: float = 0.0

    def __post_init__(self) -> None:
        if not (self.msi > 0 and math.isfinite(self.msi)):
            raise ValueError(f"MSI must be a positive number, not {self.msi}")
        for name, p in (("MPP", self.mpp), ("Psplit", self.psplit)):
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} is a probability in [0, 1], not {p}")


def broadcast(st: KernelState, asa: ASAParams) -> tuple[int, int]:
    """Every live seed broadcasts its size; returns (messages sent, messages received) and sets
    ``st.cdecomp`` of every receiver that starts decomposing.

    ``st`` is a trial's kernel state, or a view with the same ``n``, ``cseed``, ``csize``,
    ``cdecomp`` and ``next_double`` (the kinematic engine's structures). Sizes are those at the
    broadcast instant. Draws happen only for probabilities strictly between 0 and 1, so that
    MPP = 0 leaves the trajectory exactly that of plain RSGP.
    """
    n = st.n
    seeds = [c for c in range(n) if st.cseed[c] and st.csize[c] >= 2]
    sizes = {c: int(st.csize[c]) for c in seeds}
    sent = received = 0
    decompose: set[int] = set()
    for s in seeds:
        sent += 1
        for r in seeds:
            if r == s:
                continue
            if asa.mpp < 1.0 and not (asa.mpp > 0.0 and st.next_double() < asa.mpp):
                continue
            received += 1
            if sizes[s] > sizes[r]:
                decompose.add(r)
            elif sizes[s] == sizes[r]:
                if asa.psplit >= 1.0 or (asa.psplit > 0.0 and st.next_double() < asa.psplit):
                    decompose.add(r)
    for r in decompose:
        st.cdecomp[r] = 1
    return sent, received
