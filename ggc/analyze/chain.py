"""The reachable Markov chain of a rule set, with exact transition weights.

States are the verifier's symmetry-reduced states ``(free, type ids ascending)`` over the
component types interned by :class:`ggc.verify.model.Model`; a state holding a complete target
is a goal and is not expanded (the first completion absorbs). Unlike the verifier's explorer,
which keeps one edge per distinct successor, this module counts *every* way a transition can
happen — each ordered module pair, each (rule, side) candidate — because exact probabilities
need the multiplicities.

A chain keeps its transitions as *contributions* ``(source, target, rule, label, coefficient)``
whose weight is ``coefficient · w[rule] / W[label]`` (``thesis``) or ``coefficient · w[rule]``
(``ctmc``), where ``w`` are the rule weights and ``W[l]`` the total weight of the (rule, side)
candidates of label ``l``. The state graph does not depend on positive weights, so one chain
serves every FRR: :meth:`Chain.matrix` re-weighs it in a few vectorised operations.

Semantics (SEMANTICS.md §4, docs/simulate.md):

``thesis``: one attempt picks a module m (1/N), a (rule, side) candidate of its label
(``w/W``, each side counts), then a partner: for a construct another module uniformly
(1/(N − 1)), which must carry the other side's label and lie in another component; for a
destroy or communicate a neighbour of m uniformly (1/deg m), which must carry the other label.
Weights are probabilities per attempt; a frame is N attempts.

``ctmc``: mass action as in the ``ssa`` engine: every ordered module pair whose labels match
``(lhs[0], lhs[1])`` fires at rate ``w`` (``w/2`` when ``lhs[0] == lhs[1]``: each unordered pair
once, orientation uniform); constructs need different components, edge rules an edge.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp  # type: ignore[import-untyped]

from ggc.rules.ir import RuleKind, RuleSet
from ggc.verify.model import FREE, Model

__all__ = ["Chain", "Semantics", "SEMANTICS", "build_chain", "ChainTooLarge", "KIND_NAMES"]

Semantics = str
SEMANTICS: tuple[str, ...] = ("thesis", "ctmc")
KIND_NAMES: tuple[str, ...] = ("construct", "destroy", "communicate")
_KIND_INDEX = {RuleKind.CONSTRUCT: 0, RuleKind.DESTROY: 1, RuleKind.COMMUNICATE: 2}

State = tuple[int, ...]
F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
# (rule index, label of m, coefficient, free modules produced, non-free types produced)
_Unary = tuple[int, int, float, int, tuple[int, ...]]
# (rule index, label of m, coefficient, product type)
_Binary = tuple[int, int, float, int]


class ChainTooLarge(Exception):
    """The reachable chain has more states than the limit allows."""

    def __init__(self, limit: int) -> None:
        super().__init__(f"the reachable chain has more than {limit:,} states")
        self.limit = limit


@dataclass(frozen=True, slots=True)
class Chain:
    """The reachable chain of one rule set and number of modules, weight-independent."""

    ruleset: RuleSet
    semantics: Semantics
    modules: int
    states: tuple[State, ...]
    goal: npt.NDArray[np.bool_]
    src: I64
    dst: I64
    rule: I64
    label: I64
    coef: F64
    #: Per label, the (rule, side) candidates as a label × rule count matrix (thesis: W = C·w).
    candidates: F64
    #: Per rule: index into KIND_NAMES, and whether it is forward (not a reversal).
    rule_kind: I64
    rule_forward: npt.NDArray[np.bool_]
    #: Component types that occur in reachable states (ids of ``model``), complete ones flagged.
    model: Model
    seconds: float
    #: The per-type transition tables the chain was built from (the counter abstraction).
    tables: _Tables

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def time_unit(self) -> str:
        return "frames" if self.semantics == "thesis" else "time units"

    def weights(self, frr: float | None = None) -> F64:
        """The rule weights: the rule set's own, or FRR re-weighing (forward ``frr``, reversals 1)."""
        if frr is None:
            return np.array([float(r.weight) for r in self.ruleset.rules])
        return np.where(self.rule_forward, float(frr), 1.0)

    def contribution_weights(self, w: F64) -> F64:
        """The weight of every contribution under rule weights ``w`` (probability per attempt for
        ``thesis``, rate for ``ctmc``)."""
        if self.semantics == "thesis":
            total = self.candidates @ w
            return self.coef * w[self.rule] / total[self.label]
        return self.coef * w[self.rule]

    def matrix(self, w: F64) -> sp.csr_matrix:
        """The off-diagonal transition matrix (probabilities per attempt, or rates), self-loops
        dropped, duplicates summed. Goal rows are empty (absorbing)."""
        n = self.n_states
        cw = self.contribution_weights(w)
        keep = self.src != self.dst
        m = sp.csr_matrix((cw[keep], (self.src[keep], self.dst[keep])), shape=(n, n))
        m.sum_duplicates()
        return m

    def kind_rates(self, w: F64) -> F64:
        """Per state and rule kind, the total weight of applications (self-loops included):
        an array of shape (states, 3)."""
        cw = self.contribution_weights(w)
        out = np.zeros((self.n_states, 3))
        np.add.at(out, (self.src, self.rule_kind[self.rule]), cw)
        return out


