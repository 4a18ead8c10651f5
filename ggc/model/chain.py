"""The reachable Markov chain of a rule set, with exact transition weights, as numpy arrays.

States are the symmetry-reduced states of :mod:`ggc.model.explore` over the component types of
:class:`~ggc.model.types.ComponentTypes`; a state holding a complete target is a goal and is
not expanded (the first completion absorbs). The transitions are *contributions*
``(source, target, rule, label, coefficient)`` of :func:`~ggc.model.explore.explore_weighted`,
whose weight is ``coefficient · w[rule] / W[label]`` (``thesis``) or ``coefficient · w[rule]``
(``ctmc``), where ``w`` are the rule weights and ``W[l]`` the total weight of the (rule, side)
candidates of label ``l`` (:mod:`ggc.model.weighted` defines both semantics). The state graph
does not depend on positive weights, so one chain serves every FRR: :meth:`Chain.weights` and
:meth:`Chain.contribution_weights` re-weigh it in a few vectorised operations. The analyser
solves it (``ggc analyze``); the PRISM and JANI exporters write its counter abstraction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ggc.model.explore import StateLimit, explore_weighted
from ggc.model.types import ComponentTypes
from ggc.model.weighted import SEMANTICS, Semantics, WeightedTransitions
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["Chain", "Semantics", "SEMANTICS", "build_chain", "ChainTooLarge", "KIND_NAMES"]

KIND_NAMES: tuple[str, ...] = ("construct", "destroy", "communicate")
_KIND_INDEX = {RuleKind.CONSTRUCT: 0, RuleKind.DESTROY: 1, RuleKind.COMMUNICATE: 2}

State = tuple[int, ...]
F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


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
    #: The component types of the states (complete ones flagged).
    types: ComponentTypes
    seconds: float
    #: The per-type weighted transitions the chain was built from (the counter abstraction).
    weighted: WeightedTransitions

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

    def kind_rates(self, w: F64) -> F64:
        """Per state and rule kind, the total weight of applications (self-loops included):
        an array of shape (states, 3)."""
        cw = self.contribution_weights(w)
        out = np.zeros((self.n_states, 3))
        np.add.at(out, (self.src, self.rule_kind[self.rule]), cw)
        return out


def build_chain(rs: RuleSet, modules: int, semantics: Semantics = "thesis",
                max_states: int | None = None, types: ComponentTypes | None = None) -> Chain:
    """The reachable chain of ``rs`` with ``modules`` modules under ``semantics``.

    Parameters
    ----------
    rs : the rule set (weights are not used: see :meth:`Chain.weights`).
    modules : N, at least 2.
    semantics : ``thesis`` (DTMC, one step per attempt) or ``ctmc`` (mass action).
    max_states : raise :class:`ChainTooLarge` past this many states.
    types : the component types of ``rs`` to extend (default: a fresh store).

    Raises
    ------
    ValueError : an unknown semantics or fewer than two modules.
    ChainTooLarge : more than ``max_states`` reachable states.
    """
    if semantics not in SEMANTICS:
        raise ValueError(f"unknown semantics {semantics!r}; choose one of {', '.join(SEMANTICS)}")
    if modules < 2:
        raise ValueError(f"need at least 2 modules, not {modules}")
    if max_states is not None and least_states(rs, modules) > max_states:
        raise ChainTooLarge(max_states)  # known at once: no need to explore up to the limit
    t0 = time.perf_counter()
    types = types if types is not None else ComponentTypes(rs)
    weighted = WeightedTransitions(types, semantics, modules)
    try:
        found = explore_weighted(weighted, max_states)
    except StateLimit as exc:
        raise ChainTooLarge(exc.limit) from None
    tables = types.tables
    cand = np.zeros((tables.n_labels, tables.n_rules))
    for ri, (a, b) in enumerate(tables.lhs):
        cand[a, ri] += 1.0
        cand[b, ri] += 1.0
    offsets = np.frombuffer(found.offsets, dtype=np.int64)
    return Chain(
        ruleset=rs, semantics=semantics, modules=modules, states=tuple(found.states),
        goal=np.frombuffer(bytes(found.goal), dtype=np.uint8).astype(bool),
        src=np.repeat(np.arange(len(found.states), dtype=np.int64), np.diff(offsets)),
        dst=np.frombuffer(found.succ, dtype=np.int32).astype(np.int64),
        rule=np.array(found.rule, dtype=np.int64), label=np.array(found.label, dtype=np.int64),
        coef=np.array(found.coef, dtype=np.float64), candidates=cand,
        rule_kind=np.array([_KIND_INDEX[k] for k in tables.kinds], dtype=np.int64),
        rule_forward=np.array([not rev for rev in tables.reversal], dtype=bool),
        types=types, seconds=time.perf_counter() - t0, weighted=weighted)


def least_states(rs: RuleSet, modules: int) -> int:
    """A lower bound on the number of reachable configurations of ``rs`` with ``modules``
    modules, known without exploring: when a construction joins two free modules, firing it
    k times from the all-free state gives a different configuration for each k = 0 … N // 2."""
    free = rs.free_label
    if any(r.kind is RuleKind.CONSTRUCT and r.lhs == (free, free) for r in rs.rules):
        return modules // 2 + 1
    return 1
