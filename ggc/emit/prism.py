"""PRISM export of a rule set's counter abstraction, for cross-checking ``ggc analyze`` with
PRISM or Storm.

The model is a CTMC with one counter per reachable component type (``f`` for free modules,
``c<t>`` for type t) and one command per weighted type transition (:mod:`ggc.model.weighted`), whose rate
is the transition's weight times the number of ways the counts offer it (``c_t`` for a rule on
an edge of a type-t component, ``c_t·c_u`` or ``c_t·(c_t − 1)`` for a construct between two
components). Storm explores the same symmetry-reduced states as ``ggc analyze``.

``--semantics ctmc`` is the ``ssa`` engine's mass action. ``--semantics thesis`` is the thesis
scheduler with attempts made at rate N per frame (each transition's rate is N times its
probability per attempt): its jump chain and expected time in frames are exactly the
scheduler's; its variance and curve are those of Poisson-timed attempts, so only the expected
time is to be compared. States holding a complete target are absorbing (label
``"complete"``); the reward ``"time"`` is 1 per time unit: ``R{"time"}=? [ F "complete" ]``.

:func:`to_jani` writes the same model in JANI (JSON), with the expected time as its property.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import STATE_LIMIT
from ggc.model.chain import Chain, ChainTooLarge, build_chain
from ggc.model.types import FREE
from ggc.rules.ir import RuleSet

__all__ = ["to_prism", "to_jani", "export_prism", "export_jani"]


def _var(t: int) -> str:
    return "f" if t == FREE else f"c{t}"


def _num(x: float) -> str:
    return repr(float(x))


@dataclass(frozen=True, slots=True)
class _Command:
    """One command of the counter abstraction: enabled when every ``guard`` counter is at least
    its bound, at rate ``k`` times the product of ``rate`` counters (``same``: ``c·(c − 1)``),
    changing the counters by ``delta``."""

    guard: tuple[tuple[int, int], ...]
    rate: tuple[int, ...]
    same: bool
    k: float
    delta: tuple[tuple[int, int], ...]


@dataclass(frozen=True, slots=True)
class _Abstraction:
    modules: int
    types: list[int]
    complete: list[int]
    size: dict[int, int]
    commands: list[_Command]


def _abstraction(chain: Chain, frr: float | None) -> _Abstraction:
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
    commands: list[_Command] = []

    def command(consumed: list[int], produced: dict[int, int], guard: tuple[tuple[int, int], ...],
                rate: tuple[int, ...], same: bool, k: float) -> None:
        delta: dict[int, int] = defaultdict(int)
        for t in consumed:
            delta[t] -= 1
        for t, d in produced.items():
            delta[t] += d
        changes = tuple((t, d) for t, d in sorted(delta.items()) if d)
        if changes:  # a no-op application is a self-loop, with no effect on CTMC times
            commands.append(_Command(guard, rate, same, k, changes))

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
    return _Abstraction(n, present_types, [t for t in present_types if types.complete[t]],
                        {t: types.size[t] for t in present_types}, commands)


def _header(chain: Chain, frr: float | None) -> str:
    return (f"ggc counter abstraction of target {chain.ruleset.target.name}: {chain.modules} modules, "
            f"semantics {chain.semantics}" + ("" if frr is None else f", FRR {frr:g}"))


def to_prism(chain: Chain, frr: float | None = None, source: str = "", provenance: bool = True) -> str:
    """The PRISM text of ``chain``'s counter abstraction under FRR ``frr`` (None: the rule
    set's own weights)."""
    ab = _abstraction(chain, frr)
    n = ab.modules
    lines = ["// " + _header(chain, frr)]
    if provenance and source:
        lines.append(f"// source: {source}")
    lines += ["ctmc", ""]
    cond = " | ".join(f"{_var(t)}>=1" for t in ab.complete) or "false"
    lines.append(f"formula complete = {cond};")
    lines += ["", "module counts", f"  f : [0..{n}] init {n};"]
    for t in ab.types:
        lines.append(f"  {_var(t)} : [0..{n // ab.size[t]}] init 0;  // {ab.size[t]} modules")
    for c in ab.commands:
        ups = [f"({_var(t)}'={_var(t)}{'+' if d > 0 else '-'}{abs(d)})" for t, d in c.delta]
        guard = " & ".join(f"{_var(t)}>={m}" for t, m in c.guard)
        rate = f"{_var(c.rate[0])}*({_var(c.rate[0])}-1)" if c.same else "*".join(_var(t) for t in c.rate)
        lines.append(f"  [] !complete & {guard} -> {rate}*{_num(c.k)} : {' & '.join(ups)};")
    lines += ["endmodule", "", 'label "complete" = complete;', "",
              'rewards "time"', "  true : 1;", "endrewards", ""]
    return "\n".join(lines)


