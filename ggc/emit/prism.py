"""A reachable chain's counter abstraction (:mod:`ggc.emit._counters`) as a PRISM CTMC, for
cross-checking ``ggc analyze`` with PRISM or Storm.

States holding a complete target are absorbing (label ``"complete"``); the reward ``"time"`` is
1 per time unit, so ``R{"time"}=? [ F "complete" ]`` is the expected assembly time.
"""

from __future__ import annotations

from ggc.emit._counters import counter_model, describe, variable
from ggc.emit._header import comment
from ggc.model.chain import Chain

__all__ = ["convert"]


def convert(chain: Chain, *, frr: float | None = None, source: str | None = None) -> str:
    """The PRISM text of ``chain``'s counter abstraction under FRR ``frr`` (None: the rule
    set's own weights); ``source`` is named in its opening comment."""
    ab = counter_model(chain, frr)
    n = ab.modules
    lines = comment([describe(chain, frr)] + ([f"source: {source}"] if source else []), "//")
    lines += ["ctmc", ""]
    cond = " | ".join(f"{variable(t)}>=1" for t in ab.complete) or "false"
    lines.append(f"formula complete = {cond};")
    lines += ["", "module counts", f"  f : [0..{n}] init {n};"]
    for t in ab.types:
        lines.append(f"  {variable(t)} : [0..{n // ab.size[t]}] init 0;  // {ab.size[t]} modules")
    for c in ab.commands:
        ups = [f"({variable(t)}'={variable(t)}{'+' if d > 0 else '-'}{abs(d)})" for t, d in c.delta]
        guard = " & ".join(f"{variable(t)}>={m}" for t, m in c.guard)
        first = variable(c.rate[0])
        rate = f"{first}*({first}-1)" if c.same else "*".join(variable(t) for t in c.rate)
        lines.append(f"  [] !complete & {guard} -> {rate}*{float(c.k)!r} : {' & '.join(ups)};")
    lines += ["endmodule", "", 'label "complete" = complete;', "",
              'rewards "time"', "  true : 1;", "endrewards", ""]
    return "\n".join(lines)
