"""Simulation engines behind one small interface, and the table of engines by name.

An :class:`Engine` runs one seeded trial of a rule set with ``n_modules`` modules and returns
a :class:`~ggc.sim.metrics.TrialResult`; the same (rule set, n_modules, params, seed) always
gives the same result. The engines ggc ships:

``thesis``
    The scheduler of the thesis's Chapter 3 (docs/semantics.md §4.1): attempts, a frame is N
    attempts.
``ssa``
    The continuous-time Markov chain in which every matching module pair fires a rule at the
    rule's weight as rate constant (mass action), simulated network-free with Gillespie's direct
    method. Time is in the rate constants' time units.
``kinematic``
    2D robots in an arena (:mod:`ggc.sim.kinematic`) whose every decision comes from the
    module controller ``ggc firmware`` generates, compiled with the system C compiler (the
    layer above installs what writes the firmware:
    :func:`ggc.sim.kinematic.engine.set_firmware_source`); time in seconds.
``kinematic-reference``
    The same world with the decisions taken in Python: the differential reference.
``kinematic-ps``
    The Python world with the thesis's Player/Stage protocol (``PLAYER_STAGE``), which the
    controller does not implement.

All apply ASA (:mod:`ggc.sim.asa`) when ``params.asa`` is set. Every engine is listed in one
table, from which :func:`get_engine` builds it, importing its module only when it is asked for
(:mod:`ggc.sim.wellmixed`, :mod:`ggc.sim.kinematic.engine`); :func:`register_engine` adds one.
The trial parameters and the engine interface are in :mod:`ggc.sim.params`.
"""

from __future__ import annotations

from collections.abc import Callable

from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import PLAYER_STAGE
from ggc.sim.params import DEFAULT_MAX_TIME, Engine, SimParams

__all__ = ["ASAParams", "SimParams", "Engine", "register_engine", "get_engine", "engine_names",
           "DEFAULT_MAX_TIME"]


def register_engine(name: str, factory: Callable[[], Engine]) -> None:
    """Make an engine available by name (``ggc simulate --engine NAME``) in this process (and in
    worker processes it forks; spawned ones know only the built-in engines)."""
    _ENGINES[name] = factory


def get_engine(name: str) -> Engine:
    """A new instance of the engine named ``name`` (KeyError if there is none)."""
    return _ENGINES[name]()


def engine_names() -> tuple[str, ...]:
    """The names of every engine, sorted."""
    return tuple(sorted(_ENGINES))


def _thesis() -> Engine:
    # Imported on use: the engines load numpy and their kernels.
    from ggc.sim.wellmixed import ThesisEngine

    return ThesisEngine()


def _ssa() -> Engine:
    from ggc.sim.wellmixed import SSAEngine

    return SSAEngine()


def _kinematic() -> Engine:
    # Imported here, not above: the kinematic engine loads scipy, and most runs do not use it.
    from ggc.sim.kinematic.engine import KinematicEngine

    return KinematicEngine()


def _kinematic_reference() -> Engine:
    from ggc.sim.kinematic.engine import KinematicEngine

    return KinematicEngine(name="kinematic-reference")


def _kinematic_ps() -> Engine:
    from ggc.sim.kinematic.engine import KinematicEngine

    return KinematicEngine(PLAYER_STAGE, name="kinematic-ps")


#: Every engine by name (name → factory): the built-in ones, and those added by
#: :func:`register_engine`.
_ENGINES: dict[str, Callable[[], Engine]] = {
    "thesis": _thesis,
    "ssa": _ssa,
    "kinematic": _kinematic,
    "kinematic-ps": _kinematic_ps,
    "kinematic-reference": _kinematic_reference,
}
