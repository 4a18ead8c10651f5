"""What one trial measures, and the summary over trials.

Per trial: completed, time to completion (frames for ``thesis``, time units
for ``ssa``), the largest structure over time, the number of live seeds over time, the
structure-size histogram over time, rule applications by kind, and messages sent and received.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Series", "TrialResult", "Summary", "summarize", "t_quantile_975"]


@dataclass(frozen=True, slots=True)
class Series:
    """Samples at evenly spaced times (the spacing doubles as a run grows, so that at most a
    fixed number are kept), plus the final state. ``histogram[i]`` is ((size, count), ...)
    for the sizes present at ``time[i]`` (free modules are size 1)."""

    time: tuple[float, ...]
    largest: tuple[int, ...]
    seeds: tuple[int, ...]
    histogram: tuple[tuple[tuple[int, int], ...], ...]

    def to_json(self) -> dict[str, Any]:
        return {"time": list(self.time), "largest": list(self.largest), "seeds": list(self.seeds),
                "histogram": [[list(p) for p in h] for h in self.histogram]}


@dataclass(frozen=True, slots=True)
class TrialResult:
    """One trial. ``time`` is None when the target was not completed by the time limit;
    ``end_time`` is when the trial stopped; ``steps`` counts attempts (``thesis``) or events
    that changed the configuration (``ssa``)."""

    seed: int
    completed: bool
    time: float | None
    end_time: float
    steps: int
    applications: dict[str, int]
    messages_sent: int
    messages_received: int
    series: Series

    def to_json(self, with_series: bool = True) -> dict[str, Any]:
        d: dict[str, Any] = {"seed": self.seed, "completed": self.completed, "time": self.time,
                             "end_time": self.end_time, "steps": self.steps,
                             "applications": dict(self.applications),
                             "messages": {"sent": self.messages_sent, "received": self.messages_received}}
        if with_series:
            d["series"] = self.series.to_json()
        return d


@dataclass(frozen=True, slots=True)
class Summary:
    """Completion times of the completed trials; ``yield_`` is the completed fraction.

    The 95% confidence interval is Student's t interval of the mean of the completed trials
    (None with fewer than 2). Note that with a time limit the completed trials' mean is biased
    low when the yield is below 1; ``yield_`` says how much that matters.
    """

    trials: int
    completed: int
    yield_: float
    mean: float | None
    median: float | None
    std: float | None
    ci95: tuple[float, float] | None
    min: float | None
    max: float | None

    def to_json(self) -> dict[str, Any]:
        return {"trials": self.trials, "completed": self.completed, "yield": self.yield_,
                "mean": self.mean, "median": self.median, "std": self.std,
                "ci95": list(self.ci95) if self.ci95 is not None else None,
                "min": self.min, "max": self.max}


# Two-sided 97.5% quantiles of Student's t for small degrees of freedom; normal beyond.
_T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def t_quantile_975(df: int) -> float:
    if df < 1:
        raise ValueError("degrees of freedom must be positive")
    if df <= len(_T975):
        return _T975[df - 1]
    # Cornish-Fisher expansion around the normal quantile; good to 1e-3 for df > 30.
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def summarize(results: Sequence[TrialResult]) -> Summary:
    times = [r.time for r in results if r.completed and r.time is not None]
    k = len(times)
    n = len(results)
    if k == 0:
        return Summary(n, 0, 0.0 if n else math.nan, None, None, None, None, None, None)
    mean = statistics.fmean(times)
    std = statistics.stdev(times) if k > 1 else None
    ci = None
    if std is not None:
        h = t_quantile_975(k - 1) * std / math.sqrt(k)
        ci = (mean - h, mean + h)
    return Summary(n, k, k / n, mean, statistics.median(times), std, ci, min(times), max(times))
