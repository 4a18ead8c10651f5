"""Statistical agreement, with fixed seeds and stated bounds.

Every bound is a test at a small false-alarm rate (about 1e-3 or less for a correct engine);
the seeds are fixed, so the outcome is reproducible, and each test fails for an engine that is
wrong by the effect sizes the comments name.
"""

from __future__ import annotations

import math
import random
import statistics
from collections.abc import Sequence

import numpy as np
import pytest
from scipy import stats

from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim import ASAParams, SimParams, get_engine
from tests.sim.helpers import grammar

# --------------------------------------------------------------------------------------------
# An independent minimal simulator of docs/semantics.md §4, written from the text, sharing no code
# with ggc.sim: modules in a list, edges in a set, components found by search each time.


def minimal_thesis(rs: RuleSet, n: int, rng: random.Random, max_frames: int) -> float | None:
    label = [rs.free_label] * n
    nbrs: list[set[int]] = [set() for _ in range(n)]

    def component(m: int) -> set[int]:
        seen = {m}
        todo = [m]
        while todo:
            v = todo.pop()
            for w in nbrs[v]:
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        return seen

    for attempt in range(1, max_frames * n + 1):
        m = rng.randrange(n)
        options = [(r, side) for r in rs.rules for side in (0, 1) if r.lhs[side] == label[m]]
        if not options:
            continue
        r, side = rng.choices(options, weights=[float(r.weight) for r, _ in options])[0]
        want = r.lhs[1 - side]
        if r.kind is RuleKind.CONSTRUCT:
            o = rng.choice([k for k in range(n) if k != m])
            if label[o] != want or o in component(m):
                continue
            nbrs[m].add(o)
            nbrs[o].add(m)
        else:
            if not nbrs[m]:
                continue
            o = rng.choice(sorted(nbrs[m]))
            if label[o] != want:
                continue
            if r.kind is RuleKind.DESTROY:
                nbrs[m].discard(o)
                nbrs[o].discard(m)
        label[m], label[o] = r.rhs[side], r.rhs[1 - side]
        # RSGP output: a component of the target's size is the target (docs/semantics.md §3).
        if r.kind is RuleKind.CONSTRUCT and len(component(m)) == rs.target.size:
            return attempt / n
    return None


