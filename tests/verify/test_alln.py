"""--all-n: every z3 / counter-abstraction verdict cross-checked with the explicit explorer."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_mutations import MUTATIONS, mutate
from verify_helpers import random_tree_edges, rsgp

from ggc.model.explore import explore
from ggc.model.types import ComponentTypes
from ggc.rules.ir import RuleSet
from ggc.verify.alln import prove_all_n
from ggc.verify.properties import Finding, verify_run

GRAMMARS = Path(__file__).resolve().parents[2] / "grammars"


def _deadlocks(model: ComponentTypes, n: int) -> int:
    ex = explore(model, n, max_states=200_000)
    assert not ex.truncated
    return sum(1 for i in range(len(ex.states))
               if ex.offsets[i] == ex.offsets[i + 1] and not ex.goal[i])


def cross_check(rs: RuleSet, extra: int = 2, max_states: int = 100_000) -> str:
    """Every claim for every N against the explicit explorer at each N it reaches from 2 to
    the bound + ``extra``: a proof the explorer refutes is a critical bug. Returns how the
    proof of completion and reversibility ended: ``proved``, ``fail``, or ``inconclusive``
    (not proved, no counterexample) with ``-explorer-passes`` when the explorer finds both
    properties hold at every N explored."""
    model = ComponentTypes(rs)
    proof = prove_all_n(model, search_states=max_states)
    v = rs.target.size
    top = max(v, proof.bound or v) + extra
    runs: dict[int, dict[str, Finding]] = {}
    for n in range(2, top + 1):
        run = verify_run(model, n, max_states=max_states)
        if run.truncated:
            break
        runs[n] = {f.name: f for f in run.findings}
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
    bound = proof.bound
    for name in ("completion", "reversibility"):
        claim = proof.claim(name)
        for n, by in runs.items():
            if claim.verdict == "proved" and (name == "reversibility" or (bound is not None and n >= bound)):
                assert by[name].verdict == "pass", ("critical: proved but refuted", name, n)
        if claim.verdict == "fail":
            assert claim.from_n is not None
            got = runs[claim.from_n][name] if claim.from_n in runs else \
                {f.name: f for f in verify_run(model, claim.from_n, max_states).findings}[name]
            assert got.verdict == "fail", (name, claim.from_n)
    if proof.claim("deadlock-freedom").verdict == "proved":
        assert bound is not None
        for n in runs:
            if n >= bound:
                assert _deadlocks(model, n) == 0, n
    verdicts = {proof.claim(x).verdict for x in ("completion", "reversibility")}
    if verdicts == {"proved"}:
        return "proved"
    if "fail" in verdicts:
        return "fail"
    passes = bound is not None and all(
        by["reversibility"].verdict == "pass" and (n < bound or by["completion"].verdict == "pass")
        for n, by in runs.items())
    return "inconclusive-explorer-passes" if passes else "inconclusive"


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 8), st.integers(0, 10**6))
def test_rsgp_is_proved_for_every_n_and_the_explorer_agrees(n: int, seed: int) -> None:
    rs = rsgp(random_tree_edges(n, seed))
    proof = prove_all_n(ComponentTypes(rs))
    for c in proof.claims:
        assert c.verdict == "proved", (c.name, c.text)
    assert proof.proved and proof.bound == n
    assert cross_check(rs) == "proved"


@settings(max_examples=15, deadline=None)
@given(st.integers(3, 7), st.integers(0, 10**6))
def test_forward_only_is_refuted_with_a_counterexample(n: int, seed: int) -> None:
    rs = rsgp(random_tree_edges(n, seed)).without_reversals()
    model = ComponentTypes(rs)
    proof = prove_all_n(model)
    assert proof.claim("single-irreversible").verdict == "fail"
    # The first construct's dimer cannot come apart: it blocks, and two modules refute
    # reversibility.
    rev = proof.claim("reversibility")
    assert rev.verdict == "fail" and rev.from_n == 2
    assert any(d.startswith("blocking type (2 modules") for d in rev.details)
    dead = proof.claim("deadlock-freedom")
    if _deadlocks(model, n) > 0:
        assert dead.verdict != "proved"
    assert cross_check(rs, extra=1) == "fail"


def mutants(n: int, seed: int, depth: int) -> RuleSet | None:
    """An RSGP rule set with ``depth`` random mutations (test_mutations' kinds)."""
    rng = random.Random(seed)
    rs: RuleSet | None = rsgp(random_tree_edges(n, seed))
    for _ in range(depth):
        assert rs is not None
        rs = mutate(rs, rng.choice(MUTATIONS), rng)
        if rs is None:
            return None
    return rs


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 5), st.integers(0, 10**6), st.integers(1, 3))
def test_mutated_verdicts_for_every_n_agree_with_the_explorer(n: int, seed: int, depth: int) -> None:
    rs = mutants(n, seed, depth)
    assume(rs is not None)
    assert rs is not None
    cross_check(rs)


