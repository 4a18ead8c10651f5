"""Whether one set of trials completes sooner than another, and how many trials tell.

The comparison is the one-sided Mann-Whitney U test of completion times with censored trials
ranked as the longest: a trial that hit the time limit is known only to take longer than the
limit, so it ranks above every completed trial and ties with the other censored ones. That is
exact, not an approximation, when every censored trial stopped at or after every completion
(one time limit for all trials, as in a sweep); :func:`compare_times` refuses other censoring.

The effect it measures is the *probability of superiority*: the chance that a trial of the
first set completes before one of the second, ties counted half (0.5: no difference, 1: every
trial of the first set is faster). Its 95% interval is a seeded percentile bootstrap over each
set's trials. The trials a comparison needs for a given power follow from the effect by
Noether's formula for the U test with equal groups, n = (z₁₋α + z_power)² / (6 (p - ½)²) per set
(Noether 1987, J. Amer. Statist. Assoc. 82:645); :func:`resampled_power` checks it by drawing
trials from a pilot's, ties and censoring included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from ggc.sim.estimates import Observation

__all__ = ["Comparison", "compare_times", "superiority", "trials_for_power", "power_for_trials",
           "resampled_power", "BOOTSTRAP_RESAMPLES"]

#: Resamples of the bootstrap interval of the probability of superiority.
BOOTSTRAP_RESAMPLES = 2000
#: The bootstrap's fixed seed (the same trials always give the same interval).
_BOOTSTRAP_SEED = 20260101

_NORMAL = NormalDist()
_phi = _NORMAL.cdf  # the standard normal distribution function
_z = _NORMAL.inv_cdf  # and its quantiles


@dataclass(frozen=True, slots=True)
class Comparison:
    """The one-sided Mann-Whitney comparison of trials ``a`` against trials ``b``: the
    probability of superiority of ``a`` (P(a's trial completes first) + ½ P(tie)) with its 95%
    bootstrap interval, and the p-value of the hypothesis that ``a`` completes no sooner than
    ``b`` (normal approximation with the tie correction and the continuity correction)."""

    a_trials: int
    b_trials: int
    superiority: float
    low: float
    high: float
    p: float


def compare_times(a: Sequence[Observation], b: Sequence[Observation]) -> Comparison:
    """The :class:`Comparison` of ``a`` against ``b``. ValueError if either is empty, or if a
    trial was censored before some completion (ranking it as the longest would then be a guess:
    compare such trials with a survival test instead)."""
    ka, kb = _keys(a, b)
    p = _p_less(ka, kb)
    rng = np.random.default_rng(_BOOTSTRAP_SEED)
    stats = np.array([_superiority(rng.choice(ka, len(ka)), np.sort(rng.choice(kb, len(kb))))
                      for _ in range(BOOTSTRAP_RESAMPLES)])
    low, high = np.percentile(stats, [2.5, 97.5])
    return Comparison(len(ka), len(kb), _superiority(ka, np.sort(kb)), float(low), float(high), p)


def superiority(a: Sequence[Observation], b: Sequence[Observation]) -> float:
    """P(a trial of ``a`` completes before one of ``b``) + ½ P(tie), censored trials ranked as
    the longest (ValueError as for :func:`compare_times`)."""
    ka, kb = _keys(a, b)
    return _superiority(ka, np.sort(kb))


def trials_for_power(superiority: float, power: float = 0.8, alpha: float = 0.05) -> int:
    """The trials per set for which the one-sided U test at level ``alpha`` detects a
    probability of superiority ``superiority`` with probability ``power`` (Noether's formula,
    equal sets, rounded up). ValueError unless 0.5 < superiority <= 1 and 0 < alpha < 0.5 <=
    power < 1: at 0.5 or below there is no effect in the tested direction to detect."""
    _check(superiority, alpha)
    if not 0.5 <= power < 1.0:
        raise ValueError(f"the power must be in [0.5, 1), not {power}")
    z = _z(1.0 - alpha) + _z(power)
    return math.ceil(z * z / (6.0 * (superiority - 0.5) ** 2))


def power_for_trials(superiority: float, trials: int, alpha: float = 0.05) -> float:
    """The power of the one-sided U test at level ``alpha`` with ``trials`` per set for a
    probability of superiority ``superiority`` (Noether's approximation, the inverse of
    :func:`trials_for_power`)."""
    _check(superiority, alpha)
    if trials < 1:
        raise ValueError(f"the trials must be at least 1, not {trials}")
    return _phi(math.sqrt(6.0 * trials) * (superiority - 0.5) - _z(1.0 - alpha))


def resampled_power(a: Sequence[Observation], b: Sequence[Observation], trials: int,
                    alpha: float = 0.05, resamples: int = 1000, seed: int = 1) -> float:
    """The fraction of ``resamples`` simulated comparisons, each of ``trials`` trials drawn with
    replacement from ``a`` and as many from ``b``, in which the one-sided U test rejects at
    level ``alpha``: the power at ``trials`` if ``a`` and ``b`` are the populations (a pilot's
    trials stand for them). Seeded: the same arguments give the same fraction."""
    if trials < 1 or resamples < 1:
        raise ValueError("trials and resamples must be at least 1")
    ka, kb = _keys(a, b)
    rng = np.random.default_rng(seed)
    hits = sum(_p_less(rng.choice(ka, trials), rng.choice(kb, trials)) < alpha for _ in range(resamples))
    return hits / resamples


def _keys(a: Sequence[Observation], b: Sequence[Observation]) -> tuple[np.ndarray, np.ndarray]:
    """The ranking keys of ``a`` and ``b``: a completion's time, +inf for a censored trial."""
    if not a or not b:
        raise ValueError("each set needs at least one trial")
    done = [t for t, c in (*a, *b) if c]
    stops = [t for t, c in (*a, *b) if not c]
    if done and stops and min(stops) < max(done):
        raise ValueError(f"a trial was censored at {min(stops)}, before a completion at {max(done)}: "
                         "ranking it as the longest would be a guess")
    ka = np.array([float(t) if c else math.inf for t, c in a])
    kb = np.array([float(t) if c else math.inf for t, c in b])
    return ka, kb


def _superiority(ka: np.ndarray, sorted_kb: np.ndarray) -> float:
    left = np.searchsorted(sorted_kb, ka, side="left")
    right = np.searchsorted(sorted_kb, ka, side="right")
    wins = (len(sorted_kb) - right).sum() + 0.5 * (right - left).sum()
    return float(wins) / (len(ka) * len(sorted_kb))


def _p_less(ka: np.ndarray, kb: np.ndarray) -> float:
    """The one-sided p-value that ``ka`` is stochastically smaller than ``kb``: the normal
    approximation of U with the tie and continuity corrections, as scipy's asymptotic
    ``mannwhitneyu(alternative="less")`` computes it (a test checks), without its per-call
    overhead in :func:`resampled_power`'s thousands of tests; 1.0 when every key is the same."""
    n1, n2 = len(ka), len(kb)
    both = np.concatenate([ka, kb])
    # (+inf ranks as the largest value, and every censored trial ties with the others)
    _, inverse, counts = np.unique(both, return_inverse=True, return_counts=True)
    ends = np.cumsum(counts)
    ranks = (ends - (counts - 1) / 2.0)[inverse]
    u = float(ranks[:n1].sum()) - n1 * (n1 + 1) / 2.0  # pairs in which a's trial is the slower
    n = n1 + n2
    var = n1 * n2 / 12.0 * ((n + 1) - float((counts ** 3 - counts).sum()) / (n * (n - 1)))  # (n >= 2)
    if var <= 0.0:
        return 1.0
    z = (u - n1 * n2 / 2.0 + 0.5) / math.sqrt(var)
    return _phi(z)


def _check(superiority: float, alpha: float) -> None:
    if not 0.5 < superiority <= 1.0:
        raise ValueError(f"the probability of superiority must be in (0.5, 1], not {superiority}")
    if not 0.0 < alpha < 0.5:
        raise ValueError(f"the level must be in (0, 0.5), not {alpha}")
