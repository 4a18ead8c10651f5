"""What every simulation engine shares: the parameters of a trial (:class:`SimParams`), the
interface an engine offers (:class:`Engine`), and the default time limits by engine name.

The engines themselves live in :mod:`ggc.sim.wellmixed` (``thesis``, ``ssa``) and
:mod:`ggc.sim.kinematic` (``kinematic``, ``kinematic-reference``, ``kinematic-ps``); :mod:`ggc.sim.engine` lists them all.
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
                    "kinematic": DEFAULT_MAX_SECONDS, "kinematic-ps": DEFAULT_MAX_SECONDS,
                    "kinematic-reference": DEFAULT_MAX_SECONDS}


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


#: The environment variable that replaces this machine's memory as the limit of the estimates
#: below (bytes, or with a K/M/G/T suffix): ``GGC_MEMORY_LIMIT=64G`` for a run known to fit in
#: swap or compressed memory, or a smaller figure on a shared machine. ``ggc --memory-limit``
#: sets it.
MEMORY_LIMIT_ENV = "GGC_MEMORY_LIMIT"


def parse_size(text: str) -> int:
    """Bytes in ``text``: a whole number with an optional K, M, G or T suffix (powers of 1024).
    ValueError otherwise."""
    t = text.strip().upper().removesuffix("B").removesuffix("I")
    scale = 1
    if t[-1:] in ("K", "M", "G", "T"):
        scale = 1024 ** ("KMGT".index(t[-1]) + 1)
        t = t[:-1]
    if not t.isdigit() or len(t) > 15 or int(t) <= 0:
        raise ValueError(f"{text!r} is not a size (a positive whole number, optionally with K, M, G or T)")
    return int(t) * scale


def _memory_limit() -> tuple[int | None, str]:
    """The memory the estimates are held to, and what it is."""
    env = os.environ.get(MEMORY_LIMIT_ENV)
    if env:
        try:
            limit = parse_size(env)
            return limit, f"limit of {_human(limit)} ({MEMORY_LIMIT_ENV})"
        except ValueError:
            pass  # the command line checks the flag; a bad variable falls back to the machine
    try:
        have = int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None, ""
    return have, f"machine's {_human(have)}"


def _human(n: int) -> str:
    """``n`` bytes in binary units, three significant figures at most: ``3.6 TiB``."""
    value, unit = float(n), "bytes"
    for u in ("KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if value < 1024:
            break
        value, unit = value / 1024, u
    return f"{n:,} bytes" if unit == "bytes" else f"{value:,.3g} {unit}" if value < 1000 else f"{value:,.0f} {unit}"


def check_memory(need: int, what: str, hint: str = "simulate fewer --modules") -> None:
    """GgcError ``run-too-large`` when ``what`` (a phrase: "a trial of 10 modules") would need
    more than this machine's memory (or the limit set by :data:`MEMORY_LIMIT_ENV`), ``need``
    bytes: refused before anything is allocated."""
    have, which = _memory_limit()
    if have is not None and need > have:
        raise GgcError(Diagnostic(
            f"{what} needs about {_human(need)}, more than this {which}",
            RUN_TOO_LARGE, hint=f"{hint}; or raise the limit with ggc --memory-limit SIZE if "
                                "the estimate is wrong for this machine"))


#: What one finished trial holds in memory, at least: the result and its sampled series (about
#: 1.4–2 kB per module measured on snake5 and the hexapod; half that is assumed, so that the
#: estimate never refuses a run that fits).
TRIAL_BYTES = 500
TRIAL_BYTES_PER_MODULE = 700


def check_trials(trials: int, n_modules: int) -> None:
    """GgcError ``run-too-large`` when the results of ``trials`` trials of ``n_modules``
    modules, all kept until the run ends, would not fit in this machine's memory."""
    check_memory(trials * (TRIAL_BYTES + TRIAL_BYTES_PER_MODULE * n_modules),
                 f"keeping the results of {trials:,} trials of {n_modules:,} modules",
                 hint="run fewer --trials")
