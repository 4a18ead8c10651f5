"""Engines: determinism, the C and Python kernels agree, invariants, completion detection."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ggc.sim import ASAParams, Engine, SimParams, get_engine, pykernel
from ggc.sim.engine import engine_names, register_engine
from ggc.sim.model import build_model, tree_canonical
from ggc.sim.native import load
from ggc.sim.state import KernelState, seed_rng
from tests.sim.helpers import check_invariants, check_propensities, grammar, hand_ruleset


def test_both_engines_registered_and_follow_the_protocol() -> None:
    assert {"thesis", "ssa"} <= set(engine_names())
    for name in ("thesis", "ssa"):
        e = get_engine(name)
        assert isinstance(e, Engine)
        assert e.name == name


def test_registry_accepts_a_new_engine() -> None:
    class Fake:
        name = "fake"
        time_unit = "ticks"

        def run(self, ruleset, n_modules, params, seed):  # type: ignore[no-untyped-def]
            return get_engine("thesis").run(ruleset, n_modules, params, seed)

    register_engine("fake", Fake)
    assert get_engine("fake").run(grammar("snake5"), 5, SimParams(), 3) == \
        get_engine("thesis").run(grammar("snake5"), 5, SimParams(), 3)


def test_the_c_kernel_is_built_here() -> None:
    # gcc is on every machine of this project's kind; the speed goals depend on it.
    assert load() is not None


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_same_seed_same_result(engine: str) -> None:
    rs = grammar("hexapod")
    p = SimParams(max_time=4000 if engine == "thesis" else 40.0, asa=ASAParams(40 if engine == "thesis" else 2.0, 0.6, 0.3))
    a = get_engine(engine).run(rs, 23, p, 11)
    b = get_engine(engine).run(rs, 23, p, 11)
    c = get_engine(engine).run(rs, 23, p, 12)
    assert a == b
    assert a != c


CASES = [("snake5", 7, 3.0), ("hexapod", 26, 6.0), ("star", 11, 2.0), ("deeptree", 17, 4.0)]


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
@pytest.mark.parametrize("name,n,frr", CASES)
def test_c_and_python_kernels_agree(engine: str, name: str, n: int, frr: float) -> None:
    rs = grammar(name, frr)
    limit = 1500.0 if engine == "thesis" else 6.0
    for asa in (None, ASAParams(msi=limit / 7, mpp=0.7, psplit=0.5)):
        for seed in (1, 2):
            p = SimParams(max_time=limit, asa=asa, sample_cap=16)
            fast = get_engine(engine).run(rs, n, p, seed)
            slow = get_engine(engine).run(rs, n, dataclasses.replace(p, python_kernel=True), seed)
            assert fast == slow


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_sampling_does_not_change_the_trajectory(engine: str) -> None:
    rs = grammar("hexapod")
    a = get_engine(engine).run(rs, 23, SimParams(sample_cap=4), 5)
    b = get_engine(engine).run(rs, 23, SimParams(sample_cap=512), 5)
    assert (a.time, a.steps, a.applications) == (b.time, b.steps, b.applications)
    assert len(a.series.time) <= 5 and len(b.series.time) > 5


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_mpp_zero_is_plain_rsgp_exactly(engine: str) -> None:
    rs = grammar("hexapod")
    for seed in range(4):
        plain = get_engine(engine).run(rs, 23, SimParams(), seed)
        asa = get_engine(engine).run(rs, 23, SimParams(asa=ASAParams(msi=50 if engine == "thesis" else 1.0,
                                                                         mpp=0.0, psplit=1.0)), seed)
        assert asa.messages_received == 0
        assert asa.messages_sent > 0
        assert (asa.time, asa.steps, asa.applications) == (plain.time, plain.steps, plain.applications)


def test_completed_trials_end_with_a_complete_largest_structure() -> None:
    rs = grammar("hexapod")
    for engine in ("thesis", "ssa"):
        r = get_engine(engine).run(rs, 23, SimParams(), 3)
        assert r.completed and r.time == r.end_time
        assert r.series.largest[-1] == 23
        assert r.applications["construct"] - r.applications["destroy"] == 22


def test_time_limit_gives_an_incomplete_trial() -> None:
    r = get_engine("thesis").run(grammar("hexapod", 1.0), 23, SimParams(max_time=50), 0)
    assert not r.completed and r.time is None and r.end_time == 50


def test_completion_is_isomorphism_not_size() -> None:
    # Target: a star with three arms (4 modules). These rules only grow paths, so components of
    # size 4 appear all the time, but none is the target.
    rs = hand_ruleset([("c", "x"), ("c", "y"), ("c", "z")], [
        ("construct", ("A", "A"), ("S", "E"), 5, None),
        ("construct", ("E", "A"), ("P", "E"), 5, None),
        ("destroy", ("S", "E"), ("A", "A"), 1, 1),
        ("destroy", ("P", "E"), ("E", "A"), 1, 2),
    ])
    for engine in ("thesis", "ssa"):
        r = get_engine(engine).run(rs, 4, SimParams(max_time=300 if engine == "thesis" else 30.0), 1)
        assert not r.completed
    # The kernel did report size-4 components (each one a path, so rejected).
    model = build_model(rs)
    state = KernelState(model, 4, 1, 8)
    checks = 0
    while state.t < 4 * 300:
        rc = pykernel.thesis_run(state, 4 * 300)
        if rc == pykernel.RC_BUFFER:
            state.thin_samples()
        elif rc == pykernel.RC_CHECK:
            checks += 1
            members, edges = state.component_members(int(state.check_comp))
            assert len(members) == 4 and tree_canonical(members, edges) != model.target_canonical
    assert checks > 0
    # ... and the same grammar with a path target completes.
    path = hand_ruleset([("a", "b"), ("b", "c"), ("c", "d")], [
        ("construct", ("A", "A"), ("S", "E"), 5, None),
        ("construct", ("E", "A"), ("P", "E"), 5, None),
        ("destroy", ("S", "E"), ("A", "A"), 1, 1),
        ("destroy", ("P", "E"), ("E", "A"), 1, 2),
    ])
    assert get_engine("thesis").run(path, 4, SimParams(max_time=300), 1).completed


def test_tree_canonical() -> None:
    path = tree_canonical([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)])
    assert tree_canonical([5, 6, 7, 8], [(7, 5), (8, 6), (5, 6)]) == path
    assert tree_canonical([0, 1, 2, 3], [(0, 1), (0, 2), (0, 3)]) != path
    assert tree_canonical([0, 1, 2], [(0, 1)]) == -1  # not a tree: too few edges
    assert tree_canonical([0, 1, 2, 3], [(0, 1), (1, 0), (2, 3)]) == -1  # disconnected


def test_each_side_counts_in_the_rule_tables() -> None:
    m = build_model(grammar("snake5"))
    free = m.free
    rows = range(m.cand_start[free], m.cand_start[free] + m.cand_count[free])
    sides = sorted((int(m.cand_rule[i]), int(m.cand_side[i])) for i in rows)
    assert (0, 0) in sides and (0, 1) in sides  # A A is listed for both sides
    assert m.cand_total[free] == pytest.approx(sum(6.0 for _ in sides))


def test_rng_matches_reference_values() -> None:
    # splitmix64(0) first output, the published reference value.
    assert seed_rng(0)[0] == 0xE220A8397B1DCDAF
    r = [1, 2, 3, 4]
    assert pykernel.next_u64(r) == 11520  # xoshiro256** reference: rotl(2*5, 7) * 9


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_bad_module_count_is_rejected(engine: str) -> None:
    with pytest.raises(ValueError):
        get_engine(engine).run(grammar("snake5"), 1, SimParams(), 0)


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(["snake5", "star", "hexapod", "comb"]), extra=st.integers(0, 6),
       seed=st.integers(0, 2**40), steps=st.integers(1, 4000), ssa=st.booleans(),
       decompose=st.booleans())
def test_kernel_bookkeeping_invariants(name: str, extra: int, seed: int, steps: int, ssa: bool,
                                       decompose: bool) -> None:
    rs = grammar(name, 3.0)
    model = build_model(rs)
    n = rs.target.size + extra
    kernel = load()
    assert kernel is not None
    for k in (kernel, None):
        state = KernelState(model, n, seed, 64)
        state.sample_dt = 0.01
        done = 0
        while done < 6:
            if ssa:
                rc = k.ssa_run(state, 1e9, state.t + steps) if k else pykernel.ssa_run(state, 1e9, state.t + steps)
            else:
                rc = k.thesis_run(state, state.t + steps) if k else pykernel.thesis_run(state, state.t + steps)
            if rc == pykernel.RC_BUFFER:
                state.thin_samples()
                continue
            check_invariants(state)
            check_propensities(state)
            done += 1
            if decompose:  # mark every seeded structure as decomposing, as a broadcast would
                for c in range(n):
                    if state.cseed[c]:
                        state.cdecomp[c] = 1


_LABELS = ("A", "B", "C", "D")


@st.composite
def random_rulesets(draw: st.DrawFn) -> tuple[object, int]:
    """Hand-written rule sets with no RSGP structure: any kinds, labels, weights, reversals."""
    k = draw(st.integers(1, 7))
    rules = []
    for i in range(k):
        kind = draw(st.sampled_from(["construct", "destroy", "communicate"]))
        lhs = (draw(st.sampled_from(_LABELS)), draw(st.sampled_from(_LABELS)))
        rhs = (draw(st.sampled_from(_LABELS)), draw(st.sampled_from(_LABELS)))
        w = draw(st.sampled_from([0.5, 1, 2, 3.25, 6]))
        rev = draw(st.one_of(st.none(), st.integers(1, k))) if i > 0 else None
        rules.append((kind, lhs, rhs, w, rev))
    size = draw(st.integers(2, 5))
    edges = [(f"v{draw(st.integers(0, j - 1))}", f"v{j}") for j in range(1, size)]
    n = draw(st.integers(2, 9))
    return hand_ruleset(edges, rules), n


@settings(max_examples=60, deadline=None)
@given(case=random_rulesets(), seed=st.integers(0, 2**32), ssa=st.booleans(),
       asa=st.one_of(st.none(), st.tuples(st.sampled_from([0.5, 3.0]), st.sampled_from([0.0, 0.5, 1.0]),
                                          st.sampled_from([0.0, 0.5, 1.0]))))
def test_hand_written_rule_sets_run_identically_in_both_kernels(case: tuple[object, int], seed: int, ssa: bool,
                                                               asa: tuple[float, float, float] | None) -> None:
    rs, n = case
    engine = get_engine("ssa" if ssa else "thesis")
    p = SimParams(max_time=3.0 if ssa else 60.0, sample_cap=8,
                  asa=ASAParams(*asa) if asa is not None else None)
    fast = engine.run(rs, n, p, seed)  # type: ignore[arg-type]
    slow = engine.run(rs, n, dataclasses.replace(p, python_kernel=True), seed)  # type: ignore[arg-type]
    assert fast == slow
    assert fast.completed == (fast.time is not None)


@settings(max_examples=30, deadline=None)
@given(case=random_rulesets(), seed=st.integers(0, 2**32), ssa=st.booleans())
def test_hand_written_rule_sets_keep_the_bookkeeping(case: tuple[object, int], seed: int, ssa: bool) -> None:
    rs, n = case
    model = build_model(rs)  # type: ignore[arg-type]
    state = KernelState(model, n, seed, 16)
    state.sample_dt = 0.05
    kernel = load()
    assert kernel is not None
    for _ in range(8):
        rc = kernel.ssa_run(state, 1e9, state.t + 50) if ssa else kernel.thesis_run(state, state.t + 50)
        if rc == pykernel.RC_BUFFER:
            state.thin_samples()
            continue
        check_invariants(state)
        if ssa:
            check_propensities(state)