def _op(op: str, *args: Any) -> Any:
    """A JANI expression: ``¬`` is unary, the binary operators nest to the left."""
    if op == "¬":
        return {"op": op, "exp": args[0]}
    out = args[0]
    for a in args[1:]:
        out = {"op": op, "left": out, "right": a}
    return out


def _at_least(t: int, m: int) -> Any:
    return _op("≤", m, _var(t))  # JANI's core has ≤, not ≥ (a derived operator)


def to_jani(chain: Chain, frr: float | None = None, source: str = "") -> str:
    """The same counter abstraction as :func:`to_prism`, as a JANI model (JSON, jani-version 1):
    one automaton with one location, a bounded integer per counter, one edge per command, and
    the property ``time``, the expected time to reach a complete target."""
    ab = _abstraction(chain, frr)
    n = ab.modules
    complete = _op("∨", *[_at_least(t, 1) for t in ab.complete]) if ab.complete else False
    not_complete = _op("¬", complete)
    variables = [{"name": "f", "type": {"kind": "bounded", "base": "int", "lower-bound": 0, "upper-bound": n},
                  "initial-value": n}]
    variables += [{"name": _var(t), "type": {"kind": "bounded", "base": "int", "lower-bound": 0,
                                             "upper-bound": n // ab.size[t]},
                   "initial-value": 0, "comment": f"{ab.size[t]} modules"} for t in ab.types]
    edges = []
    for c in ab.commands:
        rate: Any = _op("*", _var(c.rate[0]), _op("-", _var(c.rate[0]), 1)) if c.same \
            else _op("*", *[_var(t) for t in c.rate])
        edges.append({
            "location": "l",
            "guard": {"exp": _op("∧", not_complete, *[_at_least(t, m) for t, m in c.guard])},
            "rate": {"exp": _op("*", rate, float(c.k))},
            "destinations": [{"location": "l", "assignments": [
                {"ref": _var(t), "value": _op("+" if d > 0 else "-", _var(t), abs(d))} for t, d in c.delta]}],
        })
    doc = {
        "jani-version": 1,
        "name": f"ggc_{chain.ruleset.target.name}",
        "type": "ctmc",
        "metadata": {"description": _header(chain, frr) + (f"; source: {source}" if source else "")},
        "features": [],
        "actions": [],
        "constants": [],
        "variables": variables,
        "properties": [{
            "name": "time",
            "expression": {"op": "filter", "fun": "values", "states": {"op": "initial"},
                           "values": {"op": "Emin", "exp": 1, "accumulate": ["time"], "reach": complete}},
        }],
        "automata": [{"name": "counts", "locations": [{"name": "l"}], "initial-locations": ["l"],
                      "edges": edges}],
        "system": {"elements": [{"automaton": "counts"}]},
    }
    return json.dumps(doc, indent=1, ensure_ascii=False) + "\n"


def _chain(rs: RuleSet, modules: int, semantics: str, max_states: int | None, source: str) -> Chain:
    try:
        return build_chain(rs, modules, semantics, max_states)
    except ChainTooLarge as exc:
        raise GgcError(Diagnostic(f"N = {modules}: {exc}; raise --max-species or use fewer modules",
                                  STATE_LIMIT, path=source or None)) from None


def export_prism(rs: RuleSet, modules: int, semantics: str = "ctmc", max_states: int | None = None,
                 source: str = "") -> str:
    """The PRISM model of ``rs`` with ``modules`` modules (rule weights as given): the entry
    point of ``ggc export --prism``.

    Raises
    ------
    GgcError : the reachable chain has more than ``max_states`` states.
    """
    return to_prism(_chain(rs, modules, semantics, max_states, source), None, source)


def export_jani(rs: RuleSet, modules: int, semantics: str = "ctmc", max_states: int | None = None,
                source: str = "") -> str:
    """The JANI model of ``rs`` (``ggc export --jani``); as :func:`export_prism`."""
    return to_jani(_chain(rs, modules, semantics, max_states, source), None, source)