def minimal_thesis_asa(rs: RuleSet, n: int, rng: random.Random, max_frames: int, msi: float, mpp: float,
                       psplit: float) -> float | None:
    """§4 with §5's broadcasts, written from the text: per-module seed ids and decomposition flags,
    kept equal across each component."""
    label = [rs.free_label] * n
    nbrs: list[set[int]] = [set() for _ in range(n)]
    seed: list[int | None] = [None] * n
    decomposing = [False] * n
    next_seed = 0
    options = {lab: [(r, side) for r in rs.rules for side in (0, 1) if r.lhs[side] == lab] for lab in rs.labels}

    def component(m: int) -> set[int]:
        seen = {m}
        todo = [m]
        while todo:
            v = todo.pop()
            for w in nbrs[v]:
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        return seen

    def mark(part: set[int], s: int | None, d: bool) -> None:
        for v in part:
            seed[v] = s if len(part) > 1 else None
            decomposing[v] = d if len(part) > 1 else False

    broadcast = 1
    for attempt in range(1, max_frames * n + 1):
        if attempt > round(broadcast * msi * n):
            broadcast += 1
            comps: dict[int, set[int]] = {}
            for v in range(n):
                if seed[v] is not None:
                    comps.setdefault(seed[v], set()).add(v)  # type: ignore[arg-type]
            sizes = {k: len(c) for k, c in comps.items()}
            doomed = set()
            for s_ in sizes:
                for r_ in sizes:
                    if r_ != s_ and rng.random() < mpp:
                        if sizes[s_] > sizes[r_] or (sizes[s_] == sizes[r_] and rng.random() < psplit):
                            doomed.add(r_)
            for k in doomed:
                for v in comps[k]:
                    decomposing[v] = True
        m = rng.randrange(n)
        opts = [(r, side) for r, side in options[label[m]] if not decomposing[m] or r.reverse_of is not None]
        if not opts:
            continue
        r, side = rng.choices(opts, weights=[float(r.weight) for r, _ in opts])[0]
        want = r.lhs[1 - side]
        if r.kind is RuleKind.CONSTRUCT:
            o = rng.choice([k for k in range(n) if k != m])
            cm, co = component(m), component(o)
            if label[o] != want or o in cm:
                continue
            if r.reverse_of is None and decomposing[o]:
                continue
            x, y = (m, o) if side == 0 else (o, m)
            cx, cy = (cm, co) if side == 0 else (co, cm)
            if len(cx) == 1 and len(cy) == 1:
                new_seed: int | None = next_seed
                next_seed += 1
            else:
                big = cx if len(cx) >= len(cy) else cy
                small = cy if big is cx else cx
                new_seed = seed[next(iter(big))] if seed[next(iter(big))] is not None else seed[next(iter(small))]
            d = decomposing[x] or decomposing[y]
            nbrs[m].add(o)
            nbrs[o].add(m)
            label[m], label[o] = r.rhs[side], r.rhs[1 - side]
            mark(cx | cy, new_seed, d)
            if len(cx | cy) == rs.target.size:
                return attempt / n
        else:
            if not nbrs[m]:
                continue
            o = rng.choice(sorted(nbrs[m]))
            if label[o] != want:
                continue
            label[m], label[o] = r.rhs[side], r.rhs[1 - side]
            if r.kind is RuleKind.DESTROY:
                x, y = (m, o) if side == 0 else (o, m)
                s_, d = seed[m], decomposing[m]
                nbrs[m].discard(o)
                nbrs[o].discard(m)
                px, py = component(x), component(y)
                keep, other = (px, py) if len(px) >= len(py) else (py, px)
                mark(keep, s_, d)
                mark(other, None, d)
    return None


def ks_statistic(a: Sequence[float], b: Sequence[float]) -> float:
    """The two-sample Kolmogorov-Smirnov distance sup |F_a - F_b| (the p-value is not used:
    the decision is against :func:`ks_critical`)."""
    return float(stats.ks_2samp(a, b, method="asymp").statistic)


def ks_critical(n: int, m: int, c_alpha: float = 1.949) -> float:
    """Two-sample KS critical value at alpha = 0.001 (asymptotic; conservative with ties)."""
    return c_alpha * math.sqrt((n + m) / (n * m))


def _compare_with_minimal(name: str, n: int, frr: float, k: int, seed: int) -> None:
    rs = grammar(name, frr)
    rng = random.Random(seed)
    ref = [minimal_thesis(rs, n, rng, 10**6) for _ in range(k)]
    ours = [get_engine("thesis").run(rs, n, SimParams(sample_cap=4), seed * 100003 + i).time for i in range(k)]
    assert None not in ref and None not in ours
    a = [float(x) for x in ref if x is not None]
    b = [float(x) for x in ours if x is not None]
    assert ks_statistic(a, b) < ks_critical(len(a), len(b)), (statistics.mean(a), statistics.mean(b))


def test_thesis_engine_matches_an_independent_simulator() -> None:
    # 400 trials each: the test detects a shift of about 15% of the mean.
    _compare_with_minimal("snake5", 6, 3.0, 400, 7)


@pytest.mark.slow
@pytest.mark.parametrize("name,n,frr", [("snake5", 5, 2.0), ("star", 10, 4.0), ("comb", 19, 6.0)])
def test_thesis_engine_matches_an_independent_simulator_more(name: str, n: int, frr: float) -> None:
    _compare_with_minimal(name, n, frr, 1500 if name != "comb" else 300, 11)


