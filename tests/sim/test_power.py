"""The comparison of two sets of trials (the one-sided Mann-Whitney U test with censored trials as
the longest), its effect size, and the trials a stated power needs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats  # type: ignore[import-untyped]
from hypothesis import given, settings
from hypothesis import strategies as st

from ggc.sim.estimates import estimate
from ggc.sim.power import (
    compare_times,
    power_for_trials,
    resampled_power,
    superiority,
    trials_for_power,
)
from ggc.sim.sweep import read_tidy_csv
from tests.conftest import ROOT

DATA = ROOT / "docs" / "data"


def test_superiority_counts_the_pairs_in_which_the_first_set_completes_first() -> None:
    # (1, 2) and (1, 3) won, (3, 2) lost, (3, 3) tied: 2.5 of 4 pairs.
    assert superiority([(1.0, True), (3.0, True)], [(2.0, True), (3.0, True)]) == 0.625


def test_a_censored_trial_ranks_above_every_completion_and_ties_with_the_censored() -> None:
    a = [(10.0, True), (100.0, False)]
    b = [(50.0, True), (100.0, False)]
    assert superiority(a, b) == 0.625  # 10 beats both, the censored one loses to 50, ties with C
    assert superiority([(100.0, False)], [(99.0, True)]) == 0.0


def test_censoring_before_a_completion_is_refused() -> None:
    with pytest.raises(ValueError, match="censored at 50"):
        compare_times([(50.0, False)], [(60.0, True)])
    with pytest.raises(ValueError, match="at least one trial"):
        superiority([], [(1.0, True)])


times = st.lists(st.tuples(st.sampled_from([1.0, 2.0, 3.0, 5.0, 8.0]), st.booleans()), min_size=1, max_size=25)


@settings(max_examples=80, deadline=None)
@given(times, times)
def test_the_p_value_is_scipys_asymptotic_mann_whitney(a: list[tuple[float, bool]],
                                                       b: list[tuple[float, bool]]) -> None:
    # Censored trials at the common limit 10 (after every completion), as a sweep's are.
    a = [(t, True) if c else (10.0, False) for t, c in a]
    b = [(t, True) if c else (10.0, False) for t, c in b]
    c = compare_times(a, b)
    ka = [t if d else math.inf for t, d in a]
    kb = [t if d else math.inf for t, d in b]
    if len(set(ka + kb)) == 1:
        assert c.p == 1.0 and c.superiority == 0.5
        return
    ref = scipy.stats.mannwhitneyu(ka, kb, alternative="less", method="asymptotic")
    assert math.isclose(c.p, float(ref.pvalue), rel_tol=1e-9, abs_tol=1e-12)
    # U counts the pairs in which a's trial is the slower: the superiority's complement.
    assert math.isclose(c.superiority, 1.0 - float(ref.statistic) / (len(a) * len(b)))
    assert c.low <= c.superiority <= c.high
    assert compare_times(a, b) == c  # seeded: the same trials give the same interval


def test_noethers_trial_count() -> None:
    # (z_0.95 + z_0.8)^2 / (6 x 0.1^2) = 6.1826 / 0.06 = 103.04
    assert trials_for_power(0.6) == 104
    assert trials_for_power(0.6, power=0.9, alpha=0.025) == math.ceil(
        (1.959964 + 1.281552) ** 2 / 0.06 + 1e-9)
    assert trials_for_power(1.0) == 5


@settings(max_examples=60, deadline=None)
@given(st.floats(0.52, 0.95), st.floats(0.01, 0.2), st.floats(0.55, 0.99))
def test_power_for_trials_inverts_trials_for_power(p: float, alpha: float, power: float) -> None:
    n = trials_for_power(p, power, alpha)
    assert power_for_trials(p, n, alpha) >= power - 1e-9
    if n > 1:
        assert power_for_trials(p, n - 1, alpha) < power


def test_no_effect_in_the_tested_direction_needs_no_finite_count() -> None:
    for bad in (0.5, 0.4, 1.2):
        with pytest.raises(ValueError, match="superiority"):
            trials_for_power(bad)
    with pytest.raises(ValueError, match="power"):
        trials_for_power(0.6, power=1.0)
    with pytest.raises(ValueError, match="level"):
        power_for_trials(0.6, 10, alpha=0.5)


def test_resampling_a_pilot_gives_noethers_power() -> None:
    rng = np.random.default_rng(7)
    # Two populations 0.36 standard deviations apart: a probability of superiority near 0.6.
    a = [(float(x), True) for x in rng.normal(10.0, 1.0, 400)]
    b = [(float(x), True) for x in rng.normal(10.36, 1.0, 400)]
    n = trials_for_power(superiority(a, b))
    assert 80 < n < 130
    assert abs(resampled_power(a, b, n, resamples=600) - 0.8) < 0.05
    assert resampled_power(a, b, n, resamples=600) == resampled_power(a, b, n, resamples=600)
    # With no difference the test rejects at about its level.
    assert resampled_power(a, a, n, resamples=600) < 0.08


def test_the_figures_docs_kinematic_quotes_for_fig_5_8_are_the_datas() -> None:
    """docs/kinematic.md ("Fig. 5.8") quotes these from docs/data/'s CSVs."""
    pilot = {(p["msi"], p["psplit"]): o for p, o in read_tidy_csv(str(DATA / "ps5.8-pilot.csv"))[1]}
    quoted = {0.0: (0.526, 0.342, 0.718, 0.39, 1496), 1.0: (0.511, 0.328, 0.695, 0.46, 8142)}
    for psplit, (sup, low, high, p, needed) in quoted.items():
        c = compare_times(pilot[(30.0, psplit)], pilot[(180.0, psplit)])
        assert (round(c.superiority, 3), round(c.low, 3), round(c.high, 3), round(c.p, 2)) == (sup, low, high, p)
        assert trials_for_power(c.superiority) == needed
    a, b = pilot[(30.0, 0.0)], pilot[(180.0, 0.0)]
    assert round(power_for_trials(superiority(a, b), 600), 2) == 0.47
    assert round(resampled_power(a, b, 600), 2) == 0.45

    _, points = read_tidy_csv(str(DATA / "ps5.8-power.csv"))
    assert [(p["msi"], p["psplit"], len(o)) for p, o in points] == [(30.0, 0.0, 600), (180.0, 0.0, 600)]
    fast, slow = (o for _, o in points)
    c = compare_times(fast, slow)
    assert (round(c.superiority, 3), round(c.low, 3), round(c.high, 3), round(c.p, 3)) == (0.540, 0.507, 0.572, 0.008)
    assert trials_for_power(c.superiority) == 647 and round(power_for_trials(c.superiority, 600), 2) == 0.77
    assert [sum(done for _, done in o) for o in (fast, slow)] == [503, 550]
    differ = [(x, y) for x, y in zip(fast, slow) if x != y]
    assert len(differ) == 308 and sum(x[1] and (not y[1] or x[0] < y[0]) for x, y in differ) == 193
    assert [round(estimate(o).value or 0.0) for o in (fast, slow)] == [750, 641]
