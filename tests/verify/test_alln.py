"""--all-n: every z3 / counter-abstraction verdict cross-checked with the explicit explorer."""

from __future__ import annotations

import random
from pathlib import Path

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_mutations import MUTATIONS, mutate
from verify_helpers import random_tree_edges, rsgp

from ggc.model.explore import explore
from ggc.model.types import ComponentTypes
from ggc.rules.ir import RuleSet
from ggc.verify.alln import prove_all_n
from ggc.verify.properties import verify_run

GRAMMARS = Path(__file__).resolve().parents[2] / "grammars"


def _deadlocks(model: ComponentTypes, n: int) -> int:
    ex = explore(model, n, max_states=200_000)
    assert not ex.truncated
    return sum(1 for i in range(len(ex.states))
               if ex.offsets[i] == ex.offsets[i + 1] and not ex.goal[i])


def cross_check(rs: RuleSet, extra: int = 2) -> None:
    model = ComponentTypes(rs)
    proof = prove_all_n(model)
    v = rs.target.size
    explored = range(2, v + extra + 1)
    runs = {n: {f.name: f for f in verify_run(model, n, max_states=200_000).findings} for n in explored}
    for name in ("safety", "stability", "single-irreversible"):
        claim = proof.claim(name)
        for n, by in runs.items():
            if name == "single-irreversible":
                ok = by[name].numbers["not_undone"] == 0 and rs.final_rule is not None
            else:
                ok = by[name].verdict == "pass"
            if claim.verdict == "proved":
                assert ok, (name, n)
            elif claim.verdict == "fail" and claim.from_n is not None and n >= claim.from_n:
                assert not ok, (name, n, claim.text)
    reach = proof.claim("target-reachable")
    for n, by in runs.items():
        goal_seen = by["stability"].numbers["complete_types"] > 0
        if reach.verdict == "proved" and reach.from_n is not None and n >= reach.from_n:
            assert goal_seen, n
    dead = proof.claim("deadlock-freedom")
    if dead.verdict == "proved":
        for n in range(v, v + extra + 1):
            assert _deadlocks(model, n) == 0, n


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 8), st.integers(0, 10**6))
def test_rsgp_is_proved_for_all_n_and_the_explorer_agrees(n: int, seed: int) -> None:
    rs = rsgp(random_tree_edges(n, seed))
    proof = prove_all_n(ComponentTypes(rs))
    for name in ("safety", "stability", "single-irreversible", "target-reachable", "deadlock-freedom"):
        assert proof.claim(name).verdict == "proved", (name, proof.claim(name).text)
    assert proof.claim("completion").verdict == "unproved"
    cross_check(rs)


@settings(max_examples=15, deadline=None)
@given(st.integers(3, 7), st.integers(0, 10**6))
def test_forward_only_deadlocks_are_seen_by_both(n: int, seed: int) -> None:
    rs = rsgp(random_tree_edges(n, seed)).without_reversals()
    model = ComponentTypes(rs)
    proof = prove_all_n(model)
    assert proof.claim("single-irreversible").verdict == "fail"
    dead = proof.claim("deadlock-freedom")
    if _deadlocks(model, n) > 0:
        assert dead.verdict != "proved"
    cross_check(rs, extra=1)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 5), st.integers(0, 10**6), st.sampled_from(MUTATIONS))
def test_mutated_verdicts_for_all_n_agree_with_the_explorer(n: int, seed: int, how: str) -> None:
    rs = mutate(rsgp(random_tree_edges(n, seed)), how, random.Random(seed))
    assume(rs is not None)
    assert rs is not None
    cross_check(rs)


def test_the_hexapod_proof() -> None:
    from ggc.pipeline import compile_source

    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    proof = prove_all_n(ComponentTypes(rs))
    assert proof.places == 35
    assert {c.name: c.verdict for c in proof.claims} == {
        "safety": "proved", "stability": "proved", "single-irreversible": "proved",
        "target-reachable": "proved", "deadlock-freedom": "proved",
        "completion": "unproved", "reversibility": "unproved"}
    fwd = prove_all_n(ComponentTypes(rs.without_reversals()))
    assert fwd.claim("deadlock-freedom").verdict == "unproved" and fwd.witness is not None
    assert fwd.witness[0] == 23


def test_snake100_is_beyond_the_explorer_but_not_beyond_all_n() -> None:
    from ggc.pipeline import compile_source
    from ggc.verify.run import run

    rs = compile_source(str(GRAMMARS / "snakes.gg"), target="snake100").ruleset
    rep = run(rs, max_states=20_000, all_n=True)
    assert rep.exit_code == 3  # undecided, and nothing failed within the explored part
    assert rep.all_n is not None
    verdicts = {c.name: c.verdict for c in rep.all_n.claims}
    assert verdicts["safety"] == verdicts["single-irreversible"] == verdicts["deadlock-freedom"] == "proved"