def _compare_asa_with_minimal(name: str, n: int, frr: float, asa: ASAParams, k: int, seed: int) -> None:
    rs = grammar(name, frr)
    rng = random.Random(seed)
    ref = [minimal_thesis_asa(rs, n, rng, 10**6, asa.msi, asa.mpp, asa.psplit) for _ in range(k)]
    ours = [get_engine("thesis").run(rs, n, SimParams(asa=asa, sample_cap=4), seed * 100003 + i).time
            for i in range(k)]
    a = [float(x) for x in ref if x is not None]
    b = [float(x) for x in ours if x is not None]
    assert len(a) == len(b) == k
    assert ks_statistic(a, b) < ks_critical(len(a), len(b)), (statistics.mean(a), statistics.mean(b))


def test_thesis_asa_matches_an_independent_simulator() -> None:
    # A case where ASA matters: with these parameters plain RSGP takes about twice as long and
    # its KS distance to ASA is about 0.33, twice the critical value.
    _compare_asa_with_minimal("star", 14, 6.0, ASAParams(msi=10.0, mpp=0.7, psplit=0.5), 300, 3)


@pytest.mark.slow
def test_thesis_asa_matches_an_independent_simulator_hexapod() -> None:
    _compare_asa_with_minimal("hexapod", 30, 6.0, ASAParams(msi=50.0, mpp=1.0, psplit=0.0), 200, 5)


def test_ks_can_tell_different_samples_apart() -> None:
    # The statistic itself can fail: FRR 3 and FRR 6 give different completion times.
    rs3, rs6 = grammar("snake5", 3.0), grammar("snake5", 6.0)
    a = [get_engine("thesis").run(rs3, 6, SimParams(sample_cap=4), i).time or 0.0 for i in range(400)]
    b = [get_engine("thesis").run(rs6, 6, SimParams(sample_cap=4), i).time or 0.0 for i in range(400)]
    assert ks_statistic(a, b) > ks_critical(400, 400)


# --------------------------------------------------------------------------------------------
# ssa: the exact expected completion time of an RSGP snake, from the CTMC over "multisets of
# partial snakes" (an RSGP snake grown from an end has one structure per length 2..L-1).


def exact_snake_time(length: int, n: int, w: float) -> float:
    states: list[tuple[int, ...]] = []
    index: dict[tuple[int, ...], int] = {}

    def intern(s: tuple[int, ...]) -> int:
        s = tuple(sorted(s))
        if s not in index:
            index[s] = len(states)
            states.append(s)
        return index[s]

    intern(())
    trans: list[list[tuple[int | None, float]]] = []
    i = 0
    while i < len(states):
        s = states[i]
        free = n - sum(s)
        out: list[tuple[int | None, float]] = []
        if free >= 2:  # seed: every pair of free modules, at weight w
            out.append((intern(s + (2,)), w * free * (free - 1) / 2))
        for j, k in enumerate(s):
            rest = s[:j] + s[j + 1:]
            if free >= 1:  # grow: the growth point with any free module
                out.append((None if k + 1 == length else intern(rest + (k + 1,)), w * free))
            # shrink: the reversal of the last construction, rate 1
            out.append((intern(rest + (k - 1,)) if k > 2 else intern(rest), 1.0))
        trans.append(out)
        i += 1
    size = len(states)
    a = np.zeros((size, size))
    b = np.ones(size)
    for i, out in enumerate(trans):
        total = sum(rate for _, rate in out)
        a[i, i] = total
        for j, rate in out:
            if j is not None:
                a[i, j] -= rate
    return float(np.linalg.solve(a, b)[0])


def test_exact_snake_time_by_hand() -> None:
    # Length 3, 3 modules: T0 = 1/(3w) + T1, T1 = 1/(w+1) + T0/(w+1)  =>  T0 = (w+1)/(3w^2) + 1/w.
    w = 2.0
    assert exact_snake_time(3, 3, w) == pytest.approx((w + 1) / (3 * w * w) + 1 / w)


