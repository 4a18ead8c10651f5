"""ggc verify on the example grammars and on random trees: RSGP PASSes, forward-only FAILs."""

from __future__ import annotations

import glob
import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from verify_helpers import has_branch, random_tree_edges, rsgp

from ggc.model.explore import explore
from ggc.model.types import ComponentTypes
from ggc.pipeline import compile_source
from ggc.verify.properties import PROPERTIES, verify_run

GRAMMARS = sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "..", "grammars", "*.gg")))
#: Targets whose state space at |V| .. |V|+3 is small enough for the default tier.
SMALL = ["hexapod", "snake5", "star", "deeptree", "comb", "snake10", "snake20"]


def _targets() -> list[tuple[str, str]]:
    out = []
    for path in GRAMMARS:
        name = os.path.splitext(os.path.basename(path))[0]
        if name == "snakes":
            out += [(path, "snake10"), (path, "snake20")]
        else:
            out.append((path, name))
    return out


def _load(path: str, target: str) -> object:
    return compile_source(path, target=target if path.endswith("snakes.gg") else None).ruleset


def verdicts(rs: object, n: int) -> dict[str, str]:
    res = verify_run(ComponentTypes(rs), n)  # type: ignore[arg-type]
    return {f.name: f.verdict for f in res.findings}


def test_the_hexapod_has_the_thesis_state_count() -> None:
    rs = compile_source(os.path.join(os.path.dirname(GRAMMARS[0]), "hexapod.gg")).ruleset
    res = verify_run(ComponentTypes(rs), 23)
    assert res.states == 2445
    assert [f.verdict for f in res.findings] == ["pass"] * len(PROPERTIES)


@pytest.mark.parametrize("path,target", _targets(), ids=lambda x: os.path.basename(str(x)))
def test_every_grammar_passes_from_v_to_v_plus_3(path: str, target: str) -> None:
    rs = _load(path, target)
    size = rs.target.size  # type: ignore[attr-defined]
    top = size + 3 if target in SMALL else size
    for n in range(size, top + 1):
        assert verdicts(rs, n) == {p: "pass" for p in PROPERTIES}, (target, n)


@pytest.mark.parametrize("path,target", _targets(), ids=lambda x: os.path.basename(str(x)))
def test_every_forward_only_grammar_fails_completion_at_v(path: str, target: str) -> None:
    rs = _load(path, target).without_reversals()  # type: ignore[attr-defined]
    model = ComponentTypes(rs)
    res = verify_run(model, rs.target.size)
    completion = next(f for f in res.findings if f.name == "completion")
    assert completion.verdict == "fail"
    # The trap the trace leads to: partial structures hold every module and nothing applies.
    assert completion.trace is not None
    state = completion.trace.state
    assert state[0] <= 1 and not any(model.complete[t] for t in state[1:])
    assert len(completion.trace.steps) >= 2


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 12), st.integers(0, 10**6))
def test_random_trees_pass_and_their_forward_only_variant_fails_if_branched(n: int, seed: int) -> None:
    edges = random_tree_edges(n, seed)
    rs = rsgp(edges)
    assert verdicts(rs, n) == {p: "pass" for p in PROPERTIES}
    fwd = verdicts(rs.without_reversals(), n)
    if has_branch(edges):
        assert fwd["completion"] == "fail"
    assert fwd["reversibility"] == ("pass" if n == 2 else "fail")
    assert fwd["single-irreversible"] == ("pass" if n == 2 else "fail")


def test_fast_and_slow_successor_paths_agree() -> None:
    from ggc.model.explore import successors

    rs = rsgp(random_tree_edges(8, 3))
    model = ComponentTypes(rs)
    ex = explore(model, 9)
    for i, s in enumerate(ex.states):
        fast = {ex.states[j] for j in ex.succ[ex.offsets[i]:ex.offsets[i + 1]]}
        slow = {new for new, _r, _w in successors(model, s) if new != s}
        assert fast == slow


def test_states_are_multisets_of_types_covering_all_modules() -> None:
    rs = rsgp(random_tree_edges(9, 11))
    model = ComponentTypes(rs)
    ex = explore(model, 10)
    assert len(set(ex.states)) == len(ex.states)
    for s in ex.states:
        assert s[0] + sum(model.size[t] for t in s[1:]) == 10
        assert list(s[1:]) == sorted(s[1:]) and 0 not in s[1:]


def test_the_state_limit_truncates_and_decides_nothing_it_cannot() -> None:
    rs = rsgp(random_tree_edges(10, 5))
    res = verify_run(ComponentTypes(rs), 10, max_states=50)
    assert res.truncated and res.states == 50
    by = {f.name: f.verdict for f in res.findings}
    assert by["completion"] == "unknown" and by["reversibility"] == "unknown"


def test_a_construct_joining_two_structures_is_explored() -> None:
    # Two dimers docking into a 4-chain: a construct between two non-free components.
    from ggc.rules.ir import Rule, RuleKind, RuleSet, Target

    t = Target("chain4", ("a", "b", "c", "d"), (("a", "b"), ("b", "c"), ("c", "d")))
    rules = (Rule(1, RuleKind.CONSTRUCT, ("A", "A"), ("x", "y"), 1),
             Rule(2, RuleKind.CONSTRUCT, ("y", "y"), ("z", "z"), 1, irreversible=True),
             Rule(3, RuleKind.DESTROY, ("x", "y"), ("A", "A"), 1, reverse_of=1))
    rs = RuleSet(t, rules)
    res = verify_run(ComponentTypes(rs), 4)
    by = {f.name: f.verdict for f in res.findings}
    assert by["safety"] == "pass" and by["completion"] == "pass" and by["stability"] == "pass"
    # With 5 modules a dimer and a free module can be left over: still completes.
    assert verdicts(rs, 5)["completion"] == "pass"
    # With 6 modules, a chain and a dimer: the dimer can dissolve, fine; with a bad rule that
    # joins y to z the chain grows past the target and safety fails.
    bad = RuleSet(t, rules + (Rule(4, RuleKind.CONSTRUCT, ("z", "y"), ("z", "z"), 1),))
    assert verdicts(bad, 6)["safety"] == "fail"
