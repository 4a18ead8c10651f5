"""The old import path of :mod:`ggc.sim.kernel.native`, kept until tests/firmware/test_parity.py
and benchmarks/simulate.py import it from there."""

from __future__ import annotations

from ggc.sim.kernel.native import Kernel, kernel_source, load

__all__ = ["Kernel", "load", "kernel_source"]
