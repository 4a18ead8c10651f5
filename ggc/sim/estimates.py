"""What the figures show of a set of trials, with censoring handled honestly.

A trial that hit its time limit before completing is *right-censored*: its completion time is
only known to exceed the time it stopped at. Dropping such trials biases the mean low, so the
figures use the Kaplan-Meier estimate of the completion-time distribution, and as the central
value its *restricted mean*: the area under the Kaplan-Meier survival curve up to the longest
observed time. With every trial completed it is exactly the plain mean; with some censored it
is a lower bound of the mean, and the figures mark it so. Its 95% interval is a percentile
bootstrap over the trials (resampled with their censoring), which lies between the shortest
and the longest time observed, so never below zero. The bootstrap is seeded, so the same
trials always give the same interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Observation", "PointEstimate", "kaplan_meier", "restricted_mean", "estimate",
           "BOOTSTRAP_RESAMPLES"]

#: Resamples of the bootstrap interval.
BOOTSTRAP_RESAMPLES = 2000
#: The bootstrap's fixed seed (the figures are byte-stable).
_BOOTSTRAP_SEED = 20260101

#: ``(time, completed)``: the completion time of a completed trial, or the time a censored trial
#: stopped at.
Observation = tuple[float, bool]


@dataclass(frozen=True, slots=True)
class PointEstimate:
    """The restricted mean completion time of a set of trials with its 95% bootstrap interval
    (None when no trial completed), the yield, and whether any trial was censored (then the
    value is a lower bound of the mean)."""

    value: float | None
    low: float | None
    high: float | None
    trials: int
    completed: int

    @property
    def yield_(self) -> float:
        return self.completed / self.trials if self.trials else 0.0

    @property
    def censored(self) -> bool:
        return self.completed < self.trials


def kaplan_meier(obs: Sequence[Observation]) -> tuple[list[float], list[float]]:
    """The Kaplan-Meier estimate of P(completed by t): the times at which it steps (the distinct
    completion times) and its value from each on. Censored trials leave the risk set at their
    stopping time without a step."""
    times, done = _arrays(obs)
    ts: list[float] = []
    fs: list[float] = []
    survival = 1.0
    for t in np.unique(times[done]):
        at_risk = int(np.sum(times >= t))
        events = int(np.sum((times == t) & done))
        survival *= 1.0 - events / at_risk
        ts.append(float(t))
        fs.append(1.0 - survival)
    return ts, fs


def restricted_mean(obs: Sequence[Observation]) -> float:
    """The area under the Kaplan-Meier survival curve from 0 to the longest observed time:
    the mean completion time when every trial completed, a lower bound of it otherwise."""
    return _rmst(*_arrays(obs))


def estimate(obs: Sequence[Observation]) -> PointEstimate:
    """The :class:`PointEstimate` of ``obs``."""
    times, done = _arrays(obs)
    n, k = len(times), int(done.sum())
    if k == 0:
        return PointEstimate(None, None, None, n, 0)
    value = _rmst(times, done)
    if n < 2:
        return PointEstimate(value, None, None, n, k)
    rng = np.random.default_rng(_BOOTSTRAP_SEED)
    picks = rng.integers(0, n, size=(BOOTSTRAP_RESAMPLES, n))
    t, d = times[picks], done[picks]
    every = d.all(axis=1)
    stats = np.full(BOOTSTRAP_RESAMPLES, np.nan)
    stats[every] = t[every].mean(axis=1)  # (the common case, at once)
    for r in np.nonzero(~every & d.any(axis=1))[0]:
        stats[r] = _rmst(t[r], d[r])
    stats = stats[np.isfinite(stats)]
    low, high = np.percentile(stats, [2.5, 97.5])
    # Each resample's estimate lies between the shortest and the longest time observed; the
    # percentiles' rounding (1.8999999999999997 for 1.9) and a mean's (three equal times whose
    # mean is an ulp above them) may step outside by an ulp.
    lo, hi = float(times.min()), float(times.max())
    low, high = min(max(float(low), lo), hi), max(min(float(high), hi), lo)
    return PointEstimate(value, low, high, n, k)


def _arrays(obs: Sequence[Observation]) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([float(t) for t, _ in obs], dtype=float),
            np.array([bool(c) for _, c in obs], dtype=bool))


def _rmst(times: np.ndarray, done: np.ndarray) -> float:
    if not done.any():
        return float(times.max())
    if done.all():  # the plain mean, computed as such so that it agrees to the last bit
        return float(times.mean())
    order = np.lexsort((~done, times))  # at a tie, completions before censorings (Kaplan-Meier)
    times, done = times[order], done[order]
    area, last, survival = 0.0, 0.0, 1.0
    n = len(times)
    for i, (t, d) in enumerate(zip(times, done)):
        area += survival * (t - last)
        last = t
        if d:
            survival *= 1.0 - 1.0 / (n - i)
    return float(area)
