"""The old import path of :mod:`ggc.sim.kernel.state` (and the generator's seeding), kept until
tests/firmware/test_parity.py imports it from there."""

from __future__ import annotations

from ggc.sim.kernel.rng import MASK64, seed_rng
from ggc.sim.kernel.state import FIELDS, GROUP, KernelState

__all__ = ["FIELDS", "KernelState", "seed_rng", "MASK64", "GROUP"]
