"""PRISM export of a rule set's counter abstraction, for cross-checking ``ggc analyze`` with
PRISM or Storm.

The model is a CTMC with one counter per reachable component type (``f`` for free modules,
``c<t>`` for type t) and one command per type transition of the analyser's tables, whose rate
is the transition's weight times the number of ways the counts offer it (``c_t`` for a rule on
an edge of a type-t component, ``c_t·c_u`` or ``c_t·(c_t − 1)`` for a construct between two
components). Storm explores the same symmetry-reduced states as ``ggc analyze``.

``--semantics ctmc`` is the ``ssa`` engine's mass action. ``--semantics thesis`` is the thesis
scheduler with attempts made at rate N per frame (each transition's rate is N times its
probability per attempt): its jump chain and expected time in frames are exactly the
scheduler's; its variance and curve are those of Poisson-timed attempts, so only the expected
time is to be compared. States holding a complete target are absorbing (label
``"complete"``); the reward ``"time"`` is 1 per time unit: ``R{"time"}=? [ F "complete" ]``.
"""

from __future__ import annotations

from collections import defaultdict

from ggc.analyze.chain import Chain
from ggc.rules.ir import RuleSet
from ggc.verify.model import FREE

__all__ = ["to_prism", "export_prism"]


def _var(t: int) -> str:
    return "f" if t == FREE else f"c{t}"


def _num(x: float) -> str:
    return repr(float(x))


def to_prism(chain: Chain, frr: float | None = None, source: str = "", provenance: bool = True) -> str:
    """The PRISM text of ``chain``'s counter abstraction under FRR ``frr`` (None: the rule
    set's own weights)."""
    rs = chain.ruleset
    model = chain.model
    tables = chain.tables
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
    types = sorted(present)
    complete = [t for t in types if model.complete[t]]
    lines = ["// ggc counter abstraction of target " + rs.target.name
             + f": {n} modules, semantics {chain.semantics}"
             + ("" if frr is None else f", FRR {frr:g}")]
    if provenance and source:
        lines.append(f"// source: {source}")
    lines += ["ctmc", ""]
    cond = " | ".join(f"{_var(t)}>=1" for t in complete) or "false"
    lines.append(f"formula complete = {cond};")
    lines += ["", "module counts", f"  f : [0..{n}] init {n};"]
    for t in types:
        lines.append(f"  {_var(t)} : [0..{n // model.size[t]}] init 0;  // {model.size[t]} modules")

    def command(consumed: list[int], produced: dict[int, int], rate_terms: str, k: float,
                guard_extra: str) -> None:
        delta: dict[int, int] = defaultdict(int)
        for t in consumed:
            delta[t] -= 1
        for t, d in produced.items():
            delta[t] += d
        ups = [f"({_var(t)}'={_var(t)}{'+' if d > 0 else '-'}{abs(d)})" for t, d in sorted(delta.items()) if d]
        if not ups:
            return  # a no-op application: a self-loop, no effect on CTMC times
        lines.append(f"  [] !complete & {guard_extra} -> {rate_terms}*{_num(k)} : {' & '.join(ups)};")

    for t in sorted(tables.unary):
        if t not in present:
            continue
        groups: dict[tuple[int, tuple[int, ...]], float] = defaultdict(float)
        for ri, lab, c, df, prod in tables.unary[t]:
            groups[(df, prod)] += weight(ri, lab, c)
        for (df, prod), k in sorted(groups.items()):
            produced: dict[int, int] = defaultdict(int)
            if df:
                produced[FREE] += df
            for p in prod:
                produced[p] += 1
            command([t], produced, _var(t), k, f"{_var(t)}>=1")
    for (t, u) in sorted(tables.binary):
        bgroups: dict[int, float] = defaultdict(float)
        for ri, lab, c, tid in tables.binary[(t, u)]:
            bgroups[tid] += weight(ri, lab, c)
        for tid, k in sorted(bgroups.items()):
            if t == u:
                command([t, u], {tid: 1}, f"{_var(t)}*({_var(t)}-1)", k, f"{_var(t)}>=2")
            else:
                command([t, u], {tid: 1}, f"{_var(t)}*{_var(u)}", k, f"{_var(t)}>=1 & {_var(u)}>=1")
    lines += ["endmodule", "", 'label "complete" = complete;', "",
              'rewards "time"', "  true : 1;", "endrewards", ""]
    return "\n".join(lines)


def export_prism(rs: RuleSet, modules: int, semantics: str = "ctmc", max_states: int | None = None,
                 source: str = "") -> str:
    """The PRISM model of ``rs`` with ``modules`` modules (rule weights as given): the entry
    point of ``ggc export --prism``.

    Raises
    ------
    GgcError : the reachable chain has more than ``max_states`` states.
    """
    from ggc.analyze.chain import ChainTooLarge, build_chain
    from ggc.diagnostics import Diagnostic, GgcError

    try:
        chain = build_chain(rs, modules, semantics, max_states)
    except ChainTooLarge as exc:
        raise GgcError(Diagnostic(f"N = {modules}: {exc}; raise --max-species or use fewer modules",
                                  "state-limit", path=source or None)) from None
    return to_prism(chain, None, source)
