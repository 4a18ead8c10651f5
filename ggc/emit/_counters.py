"""The counter abstraction of a reachable chain (:mod:`ggc.model.chain`), the model the PRISM and
JANI writers (:mod:`ggc.emit.prism`, :mod:`ggc.emit.jani`) write.

The model is a CTMC with one counter per component type present in the chain's states (``f``
for free modules, ``c<t>`` for type t) and one command per weighted type transition
(:mod:`ggc.model.weighted`), whose rate is the transition's weight times the number of ways the
counts offer it (``c_t`` for a rule on an edge of a type-t component, ``c_t·c_u`` or
``c_t·(c_t − 1)`` for a construct between two components). Storm explores the same
symmetry-reduced states as ``ggc analyze``.

``ctmc`` semantics is the ``ssa`` engine's mass action. ``thesis`` is the thesis scheduler with
attempts made at rate N per frame (each transition's rate is N times its probability per
attempt): its jump chain and expected time in frames are exactly the scheduler's; its variance
and curve are those of Poisson-timed attempts, so only the expected time is to be compared.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass

from ggc.model.chain import Chain
from ggc.model.types import FREE

__all__ = ["Command", "CounterModel", "counter_model", "describe", "variable"]


def variable(t: int) -> str:
    """The counter of component type ``t`` (``f``: the free modules)."""
    return "f" if t == FREE else f"c{t}"


@dataclass(frozen=True, slots=True)
class Command:
    """One command of the counter abstraction: enabled when every ``guard`` counter is at least
    its bound, at rate ``k`` times the product of ``rate`` counters (``same``: ``c·(c − 1)``),
    changing the counters by ``delta``."""

    guard: tuple[tuple[int, int], ...]
    rate: tuple[int, ...]
    same: bool
    k: float
    delta: tuple[tuple[int, int], ...]


@dataclass(frozen=True, slots=True)
class CounterModel:
    """The counters (the component types present, those holding a complete target, and each
    type's size in modules) and the commands of one chain's counter abstraction."""

    modules: int
    types: tuple[int, ...]
    complete: tuple[int, ...]
    size: Mapping[int, int]
    commands: tuple[Command, ...]


def counter_model(chain: Chain, frr: float | None) -> CounterModel:
    """The commands of ``chain``'s counter abstraction under FRR ``frr`` (None: the rule set's
    own weights), over the component types present in its states."""
    types = chain.types
    weighted = chain.weighted
    w = chain.weights(frr)
    n = chain.modules
    thesis = chain.semantics == "thesis"
    total = chain.candidates @ w
    scale = float(n) if thesis else 1.0

    def weight(ri: int, lab: int, c: float) -> float:
        return scale * c * float(w[ri]) / (float(total[lab]) if thesis else 1.0)

    present: set[int] = set()
    for s in chain.states:
        present.update(s[1:])
    present_types = sorted(present)
    commands: list[Command] = []

    def command(consumed: list[int], produced: dict[int, int], guard: tuple[tuple[int, int], ...],
                rate: tuple[int, ...], same: bool, k: float) -> None:
        delta: dict[int, int] = defaultdict(int)
        for t in consumed:
            delta[t] -= 1
        for t, d in produced.items():
            delta[t] += d
        changes = tuple((t, d) for t, d in sorted(delta.items()) if d)
        if changes:  # a no-op application is a self-loop, with no effect on CTMC times
            commands.append(Command(guard, rate, same, k, changes))

    for t in sorted(weighted.unary):
        if t not in present:
            continue
        groups: dict[tuple[int, tuple[int, ...]], float] = defaultdict(float)
        for ri, lab, c, df, prod in weighted.unary[t]:
            groups[(df, prod)] += weight(ri, lab, c)
        for (df, prod), k in sorted(groups.items()):
            produced: dict[int, int] = defaultdict(int)
            if df:
                produced[FREE] += df
            for p in prod:
                produced[p] += 1
            command([t], produced, ((t, 1),), (t,), False, k)
    for (t, u) in sorted(weighted.binary):
        bgroups: dict[int, float] = defaultdict(float)
        for ri, lab, c, tid in weighted.binary[(t, u)]:
            bgroups[tid] += weight(ri, lab, c)
        for tid, k in sorted(bgroups.items()):
            if t == u:
                command([t, u], {tid: 1}, ((t, 2),), (t,), True, k)
            else:
                command([t, u], {tid: 1}, ((t, 1), (u, 1)), (t, u), False, k)
    return CounterModel(n, tuple(present_types), tuple(t for t in present_types if types.complete[t]),
                        {t: types.size[t] for t in present_types}, tuple(commands))


def describe(chain: Chain, frr: float | None) -> str:
    """One line naming the model: its target, module count, semantics and FRR."""
    return (f"ggc counter abstraction of target {chain.ruleset.target.name}: {chain.modules} modules, "
            f"semantics {chain.semantics}" + ("" if frr is None else f", FRR {frr:g}"))
