"""The proof's shared type store (ggc.model.shared) against the explicit one it replaces.

The closure built on :class:`SharedTypes` must be the closure built type by type on
:class:`ComponentTypes` (the reference loop below is the prover's former closure): the same
places in the same order, the same transitions, sizes, trees, completeness, safety, rule
applications and growth points — on RSGP trees, their mutants, hand-written grammars, with
labels that repeat within a component, and with a hash that collides on every type.
"""

from __future__ import annotations

import random
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_alln import mutants
from verify_helpers import random_tree_edges, rsgp

import ggc.model.shared as shared
from ggc.model.shared import SharedTypes
from ggc.model.tables import NO_PORT
from ggc.model.types import FREE, ComponentTypes, Transition
from ggc.rules.ir import RuleSet
from ggc.verify.alln import closure, prove_all_n, safety

GRAMMARS = Path(__file__).resolve().parents[2] / "grammars"

Arc = tuple[tuple[int, ...], Transition]


def reference_closure(types: ComponentTypes, max_types: int) -> tuple[list[int], list[Arc], bool]:
    """The closure type by type on explicit trees: every new type paired with every type before
    it (quadratic; the order the prover's closure must reproduce)."""
    places = [FREE]
    known = {FREE}
    arcs: list[Arc] = []
    closed = True
    i = 0
    while i < len(places):
        t = places[i]
        i += 1
        if types.size[t] > types.target_size:
            closed = False
            continue
        new: list[Arc] = [((t,), tr) for tr in types.unary_of(t)]
        for u in places[:i]:
            if types.size[u] > types.target_size:
                continue
            a, b = (u, t) if u <= t else (t, u)
            if types.interacts(a, b):
                new.extend(((a, b), tr) for tr in types.binary_of(a, b))
        for arc in new:
            arcs.append(arc)
            for p in arc[1][2]:
                if p not in known:
                    known.add(p)
                    places.append(p)
        if len(places) > max_types:
            return places, arcs, False
    return places, arcs, closed


def same_closure(rs: RuleSet, exact: bool = False, max_types: int = 3000) -> SharedTypes:
    """Assert that both stores give the same closure and the same facts on every type."""
    ref = ComponentTypes(rs, exact=exact)
    places, arcs, closed = reference_closure(ref, max_types)
    store = SharedTypes(ComponentTypes(rs, exact=exact))
    cl = closure(store, max_types)
    assert cl.places == places
    assert cl.arcs == arcs
    assert cl.closed == closed
    unsafe = safety(store, cl)
    for t in places:
        ports = ref.ports[t] if ref.ported else tuple((NO_PORT,) * len(a) for a in ref.adj[t])
        assert store.tree(t) == (ref.labels[t], ref.adj[t], ports), t
        assert store.size[t] == ref.size[t]
        assert store.complete[t] == ref.complete[t], t
        assert unsafe.get(t) == ref.unsafe_reason[t], t
        if ref.size[t] <= ref.target_size:
            assert store.growth_sites(t) == ref.growth_sites(t), t
    for c in {c for c, _tr in arcs}:
        assert store.applications(c) == ref.applications(c), c
    return store


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 7), st.integers(0, 10**6), st.integers(0, 3))
def test_the_shared_closure_is_the_explicit_one(n: int, seed: int, depth: int) -> None:
    rs = mutants(n, seed, depth)
    assume(rs is not None)
    assert rs is not None
    same_closure(rs)


@pytest.mark.slow
@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(2, 9), st.integers(0, 10**6), st.integers(0, 3), st.booleans())
def test_hundreds_of_shared_closures_are_the_explicit_ones(n: int, seed: int, depth: int, exact: bool) -> None:
    rs = mutants(n, seed, depth)
    assume(rs is not None)
    assert rs is not None
    same_closure(rs, exact=exact)


TARGETS = [(p, m.group(1)) for p in sorted(GRAMMARS.glob("**/*.gg"))
           for m in re.finditer(r"^\s*target\s+(\w+)", p.read_text(encoding="utf-8"), re.M)]


