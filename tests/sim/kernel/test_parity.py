"""Differential tests: the C kernel and its Python twin, run in lockstep from the same state, leave
the same state after every run (every field, event counts and generator included), and the
engines give the same results on either."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ggc.rules.ir import RuleSet
from ggc.sim import ASAParams, SimParams, get_engine
from ggc.sim.kernel import RC_BUFFER, Kernel, KernelState, load, pykernel
from ggc.sim.kernel.state import FIELDS
from ggc.sim.model import build_model
from tests.sim.helpers import check_invariants, check_propensities, grammar, random_rulesets

#: The C kernel's queues for splitting a component: scratch, filled afresh at each split (the
#: Python twin uses lists of its own), so their contents carry nothing from one run to the next.
SCRATCH = {"qa", "qb"}


def kernel_fields(s: KernelState) -> dict[str, Any]:
    """Every field the kernels share except :data:`SCRATCH`, as plain Python values."""
    out: dict[str, Any] = {}
    for name, kind in FIELDS:
        if name in SCRATCH:
            continue
        value = getattr(s, name)
        out[name] = value.tolist() if kind.startswith("*") else (list(value) if kind == "rng" else value)
    return out


def _run(kernel: Kernel | None, s: KernelState, ssa: bool, steps: int) -> int:
    """Run ``kernel`` (None: the Python twin) for at most ``steps`` more attempts or events."""
    if ssa:
        return kernel.ssa_run(s, 1e9, s.t + steps) if kernel else pykernel.ssa_run(s, 1e9, s.t + steps)
    return kernel.thesis_run(s, s.t + steps) if kernel else pykernel.thesis_run(s, s.t + steps)


def run_in_lockstep(rs: RuleSet, n: int, seed: int, steps: int, ssa: bool, rounds: int,
                    decompose: bool = False, sample_cap: int = 64, sample_dt: float = 0.01) -> KernelState:
    """Both kernels from one state, ``rounds`` runs of ``steps``; after each the states are equal
    and the bookkeeping is right. ``decompose``: mark every seeded structure as decomposing after
    each run, as a broadcast would. Returns the C kernel's final state."""
    model = build_model(rs)
    kernel = load()
    assert kernel is not None
    fast, slow = KernelState(model, n, seed, sample_cap), KernelState(model, n, seed, sample_cap)
    fast.sample_dt = slow.sample_dt = sample_dt
    done = 0
    while done < rounds:
        rc = _run(kernel, fast, ssa, steps)
        assert _run(None, slow, ssa, steps) == rc
        assert kernel_fields(fast) == kernel_fields(slow)
        if rc == RC_BUFFER:
            fast.thin_samples()
            slow.thin_samples()
            continue
        check_invariants(fast)
        check_propensities(fast)
        done += 1
        if decompose:
            for s in (fast, slow):
                for c in range(n):
                    if s.cseed[c]:
                        s.cdecomp[c] = 1
    return fast


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(["snake5", "star", "hexapod", "comb"]), extra=st.integers(0, 6),
       seed=st.integers(0, 2**40), steps=st.integers(1, 4000), ssa=st.booleans(),
       decompose=st.booleans())
def test_both_kernels_keep_the_same_state(name: str, extra: int, seed: int, steps: int, ssa: bool,
                                          decompose: bool) -> None:
    rs = grammar(name, 3.0)
    run_in_lockstep(rs, rs.target.size + extra, seed, steps, ssa, 6, decompose)


@settings(max_examples=30, deadline=None)
@given(case=random_rulesets(), seed=st.integers(0, 2**32), ssa=st.booleans())
def test_both_kernels_keep_the_same_state_on_hand_written_rule_sets(case: tuple[RuleSet, int], seed: int,
                                                                    ssa: bool) -> None:
    rs, n = case
    run_in_lockstep(rs, n, seed, 50, ssa, 8, sample_cap=16, sample_dt=0.05)


@pytest.mark.parametrize("ssa", [False, True])
def test_lockstep_runs_count_their_events(ssa: bool) -> None:
    # The comparison above covers the event counters: here they move, and by the steps asked.
    end = run_in_lockstep(grammar("hexapod", 3.0), 25, 4, 500, ssa, 3)
    assert end.t >= 500 and end.applied.sum() > 0
    if ssa:
        assert 0 < end.fired <= end.t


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


@settings(max_examples=60, deadline=None)
@given(case=random_rulesets(), seed=st.integers(0, 2**32), ssa=st.booleans(),
       asa=st.one_of(st.none(), st.tuples(st.sampled_from([0.5, 3.0]), st.sampled_from([0.0, 0.5, 1.0]),
                                          st.sampled_from([0.0, 0.5, 1.0]))))
def test_hand_written_rule_sets_run_identically_in_both_kernels(case: tuple[RuleSet, int], seed: int, ssa: bool,
                                                               asa: tuple[float, float, float] | None) -> None:
    rs, n = case
    engine = get_engine("ssa" if ssa else "thesis")
    p = SimParams(max_time=3.0 if ssa else 60.0, sample_cap=8,
                  asa=ASAParams(*asa) if asa is not None else None)
    fast = engine.run(rs, n, p, seed)
    slow = engine.run(rs, n, dataclasses.replace(p, python_kernel=True), seed)
    assert fast == slow
    assert fast.completed == (fast.time is not None)
