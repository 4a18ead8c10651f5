"""The simulation kernels of the ``thesis`` and ``ssa`` engines: ``_kernel.c``, compiled at first
use and loaded by :mod:`~ggc.sim.kernel.native`, and its Python twin
:mod:`~ggc.sim.kernel.pykernel`, which gives identical results draw for draw.

Both work on one :class:`~ggc.sim.kernel.state.KernelState` and draw from one generator
(:mod:`~ggc.sim.kernel.rng`). Imports go one way: ``rng`` ← ``state`` ← ``pykernel``, ``native``;
nothing here knows the engines that drive the kernels.
"""

from __future__ import annotations

from ggc.sim.kernel.native import Kernel, load
from ggc.sim.kernel.state import RC_BUFFER, RC_CHECK, RC_STOP, KernelState

__all__ = ["Kernel", "KernelState", "load", "RC_STOP", "RC_CHECK", "RC_BUFFER"]