class _Tables:
    """Per component type, the weighted transitions with their multiplicities."""

    def __init__(self, model: Model, rs: RuleSet, semantics: Semantics, modules: int) -> None:
        self.model = model
        lid = {name: i for i, name in enumerate(model.label_names)}
        n_labels = len(model.label_names)
        self.thesis = semantics == "thesis"
        self.n = modules
        # label of m -> [(rule index, side, partner label, new label of m, new label of o)]
        edge: list[list[tuple[int, int, int, int, int, bool]]] = [[] for _ in range(n_labels)]
        cons: list[list[tuple[int, int, int, int, int]]] = [[] for _ in range(n_labels)]
        for ri, r in enumerate(rs.rules):
            lhs = (lid[r.lhs[0]], lid[r.lhs[1]])
            rhs = (lid[r.rhs[0]], lid[r.rhs[1]])
            # thesis: each side counts (m may play either side). Mass action: an ordered
            # pair (x, y) labelled (lhs[0], lhs[1]) with x on side 0; the mirror is the same
            # module pair, so side 1 is not listed again.
            for side in (0, 1) if self.thesis else (0,):
                entry = (ri, side, lhs[1 - side], rhs[side], rhs[1 - side])
                if r.kind is RuleKind.CONSTRUCT:
                    cons[lhs[side]].append(entry)
                else:
                    edge[lhs[side]].append(entry + (r.kind is RuleKind.COMMUNICATE,))
        self.edge = edge
        self.cons = cons
        self.sym = [lid[r.lhs[0]] == lid[r.lhs[1]] for r in rs.rules]
        self.unary: dict[int, list[_Unary]] = {}
        self.binary: dict[tuple[int, int], list[_Binary]] = {}
        self.cons_partners = [0] * n_labels
        for lab in range(n_labels):
            for e in cons[lab]:
                self.cons_partners[lab] |= 1 << e[2]

    def _coef_edge(self, ri: int, deg: int) -> float:
        if self.thesis:
            return 1.0 / (self.n * deg)
        return 0.5 if self.sym[ri] else 1.0

    def _coef_cons(self, ri: int) -> float:
        if self.thesis:
            return 1.0 / (self.n * (self.n - 1))
        return 0.5 if self.sym[ri] else 1.0

    def unary_of(self, t: int) -> list[_Unary]:
        got = self.unary.get(t)
        if got is not None:
            return got
        model = self.model
        labels, adj = model.labels[t], model.adj[t]
        acc: dict[tuple[int, int, int, tuple[int, ...]], float] = {}
        for m in range(len(labels)):
            deg = len(adj[m])
            for o in adj[m]:
                for ri, _side, want, nm, no, keep in self.edge[labels[m]]:
                    if labels[o] != want:
                        continue
                    free, prod = model.applied_on_edge(t, m, o, nm, no, keep)
                    key = (ri, labels[m], free, prod)
                    acc[key] = acc.get(key, 0.0) + self._coef_edge(ri, deg)
        out = [(ri, lab, c, free, prod) for (ri, lab, free, prod), c in acc.items()]
        self.unary[t] = out
        return out

    def binary_of(self, t: int, u: int) -> list[_Binary]:
        """Constructs with m in a component of type t and o in another component of type u."""
        key = (t, u)
        got = self.binary.get(key)
        if got is not None:
            return got
        model = self.model
        lt, lu = model.labels[t], model.labels[u]
        nt = len(lt)
        acc: dict[tuple[int, int, int], float] = {}
        has_u = model.has_mask[u]
        for a in range(nt):
            if not self.cons_partners[lt[a]] & has_u:
                continue
            for b in range(len(lu)):
                for ri, _side, want, na, nb in self.cons[lt[a]]:
                    if lu[b] != want:
                        continue
                    tid = model.joined(t, u, a, b, na, nb)
                    k = (ri, lt[a], tid)
                    acc[k] = acc.get(k, 0.0) + self._coef_cons(ri)
        out = [(ri, lab, c, tid) for (ri, lab, tid), c in acc.items()]
        self.binary[key] = out
        return out


def _runs(rest: tuple[int, ...]) -> Iterator[tuple[int, int, int]]:
    """(type, count, first position) of each distinct type in a sorted tuple."""
    p, k = 0, len(rest)
    while p < k:
        q = p + 1
        while q < k and rest[q] == rest[p]:
            q += 1
        yield rest[p], q - p, p
        p = q


