"""Simulation of rule sets: the thesis's scheduler, a CTMC (Gillespie) engine, ASA broadcast,
metrics, results (``ggc-sim/1``), plots, sweeps and the thesis's experiments."""

from ggc.sim.engine import (
    ASAParams,
    Engine,
    SimParams,
    engine_names,
    get_engine,
    register_engine,
)
from ggc.sim.metrics import Series, Summary, TrialResult, summarize

__all__ = ["ASAParams", "Engine", "SimParams", "engine_names", "get_engine", "register_engine",
           "Series", "Summary", "TrialResult", "summarize"]
