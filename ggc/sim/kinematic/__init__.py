"""A built-in 2D kinematic simulator (no physics engine): differential-drive modules that
wander and stop, see their neighbours' states through a camera, dock at ports, detach on
reversals and broadcast (ASA). It is the ``kinematic`` engine of ``ggc simulate``, and
``kinematic-ps`` with the thesis's Player/Stage protocol (params.PLAYER_STAGE); both are listed
in ``ggc.sim.engine``'s table of engines.

Importing this package loads nothing and registers nothing: each name below loads its module
(and numpy and scipy) on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ggc._lazy import lazy_getattr

if TYPE_CHECKING:
    from ggc.sim.kinematic.embedding import Embedding, embed, embed_backtracking
    from ggc.sim.kinematic.engine import KinematicEngine, KinematicTrialResult, run_world
    from ggc.sim.kinematic.params import DEFAULT_MAX_SECONDS, KinematicParams
    from ggc.sim.kinematic.world import World

_EXPORTS = {
    "Embedding": "ggc.sim.kinematic.embedding",
    "embed": "ggc.sim.kinematic.embedding",
    "embed_backtracking": "ggc.sim.kinematic.embedding",
    "KinematicEngine": "ggc.sim.kinematic.engine",
    "KinematicTrialResult": "ggc.sim.kinematic.engine",
    "run_world": "ggc.sim.kinematic.engine",
    "DEFAULT_MAX_SECONDS": "ggc.sim.kinematic.params",
    "KinematicParams": "ggc.sim.kinematic.params",
    "World": "ggc.sim.kinematic.world",
}

__all__ = ["Embedding", "KinematicEngine", "KinematicParams", "KinematicTrialResult", "World",
           "embed", "embed_backtracking", "run_world", "DEFAULT_MAX_SECONDS"]

__getattr__ = lazy_getattr("ggc.sim.kinematic", _EXPORTS)