@pytest.mark.parametrize(("path", "target"), TARGETS, ids=[f"{p.name}:{t}" for p, t in TARGETS])
def test_every_grammar_gives_the_same_closure(path: Path, target: str) -> None:
    from ggc.pipeline import compile_source

    assert len(TARGETS) >= 10
    for exact in (False, True):
        rs = compile_source(str(path), target=target).ruleset
        same_closure(rs, exact=exact)
        same_closure(rs.without_reversals(), exact=exact)


def test_labels_that_repeat_within_a_component() -> None:
    # One label for every module of a chain (a Klavins-style grammar): the hash cannot tell
    # modules apart, so every type is confirmed by its full canonical form.
    from tests.sim.helpers import hand_ruleset

    rs = hand_ruleset([("a", "b"), ("b", "c"), ("c", "d")], [
        ("construct", ("A", "A"), ("B", "B"), 1.0, None),
        ("destroy", ("B", "B"), ("A", "A"), 1.0, 1),
        ("construct", ("B", "A"), ("B", "B"), 1.0, None),
        ("destroy", ("B", "B"), ("B", "A"), 1.0, 3),
        ("communicate", ("B", "B"), ("C", "C"), 1.0, None),
        ("communicate", ("C", "C"), ("B", "B"), 1.0, 5),
        ("construct", ("C", "A"), ("C", "C"), 1.0, None),
    ])
    same_closure(rs)
    same_closure(rs.without_reversals())


def test_a_hash_that_always_collides_never_merges_two_types(monkeypatch: pytest.MonkeyPatch) -> None:
    # With every type's hash equal, only the exact confirmation keeps types apart: the
    # closure must still be the explicit one.
    monkeypatch.setattr(shared, "_node_hash", lambda label: 1)
    monkeypatch.setattr(shared, "_edge_hash", lambda la, pa, lb, pb: 2)
    rng = random.Random(7)
    for _ in range(6):
        n = rng.randint(3, 7)
        seed = rng.randint(0, 10**6)
        store = same_closure(rsgp(random_tree_edges(n, seed)))
        assert store.confirmations > 0
        rs = mutants(n, seed, 2)
        if rs is not None:
            same_closure(rs)


def test_rsgp_needs_no_exact_confirmation_and_materialises_little() -> None:
    # The linear path: every RSGP type is a one-rule delta of another, found new by its hash
    # or as the exact inverse of the step that made it (the one confirmation is the first
    # dimer, which the first construct makes in both orientations); only the complete type
    # is materialised (to compare its shape with the target's).
    for n, seed in ((300, 1), (300, 2), (200, 0)):
        rs = rsgp(random_tree_edges(n, seed))
        store = SharedTypes(ComponentTypes(rs))
        cl = closure(store)
        assert cl.closed and store.confirmations <= 1
        assert store.materialised <= 2 * n
        assert not safety(store, cl)


def test_a_thousand_module_proof_matches_the_report_of_the_explicit_store() -> None:
    rs = rsgp(random_tree_edges(1000, 3))
    proof = prove_all_n(ComponentTypes(rs))
    assert proof.proved and proof.bound == 1000
    assert proof.places > 1000


def test_the_smallest_reversibility_counterexample_is_found() -> None:
    # The four-star of test_alln's bound test without the reversal of r8: G(L, W) cannot
    # come apart. Its cheapest derivation costs 4 (the hub comes from a three-module chain
    # that sheds a module), but three modules form it, so N = 3 is the smallest
    # counterexample — a search from the blocking type's cost reported N = 4.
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
        ("construct", ("G", "A"), ("K", "M"), 1.0, None),
    ])
    model = ComponentTypes(rs)
    rev = prove_all_n(model).claim("reversibility")
    assert rev.verdict == "fail" and rev.from_n == 3
    assert rev.details[0].startswith("blocking type (3 modules, forms for every N >= 4")
    assert "counterexample: N = 3" in rev.details[1]
    from ggc.verify.properties import verify_run

    by_n = {n: {f.name: f.verdict for f in verify_run(model, n).findings} for n in (2, 3)}
    assert by_n[2]["reversibility"] == "pass" and by_n[3]["reversibility"] == "fail"
