"""A built-in 2D kinematic simulator (no physics engine): differential-drive modules that
wander and stop, see their neighbours' states through a camera, dock at ports, detach on
reversals and broadcast (ASA). Registered as the ``kinematic`` engine of ``ggc simulate``, and
as ``kinematic-ps`` with the thesis's Player/Stage protocol (params.PLAYER_STAGE).

Importing this package is cheap (the CLI does it at start-up to register the engine); numpy
and scipy are loaded when the engine or one of the names below is first used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ggc.sim.engine import DEFAULT_MAX_TIME, Engine, register_engine
from ggc.sim.kinematic.params import DEFAULT_MAX_SECONDS, PLAYER_STAGE, KinematicParams

if TYPE_CHECKING:
    from ggc.sim.kinematic.embedding import Embedding, embed, embed_backtracking
    from ggc.sim.kinematic.engine import KinematicEngine, KinematicTrialResult, run_world
    from ggc.sim.kinematic.world import World

__all__ = ["Embedding", "KinematicEngine", "KinematicParams", "KinematicTrialResult", "World",
           "embed", "embed_backtracking", "run_world", "DEFAULT_MAX_SECONDS"]

_LAZY = {"Embedding": "embedding", "embed": "embedding", "embed_backtracking": "embedding",
         "KinematicEngine": "engine", "KinematicTrialResult": "engine", "run_world": "engine",
         "World": "world"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"ggc.sim.kinematic.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'ggc.sim.kinematic' has no attribute '{name}'")


def _engine() -> Engine:
    from ggc.sim.kinematic.engine import KinematicEngine

    return KinematicEngine()


def _engine_ps() -> Engine:
    from ggc.sim.kinematic.engine import KinematicEngine

    return KinematicEngine(PLAYER_STAGE, name="kinematic-ps")


register_engine("kinematic", _engine)
register_engine("kinematic-ps", _engine_ps)
# RunSpec.max_time and the results file report the limit in force.
DEFAULT_MAX_TIME.setdefault("kinematic", DEFAULT_MAX_SECONDS)
DEFAULT_MAX_TIME.setdefault("kinematic-ps", DEFAULT_MAX_SECONDS)
