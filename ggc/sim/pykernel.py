"""The old import path of :mod:`ggc.sim.kernel.pykernel` (and its return codes and generator),
kept until tests/firmware/test_parity.py imports it from there."""

from __future__ import annotations

from ggc.sim.kernel.pykernel import ssa_run, thesis_run
from ggc.sim.kernel.rng import next_double, next_u64
from ggc.sim.kernel.state import RC_BUFFER, RC_CHECK, RC_STOP

__all__ = ["RC_STOP", "RC_CHECK", "RC_BUFFER", "next_u64", "next_double", "thesis_run", "ssa_run"]
