"""Shared test helpers: rule sets, hand-written rule sets (and a strategy drawing them), and the
kernel state's invariant checkers."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from hypothesis import strategies as hst

from ggc.pipeline import compile_source
from ggc.rules.ir import Rule, RuleKind, RuleSet, Target
from ggc.sim.kernel.state import GROUP, KernelState

GRAMMARS = Path(__file__).resolve().parents[2] / "grammars"


@functools.cache
def grammar(name: str, frr: float | None = None) -> RuleSet:
    return compile_source(str(GRAMMARS / f"{name}.gg"), frr=frr).ruleset


def hand_ruleset(target_edges: list[tuple[str, str]], rules: list[tuple[str, tuple[str, str], tuple[str, str], float, int | None]]) -> RuleSet:
    """A hand-written rule set: rules as (kind, lhs, rhs, weight, reverse_of)."""
    nodes: list[str] = []
    for u, v in target_edges:
        for x in (u, v):
            if x not in nodes:
                nodes.append(x)
    out = []
    for i, (kind, lhs, rhs, w, rev) in enumerate(rules, start=1):
        out.append(Rule(i, RuleKind(kind), lhs, rhs, w, rev, i == len(rules)))
    return RuleSet(Target("hand", tuple(nodes), tuple(target_edges)), tuple(out))


def check_invariants(st: KernelState) -> None:
    """Everything the kernels keep incrementally agrees with a recomputation from scratch."""
    n, cap = st.n, st.cap
    adj = {m: [int(st.adj[m * cap + j]) for j in range(int(st.deg[m]))] for m in range(n)}
    for m in range(n):
        for w in adj[m]:
            assert m in adj[w], "adjacency is symmetric"
            assert st.comp[w] == st.comp[m], "neighbours share a component id"
    # Components by search.
    seen: dict[int, int] = {}
    sizes: dict[int, int] = {}
    for s in range(n):
        if s in seen:
            continue
        order = [s]
        seen[s] = s
        for v in order:
            for w in adj[v]:
                if w not in seen:
                    seen[w] = s
                    order.append(w)
        ids = {int(st.comp[v]) for v in order}
        assert len(ids) == 1, "a component has one id"
        cid = ids.pop()
        assert cid not in sizes, "distinct components have distinct ids"
        sizes[cid] = len(order)
        assert st.csize[cid] == len(order)
        edges = sum(len(adj[v]) for v in order) // 2
        assert edges == len(order) - 1, "components are trees"
        if len(order) == 1:
            assert not st.cseed[cid] and not st.cdecomp[cid]
    free = {int(x) for x in st.free_ids[: st.nfree]}
    assert free.isdisjoint(sizes) and len(free) + len(sizes) == n
    hist = np.bincount(list(sizes.values()), minlength=n + 1)
    assert list(hist) == list(st.nsize), "size histogram"
    assert st.maxsize == max(sizes.values())
    assert st.nseeds == sum(1 for c in sizes if st.cseed[c])
    # SSA bookkeeping (kept by both kernels' ssa path only).
    if st.edge_count.any() or st.lab_n[st.model.free] != n:
        L = st.n_labels
        counts = np.zeros(L, dtype=np.int64)
        for m in range(n):
            counts[st.label[m]] += 1
            assert st.lab_members[st.label[m] * n + st.lab_pos[m]] == m
        assert list(counts) == list(st.lab_n)
        ec = np.zeros(L * L, dtype=np.int64)
        for m in range(n):
            for w in adj[m]:
                if m < w:
                    a, b = int(st.label[m]), int(st.label[w])
                    ec[a * L + b] += 1
                    if a != b:
                        ec[b * L + a] += 1
        assert list(ec) == list(st.edge_count)


def check_propensities(st: KernelState) -> None:
    """The SSA kernel's incremental propensities equal a recomputation."""
    if not st.prop_ready:
        return
    L = st.n_labels
    for r in range(st.n_rules):
        a, b = int(st.r_lhs0[r]), int(st.r_lhs1[r])
        if st.r_kind[r] == 0:
            na = float(st.lab_n[a])
            c = na * (na - 1.0) * 0.5 if a == b else na * float(st.lab_n[b])
        else:
            c = float(st.edge_count[a * L + b])
        assert st.prop[r] == st.r_weight[r] * c
    for g in range(st.n_groups):
        assert st.gsum[g] == sum(float(x) for x in st.prop[g * GROUP: min(g * GROUP + GROUP, st.n_rules)])


_LABELS = ("A", "B", "C", "D")


@hst.composite
def random_rulesets(draw: hst.DrawFn) -> tuple[RuleSet, int]:
    """Hand-written rule sets with no RSGP structure (any kinds, labels, weights, reversals), and
    a module count."""
    k = draw(hst.integers(1, 7))
    rules = []
    for i in range(k):
        kind = draw(hst.sampled_from(["construct", "destroy", "communicate"]))
        lhs = (draw(hst.sampled_from(_LABELS)), draw(hst.sampled_from(_LABELS)))
        rhs = (draw(hst.sampled_from(_LABELS)), draw(hst.sampled_from(_LABELS)))
        w = draw(hst.sampled_from([0.5, 1, 2, 3.25, 6]))
        rev = draw(hst.one_of(hst.none(), hst.integers(1, k))) if i > 0 else None
        rules.append((kind, lhs, rhs, w, rev))
    size = draw(hst.integers(2, 5))
    edges = [(f"v{draw(hst.integers(0, j - 1))}", f"v{j}") for j in range(1, size)]
    n = draw(hst.integers(2, 9))
    return hand_ruleset(edges, rules), n