def build_chain(rs: RuleSet, modules: int, semantics: Semantics = "thesis",
                max_states: int | None = None, model: Model | None = None) -> Chain:
    """The reachable chain of ``rs`` with ``modules`` modules under ``semantics``.

    Parameters
    ----------
    rs : the rule set (weights are not used: see :meth:`Chain.weights`).
    modules : N, at least 2.
    semantics : ``thesis`` (DTMC, one step per attempt) or ``ctmc`` (mass action).
    max_states : raise :class:`ChainTooLarge` past this many states.

    Raises
    ------
    ValueError : an unknown semantics or fewer than two modules.
    ChainTooLarge : more than ``max_states`` reachable states.
    """
    if semantics not in SEMANTICS:
        raise ValueError(f"unknown semantics {semantics!r}; choose one of {', '.join(SEMANTICS)}")
    if modules < 2:
        raise ValueError(f"need at least 2 modules, not {modules}")
    t0 = time.perf_counter()
    model = model if model is not None else Model(rs)
    tables = _Tables(model, rs, semantics, modules)
    complete = model.complete
    has = model.has_mask
    init: State = (modules,)
    states: list[State] = [init]
    index: dict[State, int] = {init: 0}
    src: list[int] = []
    dst: list[int] = []
    rule: list[int] = []
    label: list[int] = []
    coef: list[float] = []
    goal = bytearray()
    limit = max_states if max_states is not None else 1 << 62
    partners = tables.cons_partners
    i = 0
    while i < len(states):
        s = states[i]
        f, rest = s[0], s[1:]
        if any(complete[t] for t in rest):
            goal.append(1)
            i += 1
            continue
        goal.append(0)
        acc: dict[tuple[State, int, int], float] = {}
        present = ([(FREE, f, -1)] if f else []) + list(_runs(rest))
        for t, ct, p in present:
            if t != FREE:
                minus_t = rest[:p] + rest[p + 1:]
                for ri, lab, c, df, prod in tables.unary_of(t):
                    new = (f + df,) + tuple(sorted(minus_t + prod))
                    key = (new, ri, lab)
                    acc[key] = acc.get(key, 0.0) + c * ct
            # labels whose constructs this type's modules need
            need = 0
            for lab in set(model.labels[t]):
                need |= partners[lab]
            if not need:
                continue
            for u, cu, q in present:
                if not need & has[u]:
                    continue
                mult = ct * (ct - 1) if u == t else ct * cu
                if mult == 0:
                    continue
                trs = tables.binary_of(t, u)
                if not trs:
                    continue
                if t == FREE and u == FREE:
                    nf, left = f - 2, rest
                elif t == FREE or u == FREE:
                    pos = q if t == FREE else p
                    nf, left = f - 1, rest[:pos] + rest[pos + 1:]
                elif u == t:
                    nf, left = f, rest[:p] + rest[p + 2:]
                else:
                    a, b = sorted((p, q))
                    nf, left = f, rest[:a] + rest[a + 1:b] + rest[b + 1:]
                for ri, lab, c, tid in trs:
                    new = (nf,) + tuple(sorted(left + (tid,)))
                    key = (new, ri, lab)
                    acc[key] = acc.get(key, 0.0) + c * mult
        for (new, ri, lab), c in acc.items():
            j = index.get(new)
            if j is None:
                if len(states) >= limit:
                    raise ChainTooLarge(limit)
                j = len(states)
                index[new] = j
                states.append(new)
            src.append(i)
            dst.append(j)
            rule.append(ri)
            label.append(lab)
            coef.append(c)
        i += 1
    n_labels = len(model.label_names)
    lid = {name: k for k, name in enumerate(model.label_names)}
    cand = np.zeros((n_labels, len(rs.rules)))
    for ri, r in enumerate(rs.rules):
        cand[lid[r.lhs[0]], ri] += 1.0
        cand[lid[r.lhs[1]], ri] += 1.0
    return Chain(
        ruleset=rs, semantics=semantics, modules=modules, states=tuple(states),
        goal=np.frombuffer(bytes(goal), dtype=np.uint8).astype(bool),
        src=np.array(src, dtype=np.int64), dst=np.array(dst, dtype=np.int64),
        rule=np.array(rule, dtype=np.int64), label=np.array(label, dtype=np.int64),
        coef=np.array(coef, dtype=np.float64), candidates=cand,
        rule_kind=np.array([_KIND_INDEX[r.kind] for r in rs.rules], dtype=np.int64),
        rule_forward=np.array([r.reverse_of is None for r in rs.rules], dtype=bool),
        model=model, seconds=time.perf_counter() - t0, tables=tables)
