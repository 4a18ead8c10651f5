"""Simulation of rule sets: the thesis's scheduler, a CTMC (Gillespie) engine, ASA broadcast,
metrics, results (``ggc-sim/1``: read here, written by :mod:`ggc.emit.sim_results`), plots,
sweeps.

The names below are loaded on first use, so that commands which do not simulate (every ``ggc``
command builds the whole argument parser) do not pay for numpy and the kernels.
"""

from __future__ import annotations

from ggc._lazy import lazy_getattr

_EXPORTS = {
    "ASAParams": "ggc.sim.asa",
    "Engine": "ggc.sim.params",
    "SimParams": "ggc.sim.params",
    "engine_names": "ggc.sim.engine",
    "get_engine": "ggc.sim.engine",
    "register_engine": "ggc.sim.engine",
    "Series": "ggc.sim.metrics",
    "Summary": "ggc.sim.metrics",
    "TrialResult": "ggc.sim.metrics",
    "summarize": "ggc.sim.metrics",
}

__all__ = list(_EXPORTS)


__getattr__ = lazy_getattr("ggc.sim", _EXPORTS)
