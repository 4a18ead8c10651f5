"""The censoring-aware estimates the figures show: Kaplan-Meier, its restricted mean, and the
bootstrap interval."""

from __future__ import annotations

import math

from hypothesis import example, given, settings
from hypothesis import strategies as st

from ggc.sim.estimates import estimate, kaplan_meier, restricted_mean


def test_without_censoring_the_restricted_mean_is_the_mean() -> None:
    obs = [(10.0, True), (20.0, True), (60.0, True)]
    assert restricted_mean(obs) == 30.0
    e = estimate(obs)
    assert (e.value, e.completed, e.censored) == (30.0, 3, False)
    assert e.low is not None and e.high is not None and 10.0 <= e.low < 30.0 < e.high <= 60.0


def test_a_censored_trial_stays_at_risk_until_it_stopped() -> None:
    obs = [(10.0, True), (20.0, True), (100.0, False)]
    ts, fs = kaplan_meier(obs)
    assert ts == [10.0, 20.0] and math.isclose(fs[0], 1 / 3) and math.isclose(fs[1], 2 / 3)
    # 1 x 10 + 2/3 x 10 + 1/3 x 80: more than the completed trials' mean (15), which drops the
    # slowest trial; a lower bound of the true mean.
    assert math.isclose(restricted_mean(obs), 10 + 20 / 3 + 80 / 3)
    assert estimate(obs).censored


def test_completions_count_before_censorings_at_the_same_time() -> None:
    _, fs = kaplan_meier([(5.0, False), (5.0, True), (9.0, True)])
    assert math.isclose(fs[0], 1 / 3)


def test_no_completion_gives_no_value() -> None:
    e = estimate([(50.0, False), (50.0, False)])
    assert e.value is None and e.yield_ == 0.0 and e.censored


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.5, 1e6), st.booleans()), min_size=2, max_size=30))
@example([(2.0, False), (2.0, False), (1.9, True)])  # the percentiles' rounding once gave 1.8999…
@example([(174763.2736536244, True)] * 3)  # their mean is an ulp above them
def test_the_interval_lies_within_the_observed_times_and_never_below_zero(
        obs: list[tuple[float, bool]]) -> None:
    e = estimate(obs)
    if e.value is None:
        return
    lo, hi = min(t for t, _ in obs), max(t for t, _ in obs)
    assert e.low is not None and e.high is not None
    assert 0 < lo <= e.low <= e.high <= hi * (1 + 1e-12)
    assert estimate(obs) == e  # seeded: the same trials give the same interval
