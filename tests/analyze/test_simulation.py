"""The exact expectations against the simulate issue's engines: the mean of ≥ 200 seeded
trials must hold the exact value in its 99% confidence interval (and a wrong value must not)."""

from __future__ import annotations

import math
import statistics

import pytest

from ggc.analyze import analyse, build_chain
from ggc.rules.ir import RuleSet
from ggc.sim.engine import SimParams, get_engine
from tests.analyze.helpers import grammar, random_tree_rules

T_995_199 = 2.601  # Student t, 99% two-sided, 199 degrees of freedom


def _trials(rs: RuleSet, n: int, engine: str, trials: int, seed: int = 1) -> tuple[float, float]:
    e = get_engine(engine)
    xs = []
    for s in range(seed, seed + trials):
        t = e.run(rs, n, SimParams(max_time=1e12), seed=s).time
        assert t is not None
        xs.append(t)
    mean = statistics.fmean(xs)
    return mean, statistics.stdev(xs) / math.sqrt(trials)


def _inside(exact: float, mean: float, se: float) -> bool:
    return abs(mean - exact) <= T_995_199 * se


@pytest.mark.parametrize(("semantics", "engine"), [("thesis", "thesis"), ("ctmc", "ssa")])
def test_hexapod_mean_within_99ci_of_200_trials(semantics: str, engine: str) -> None:
    rs = grammar("hexapod", 6)
    exact = analyse(build_chain(rs, 23, semantics)).expected
    mean, se = _trials(rs, 23, engine, 200)
    assert _inside(exact, mean, se), (exact, mean, se)
    # the same check rejects an answer 25% off (the twin that shows it can fail)
    assert not _inside(exact * 1.25, mean, se)


@pytest.mark.parametrize(("size", "seed", "extra"), [(5, 1, 0), (6, 2, 1), (7, 3, 0), (6, 4, 2)])
@pytest.mark.parametrize(("semantics", "engine"), [("thesis", "thesis"), ("ctmc", "ssa")])
def test_random_small_trees(size: int, seed: int, extra: int, semantics: str, engine: str) -> None:
    rs = random_tree_rules(size, seed).reweighed(4)
    n = size + extra
    a = analyse(build_chain(rs, n, semantics))
    mean, se = _trials(rs, n, engine, 300, seed=100 * seed)
    assert _inside(a.expected, mean, se), (a.expected, mean, se)
    assert not _inside(a.expected * 1.25, mean, se)


def test_applications_by_kind_against_thesis_trials() -> None:
    rs = random_tree_rules(6, 5).reweighed(3)
    a = analyse(build_chain(rs, 6, "thesis"))
    e = get_engine("thesis")
    runs = [e.run(rs, 6, SimParams(max_time=1e12), seed=s) for s in range(1, 1001)]
    for kind in ("construct", "destroy", "communicate"):
        xs = [r.applications[kind] for r in runs]
        se = statistics.stdev(xs) / math.sqrt(len(xs))
        assert abs(statistics.fmean(xs) - a.applications[kind]) <= 2.576 * se + 1e-9, kind


@pytest.mark.slow
@pytest.mark.parametrize("n", [24, 26])
@pytest.mark.parametrize(("semantics", "engine"), [("thesis", "thesis"), ("ctmc", "ssa")])
def test_hexapod_spare_modules_1000_trials(n: int, semantics: str, engine: str) -> None:
    rs = grammar("hexapod", 6)
    exact = analyse(build_chain(rs, n, semantics)).expected
    e = get_engine(engine)
    xs = [e.run(rs, n, SimParams(max_time=1e12), seed=s).time or math.inf for s in range(1, 1001)]
    se = statistics.stdev(xs) / math.sqrt(len(xs))
    assert abs(statistics.fmean(xs) - exact) <= 2.576 * se, (exact, statistics.fmean(xs), se)
