"""What every simulation engine shares: the parameters of a trial (:class:`SimParams`), the
interface an engine offers (:class:`Engine`), and the default time limits by engine name.

The engines themselves live in :mod:`ggc.sim.wellmixed` (``thesis``, ``ssa``) and
:mod:`ggc.sim.kinematic` (``kinematic``, ``kinematic-ps``); :mod:`ggc.sim.engine` lists them all.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import RUN_TOO_LARGE
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import DEFAULT_MAX_SECONDS
from ggc.sim.metrics import TrialResult

__all__ = ["check_memory", "ASAParams", "SimParams", "Engine", "DEFAULT_MAX_TIME"]

#: Default time limits: frames for ``thesis``, time units for ``ssa``, seconds for the
#: kinematic engines.
DEFAULT_MAX_TIME = {"thesis": 200_000.0, "ssa": 20_000.0,
                    "kinematic": DEFAULT_MAX_SECONDS, "kinematic-ps": DEFAULT_MAX_SECONDS}


@dataclass(frozen=True, slots=True)
class SimParams:
    """What a trial needs besides the rule set, the module count and the seed."""

    max_time: float | None = None  # None: the engine's default (DEFAULT_MAX_TIME)
    asa: ASAParams | None = None
    #: Largest number of samples kept per trial (the interval doubles when it would be exceeded).
    sample_cap: int = 256
    #: Force the Python kernel (identical results, slower); for tests and machines without cc.
    python_kernel: bool = False

    def __post_init__(self) -> None:
        if self.sample_cap < 2:
            raise ValueError(f"sample_cap must be at least 2, not {self.sample_cap}")
        if self.max_time is not None and not (self.max_time > 0 and math.isfinite(self.max_time)):
            raise ValueError(f"max_time must be a positive number, not {self.max_time}")


@runtime_checkable
class Engine(Protocol):
    """A seeded, reproducible simulator of one rule set."""

    name: str
    #: What ``TrialResult.time`` counts: "frames", "time units" or "seconds".
    time_unit: str

    def run(self, ruleset: RuleSet, n_modules: int, params: SimParams, seed: int) -> TrialResult:
        """One trial; identical inputs give an identical result."""
        ...


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(need: int, what: str) -> None:
    """GgcError ``run-too-large`` when ``what`` (a phrase: "a trial of 10 modules") would need
    more than this machine's memory, ``need`` bytes: refused before anything is allocated."""
    have = _physical_memory()
    if have is not None and need > have:
        raise GgcError(Diagnostic(
            f"{what} needs about {need / 2**30:,.1f} GiB, more than this machine's "
            f"{have / 2**30:,.1f} GiB", RUN_TOO_LARGE, hint="simulate fewer --modules"))
