"""A reachable chain's counter abstraction (:mod:`ggc.emit._counters`) as a JANI model (JSON,
jani-version 1), the same CTMC as :mod:`ggc.emit.prism` writes: one automaton with one
location, a bounded integer per counter, one edge per command, and the property ``time``, the
expected time to reach a complete target.
"""

from __future__ import annotations

import json
from typing import Any

from ggc.emit._counters import counter_model, describe, variable
from ggc.model.chain import Chain

__all__ = ["convert"]


def _op(op: str, *args: Any) -> Any:
    """A JANI expression: ``¬`` is unary, the binary operators nest to the left."""
    if op == "¬":
        return {"op": op, "exp": args[0]}
    out = args[0]
    for a in args[1:]:
        out = {"op": op, "left": out, "right": a}
    return out


def _at_least(t: int, m: int) -> Any:
    return _op("≤", m, variable(t))  # JANI's core has ≤, not ≥ (a derived operator)


def convert(chain: Chain, *, frr: float | None = None, source: str | None = None) -> str:
    """The JANI text of ``chain``'s counter abstraction under FRR ``frr`` (None: the rule set's
    own weights); ``source`` is named in its metadata."""
    ab = counter_model(chain, frr)
    n = ab.modules
    complete = _op("∨", *[_at_least(t, 1) for t in ab.complete]) if ab.complete else False
    not_complete = _op("¬", complete)
    variables = [{"name": "f", "type": {"kind": "bounded", "base": "int", "lower-bound": 0, "upper-bound": n},
                  "initial-value": n}]
    variables += [{"name": variable(t), "type": {"kind": "bounded", "base": "int", "lower-bound": 0,
                                                 "upper-bound": n // ab.size[t]},
                   "initial-value": 0, "comment": f"{ab.size[t]} modules"} for t in ab.types]
    edges = []
    for c in ab.commands:
        first = variable(c.rate[0])
        rate: Any = _op("*", first, _op("-", first, 1)) if c.same else _op("*", *[variable(t) for t in c.rate])
        edges.append({
            "location": "l",
            "guard": {"exp": _op("∧", not_complete, *[_at_least(t, m) for t, m in c.guard])},
            "rate": {"exp": _op("*", rate, float(c.k))},
            "destinations": [{"location": "l", "assignments": [
                {"ref": variable(t), "value": _op("+" if d > 0 else "-", variable(t), abs(d))}
                for t, d in c.delta]}],
        })
    doc = {
        "jani-version": 1,
        "name": f"ggc_{chain.ruleset.target.name}",
        "type": "ctmc",
        "metadata": {"description": describe(chain, frr) + (f"; source: {source}" if source else "")},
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
