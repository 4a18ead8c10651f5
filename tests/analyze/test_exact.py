"""Closed forms on tiny chains, computed by hand from docs/semantics.md §4 and the ssa engine's mass
action, against the analyser; structural facts; monotone and limiting behaviour in FRR."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggc.analyze import analyse, build_chain
from ggc.analyze.optimise import optimise_frr
from ggc.analyze.solve import completion_curve, transition_matrix
from ggc.model.chain import ChainTooLarge
from tests.analyze.helpers import dimer, grammar, random_tree_rules, trimer


def test_dimer_thesis_completes_in_the_first_attempt() -> None:
    # N = 2: either module, either side of A A, the other module is free: always applies.
    a = analyse(build_chain(dimer(), 2, "thesis"))
    assert a.expected == pytest.approx(0.5, rel=1e-12)  # one attempt = 1/2 frame
    assert a.std == pytest.approx(0.0, abs=1e-9)
    assert a.applications["construct"] == pytest.approx(1.0)


def test_dimer_ctmc_is_one_exponential() -> None:
    a = analyse(build_chain(dimer(2.5), 2, "ctmc"), curve_points=5, horizon=2.0)
    assert a.expected == pytest.approx(1 / 2.5, rel=1e-12)
    assert a.std == pytest.approx(1 / 2.5, rel=1e-9)
    for t, p in zip(a.curve_times, a.curve_probability):
        assert p == pytest.approx(1 - math.exp(-2.5 * t), abs=1e-10)


def _trimer_thesis(m: float) -> tuple[float, float, float]:
    """Per attempt with N = 3 (derivation in docs/analyze.md): all free -> dimer with 2/3
    (pick r1 on either side, 2m of W_A = 3m, partner free); from the dimer R S + A:
    R picks its reversal (1/3); S picks the reversal (1/3 · 1/(m+1)) or the final rule with the
    free module as partner (1/3 · m/(m+1) · 1/2); A picks S A on side 1 with S as partner
    (1/3 · 1/3 · 1/2)."""
    p01 = 2 / 3
    p10 = 1 / 3 + 1 / (3 * (m + 1))
    p1g = m / (6 * (m + 1)) + 1 / 18
    return p01, p10, p1g


@pytest.mark.parametrize("m", [0.5, 1.0, 3.0, 6.0, 40.0])
def test_trimer_thesis_mean_std_and_curve_by_hand(m: float) -> None:
    p01, p10, p1g = _trimer_thesis(m)
    e1 = (1 + p10 / p01) / p1g  # attempts from the dimer
    e0 = 1 / p01 + e1
    ch = build_chain(trimer(m), 3, "thesis")
    assert ch.n_states == 3
    a = analyse(ch, curve_points=30, horizon=40.0)
    assert a.expected == pytest.approx(e0 / 3, rel=1e-10)
    # the distribution, iterated by hand over the 2 transient states
    P = np.array([[1 - p01, p01], [p10, 1 - p10 - p1g]])
    v = np.array([1.0, 0.0])
    mean = second = 0.0
    surv = [1.0]
    for k in range(1, 20000):
        nv = v @ P
        pk = v.sum() - nv.sum()  # P(T = k attempts)
        mean += k * pk
        second += k * k * pk
        v = nv
        surv.append(float(v.sum()))
    assert mean / 3 == pytest.approx(a.expected, rel=1e-9)
    assert math.sqrt(second - mean**2) / 3 == pytest.approx(a.std, rel=1e-8)
    for t, p in zip(a.curve_times, a.curve_probability):
        assert p == pytest.approx(1 - surv[int(math.floor(t * 3 + 1e-9))], abs=1e-9)


@pytest.mark.parametrize("m", [0.5, 1.0, 6.0])
def test_trimer_ctmc_by_hand(m: float) -> None:
    # all free: A A over C(3,2) pairs at rate m; dimer: S A (one pair) at m, the edge at 1
    e0 = 1 / (3 * m) + 1 / m + 1 / (3 * m * m)
    a = analyse(build_chain(trimer(m), 3, "ctmc"))
    assert a.expected == pytest.approx(e0, rel=1e-10)
    # second moment by hand: E[T^2] = 2 A^-1 m1 with A = [[3m, -3m], [-1, m + 1]]
    A = np.array([[3 * m, -3 * m], [-1.0, m + 1.0]])
    m1 = np.linalg.solve(A, np.ones(2))
    m2 = 2 * np.linalg.solve(A, m1)
    assert a.std == pytest.approx(math.sqrt(m2[0] - m1[0] ** 2), rel=1e-9)
    # destroys: from the dimer each exit is the reversal with 1/(m+1), so 1/m of them on average
    assert a.applications["destroy"] == pytest.approx(1 / m, rel=1e-9)
    assert a.applications["construct"] == pytest.approx(2 + 1 / m, rel=1e-9)


def test_trimer_with_a_spare_module_thesis() -> None:
    # N = 4 changes every probability (1/N, 1/(N-1)); checked against the hand chain with the
    # first step's probability: all free, r1 picked 2/3, partner free: 2/3.
    ch = build_chain(trimer(2.0), 4, "thesis")
    a = analyse(ch)
    assert math.isfinite(a.expected) and a.expected > 0
    m = transition_matrix(ch, ch.weights())
    assert m[0].sum() == pytest.approx(2 / 3)


def test_construct_minus_destroy_is_the_target_edges_at_n_equal_v() -> None:
    rs = grammar("hexapod")
    for sem in ("thesis", "ctmc"):
        a = analyse(build_chain(rs, 23, sem), frr=6)
        assert a.applications["construct"] - a.applications["destroy"] == pytest.approx(22, rel=1e-8)
        assert a.applications["forward"] + a.applications["reversal"] == pytest.approx(
            a.applications["construct"] + a.applications["destroy"] + a.applications["communicate"], rel=1e-10)


def test_chain_matches_the_verifier_state_count() -> None:
    from ggc.model.explore import explore
    from ggc.model.types import ComponentTypes

    for name, n in (("hexapod", 23), ("star", 10), ("snake5", 6)):
        rs = grammar(name)
        ex = explore(ComponentTypes(rs), n)
        ch = build_chain(rs, n, "thesis")
        assert ch.n_states == len(ex.states)
        assert set(ch.states) == set(ex.states)


def test_thesis_rows_are_substochastic_and_ctmc_rates_are_mass_action() -> None:
    rs = random_tree_rules(6, 3)
    ch = build_chain(rs, 7, "thesis")
    rows = np.asarray(transition_matrix(ch, ch.weights(4)).sum(axis=1)).ravel()
    assert rows.max() <= 1 + 1e-12 and rows[~ch.goal].min() > 0
    ct = build_chain(rs, 7, "ctmc")
    # all free: only A A, at rate w · C(7, 2)
    assert transition_matrix(ct, ct.weights(4))[0].sum() == pytest.approx(4 * 21)


def test_frr_to_infinity_with_n_equal_v_thesis_limit_and_monotone() -> None:
    # trimer, N = 3: the expected time falls with m towards the hand limit (R's only candidate
    # stays its reversal): p10 -> 1/3, p1g -> 2/9, E -> (3/2 + 1.5/(2/9))/3 frames
    limit = (1.5 + (1 + 0.5) / (2 / 9)) / 3
    ch = build_chain(trimer(1.0), 3, "thesis")
    times = [analyse(ch, frr=m).expected for m in (1, 2, 4, 8, 16, 1e3, 1e6)]
    assert all(x > y for x, y in zip(times, times[1:]))
    assert times[-1] == pytest.approx(limit, rel=1e-5)


@pytest.mark.parametrize(("name", "semantics", "frrs"), [("hexapod", "ctmc", (30, 100, 300)),
                                                         ("star", "thesis", (1e3, 1e4, 1e5))])
def test_frr_to_infinity_with_n_equal_v_diverges(name: str, semantics: str,
                                                 frrs: tuple[float, float, float]) -> None:
    # With N = |V| fast forward rules let seeds share the modules out; only the reversals
    # (weight 1) free them, so past the optimum the expected time grows without bound.
    rs = grammar(name)
    ch = build_chain(rs, rs.target.size, semantics)
    ts = [analyse(ch, frr=m).expected for m in frrs]
    assert ts[0] < ts[1] < ts[2]
    assert ts[2] > 3 * ts[1]


def test_frr_to_infinity_on_a_path_ctmc_tends_to_one_reversal() -> None:
    # snake5 with N = |V| under mass action: the limit is finite (about one reversal's time)
    ch = build_chain(grammar("snake5"), 5, "ctmc")
    ts = [analyse(ch, frr=m).expected for m in (10, 100, 1000, 1e5)]
    assert all(x > y for x, y in zip(ts, ts[1:]))
    assert ts[-1] == pytest.approx(1.0, rel=1e-3)


def test_optimum_is_a_minimum_of_the_scan() -> None:
    ch = build_chain(grammar("hexapod"), 23, "thesis")
    opt = optimise_frr(ch, 1, 30)
    assert opt.integer is not None and opt.real is not None
    assert opt.integer_time == min(t for _f, t in opt.scan)
    assert abs(opt.real - opt.integer) <= 1
    assert opt.real_time <= opt.integer_time + 1e-12
    eps = 1e-2
    here = analyse(ch, frr=opt.real).expected
    assert here == pytest.approx(opt.real_time, rel=1e-12)
    assert analyse(ch, frr=opt.real + eps).expected >= here - 1e-9
    assert analyse(ch, frr=max(1.0, opt.real - eps)).expected >= here - 1e-9


def test_forward_only_has_infinite_expected_time_and_completion_below_one() -> None:
    rs = grammar("star").without_reversals()
    a = analyse(build_chain(rs, rs.target.size, "thesis"), frr=6)
    assert a.expected == math.inf
    assert 0 < a.completion_probability < 1


@pytest.mark.parametrize("name,n", [("hexapod", 23), ("snake5", 7), ("snake5", 11), ("snake5", 30)])
def test_the_curve_of_a_rule_set_that_can_get_stuck_settles_at_its_completion_probability(
        name: str, n: int) -> None:
    """Forward-only rule sets complete with probability below 1: the default horizon is where
    the curve comes within 0.1% of that limit (it once tried to reach 99.9% and allocated
    petabytes)."""
    rs = grammar(name).without_reversals()
    for semantics in ("thesis", "ctmc"):
        a = analyse(build_chain(rs, n, semantics), frr=6, curve_points=50, horizon=None)
        assert a.curve_skipped is None
        p = np.array(a.curve_probability)
        limit = a.completion_probability
        assert 0 < limit < 1 and (np.diff(p) >= -1e-12).all()
        # (a probability below the float resolution of 1 - limit leaves nothing to wait for)
        assert math.isfinite(a.curve_times[-1]) and (a.curve_times[-1] > 0 or limit < 1e-15)
        # within 0.1% in uniformisation steps; the last grid point averages over the steps around it
        assert limit * (1 - 5e-3) - 1e-15 <= p[-1] <= limit + 1e-9


def test_completion_curve_is_monotone_and_reaches_the_mean() -> None:
    ch = build_chain(grammar("snake5"), 6, "ctmc")
    a = analyse(ch, frr=3, curve_points=200, horizon=None)
    p = np.array(a.curve_probability)
    assert (np.diff(p) >= -1e-12).all() and p[0] == 0.0 and p[-1] > 0.99
    # E[T] = integral of the survival function
    t = np.array(a.curve_times)
    area = float(((1 - p[1:]) + (1 - p[:-1])) @ np.diff(t)) / 2
    assert area == pytest.approx(a.expected, rel=2e-2)
    grid, probs = completion_curve(ch, ch.weights(3), float(t[-1]), 5)
    assert probs[-1] == pytest.approx(p[-1], abs=1e-9)


def test_state_limit() -> None:
    with pytest.raises(ChainTooLarge):
        build_chain(grammar("hexapod"), 23, "thesis", max_states=100)
    with pytest.raises(ValueError):
        build_chain(dimer(), 1, "thesis")
    with pytest.raises(ValueError):
        build_chain(dimer(), 2, "markov")