@pytest.mark.slow
@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 6), st.integers(0, 10**6), st.integers(0, 3))
def test_thousands_of_trees_and_mutants_agree_with_the_explorer(n: int, seed: int, depth: int) -> None:
    rs = mutants(n, seed, depth)
    assume(rs is not None)
    assert rs is not None
    cross_check(rs, extra=1)


def test_the_hexapod_proof() -> None:
    from ggc.pipeline import compile_source

    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    proof = prove_all_n(ComponentTypes(rs))
    assert proof.places == 35 and proof.bound == 23 and proof.proved
    assert {c.name: c.verdict for c in proof.claims} == dict.fromkeys(
        ("safety", "stability", "single-irreversible", "target-reachable", "completion", "deadlock-freedom",
         "reversibility", "lint"), "proved")
    fwd = prove_all_n(ComponentTypes(rs.without_reversals()), search_states=2_000)
    assert fwd.claim("completion").verdict in ("fail", "unproved")
    assert fwd.claim("deadlock-freedom").verdict == "unproved" and fwd.witness is not None
    assert fwd.witness[0] == 23


def test_snake100_passes_for_every_n() -> None:
    from ggc.pipeline import compile_source
    from ggc.verify.run import run

    rs = compile_source(str(GRAMMARS / "snakes.gg"), target="snake100").ruleset
    rep = run(rs)
    assert rep.exit_code == 0 and rep.runs == []
    assert rep.all_n is not None and rep.all_n.proved and rep.all_n.bound == 100


def test_a_blocking_type_is_named_and_the_smallest_counterexample_found() -> None:
    # A trimer whose first dimer cannot come apart: reversibility fails at N = 2, completion
    # still holds (the dimer grows on), so only reversibility is refuted.
    from tests.analyze.helpers import trimer

    rs = trimer(2.0)
    rules = [r for r in rs.rules if r.reverse_of is None]
    proof = prove_all_n(ComponentTypes(RuleSet(rs.target, tuple(rules), rs.free_label, rs.frr, rs.modules,
                                                rs.start, rs.meta)))
    rev = proof.claim("reversibility")
    assert rev.verdict == "fail" and rev.from_n == 2
    assert rev.details[0].startswith("blocking type (2 modules, forms for every N >= 2")
    assert "counterexample: N = 2" in rev.details[1]


def test_a_bound_above_the_target_size() -> None:
    # A star of four: its hub H - W comes only from a three-module chain that sheds a module,
    # so the shortest derivation of the star starts from 3 + 1 + 1 = 5 free modules (the claim
    # is made from there; an upper bound on the least N, which the explorer decides below it).
    from tests.sim.helpers import hand_ruleset

    rs = hand_ruleset([("h", "a"), ("h", "b"), ("h", "c")], [
        ("construct", ("A", "A"), ("X", "Y"), 1.0, None),
        ("destroy", ("X", "Y"), ("A", "A"), 1.0, 1),
        ("construct", ("X", "A"), ("Z", "W"), 1.0, None),
        ("destroy", ("Z", "W"), ("X", "A"), 1.0, 3),
        ("destroy", ("Z", "Y"), ("H", "A"), 1.0, None),
        ("construct", ("H", "A"), ("Z", "Y"), 1.0, 5),
        ("destroy", ("H", "W"), ("A", "A"), 1.0, None),
        ("construct", ("H", "A"), ("G", "L"), 1.0, None),
        ("destroy", ("G", "L"), ("H", "A"), 1.0, 8),
        ("construct", ("G", "A"), ("K", "M"), 1.0, None),
    ])
    proof = prove_all_n(ComponentTypes(rs))
    assert proof.bound == 5
    assert proof.claim("completion").verdict == "proved" and "N >= 5" in proof.claim("completion").text
    assert proof.claim("safety").verdict == "proved"
    cross_check(rs)