def _ssa_mean_check(n: int, w: float, k: int, seed: int) -> None:
    rs = grammar("snake5", w)
    assert not any(r.kind is RuleKind.COMMUNICATE for r in rs.rules)
    exact = exact_snake_time(5, n, w)
    times = [get_engine("ssa").run(rs, n, SimParams(sample_cap=4), seed + i).time for i in range(k)]
    xs = [float(t) for t in times if t is not None]
    assert len(xs) == k
    mean, sd = statistics.fmean(xs), statistics.stdev(xs)
    # 4 standard errors: a false alarm about 6e-5 of the time for a correct engine.
    assert abs(mean - exact) < 4 * sd / math.sqrt(k), (mean, exact, sd)


def test_ssa_mean_matches_the_exact_expected_time() -> None:
    _ssa_mean_check(6, 3.0, 1000, 1)


@pytest.mark.slow
@pytest.mark.parametrize("n,w", [(5, 1.0), (7, 2.0), (9, 6.0)])
def test_ssa_mean_matches_the_exact_expected_time_more(n: int, w: float) -> None:
    _ssa_mean_check(n, w, 20000, 100)


def test_ssa_mean_check_can_fail() -> None:
    # The same check against the exact time with one module fewer (an off-by-one) is refuted.
    rs = grammar("snake5", 3.0)
    xs = [get_engine("ssa").run(rs, 6, SimParams(sample_cap=4), 1 + i).time or 0.0 for i in range(1000)]
    wrong = exact_snake_time(5, 5, 3.0)
    assert abs(statistics.fmean(xs) - wrong) > 4 * statistics.stdev(xs) / math.sqrt(len(xs))


# --------------------------------------------------------------------------------------------
# ASA.


def _welch_t(a: Sequence[float], b: Sequence[float]) -> float:
    va, vb = statistics.variance(a), statistics.variance(b)
    return (statistics.fmean(a) - statistics.fmean(b)) / math.sqrt(va / len(a) + vb / len(b))


def _times(engine: str, rs: RuleSet, n: int, asa: ASAParams | None, k: int, seed: int) -> list[float]:
    out = [get_engine(engine).run(rs, n, SimParams(asa=asa, sample_cap=4), seed + i).time for i in range(k)]
    assert None not in out
    return [float(x) for x in out if x is not None]


def test_asa_msi_50_lowers_the_hexapod_mean_time_thesis() -> None:
    # Thesis scheduler, 30 modules (7 spare): plain RSGP about 800 frames, ASA about 400.
    rs = grammar("hexapod", 6.0)
    plain = _times("thesis", rs, 30, None, 80, 1)
    asa = _times("thesis", rs, 30, ASAParams(msi=50), 80, 1)
    assert _welch_t(plain, asa) > 3.1  # one-sided, alpha = 0.001


def test_asa_lowers_the_hexapod_mean_time_ssa() -> None:
    rs = grammar("hexapod", 6.0)
    plain = _times("ssa", rs, 23, None, 60, 1)
    asa = _times("ssa", rs, 23, ASAParams(msi=1.0), 60, 1)
    assert _welch_t(plain, asa) > 3.1


@pytest.mark.slow
def test_asa_msi_50_lowers_the_hexapod_mean_time_at_23_modules_frr_12() -> None:
    rs = grammar("hexapod", 12.0)
    plain = _times("thesis", rs, 23, None, 600, 5)
    asa = _times("thesis", rs, 23, ASAParams(msi=50), 600, 5)
    assert _welch_t(plain, asa) > 3.1


@pytest.mark.slow
def test_asa_with_mpp_zero_has_the_plain_distribution() -> None:
    # Exact equality per seed is tested elsewhere; here different seeds, same distribution.
    rs = grammar("hexapod", 6.0)
    plain = _times("thesis", rs, 23, None, 300, 1)
    asa = _times("thesis", rs, 23, ASAParams(msi=50, mpp=0.0), 300, 100000)
    assert ks_statistic(plain, asa) < ks_critical(300, 300)
