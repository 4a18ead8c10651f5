"""rules.json, format ``ggc-rules/1`` (docs/semantics.md §6; schema in docs/rules.schema.json):
a rule set as the common input of every tool. The reader is :func:`ggc.rules.serial.from_json`.

Writing is deterministic (fixed key order, one rule per line, no timestamps), so that the same
input and options give byte-identical files, and a round trip through the reader reproduces a
file exactly.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

from ggc.emit._header import header, header_lines
from ggc.rules.ir import Rule, RuleKind, RuleSet, Step
from ggc.rules.serial import FORMAT

__all__ = ["convert", "chunks"]


def _dump(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False, separators=(", ", ": "), allow_nan=False)


def _number(x: float | int) -> float | int:
    if isinstance(x, float) and x.is_integer() and abs(x) < 2**53:
        return int(x)
    return x


_SAFE_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_:.-+ ")


class _Quoter(dict[str | None, str]):
    """JSON text of a label or port, cached: labels recur in several rules each."""

    def __missing__(self, key: str | None) -> str:
        if key is None:
            text = "null"
        elif _SAFE_CHARS.issuperset(key):
            text = '"' + key + '"'
        else:
            text = json.dumps(key, ensure_ascii=False)
        self[key] = text
        return text


# Per kind, the fixed text between the id and the left-hand side, and the connection flags.
_KIND_TEXT = {
    kind: (f'"kind": "{kind.value}", "lhs": [',
           f'"lhs_connected": {str(kind.connected[0]).lower()}, "rhs": [',
           f'"rhs_connected": {str(kind.connected[1]).lower()}, "weight": ')
    for kind in RuleKind
}
_STEP_TEXT = {step: f'"step": "{step.value}"' for step in Step}


def _rule_line(r: Rule, q: _Quoter) -> str:
    # Hot for large targets (four rules per module): plain string building, no dicts.
    k1, k2, k3 = _KIND_TEXT[r.kind]
    lhs, rhs, ports = r.lhs, r.rhs, r.ports
    w = r.weight
    wt = str(w) if type(w) is int else json.dumps(_number(w))
    rev = r.reverse_of
    line = (f'    {{"id": {r.id}, {k1}{q[lhs[0]]}, {q[lhs[1]]}], {k2}{q[rhs[0]]}, {q[rhs[1]]}], '
            f'{k3}{wt}, "reverse_of": {"null" if rev is None else rev}, '
            f'"irreversible": {"true" if r.irreversible else "false"}, '
            f'"ports": [{q[ports[0]]}, {q[ports[1]]}]')
    p = r.provenance
    step = p.step
    if step is Step.GIVEN:
        return line + "}"
    prov = _STEP_TEXT[step]
    edge, sp = p.edge, p.span
    if edge is not None:
        prov += f', "edge": [{q[edge[0]]}, {q[edge[1]]}]'
    if sp is not None:
        prov += f', "span": [{sp.line}, {sp.column}, {sp.end_line}, {sp.end_column}]'
    return line + ', "provenance": {' + prov + "}}"


def chunks(rs: RuleSet, *, source: str | None = None, chunk: int = 4096) -> Iterator[str]:
    """The text of :func:`convert` in pieces of ``chunk`` rules, so that a large rule set
    streams to its file instead of being held whole."""
    t = rs.target
    counts = {k.value: 0 for k in RuleKind}
    for r in rs.rules:
        counts[r.kind.value] += 1
    out = ["{", *header_lines(header(FORMAT, source=source))]
    out.append('  "target": {')
    out.append(f'    "name": {_dump(t.name)},')
    out.append(f'    "nodes": {_dump(list(t.nodes))},')
    out.append(f'    "edges": {_dump([list(e) for e in t.edges])},')
    if t.edge_ports:
        out.append(f'    "edge_ports": {_dump([list(p) for p in t.edge_ports])},')
    if t.final_labels is not None:
        out.append(f'    "final_labels": {_dump(dict(zip(t.nodes, t.final_labels)))},')
    out.append(f'    "size": {len(t.nodes)}')
    out.append("  },")
    out.append(f'  "free_label": {_dump(rs.free_label)},')
    settings: dict[str, Any] = {"frr": _number(rs.frr)}
    if rs.modules is not None:
        settings["modules"] = rs.modules
    if rs.start is not None:
        settings["start"] = rs.start
    out.append(f'  "settings": {_dump(settings)},')
    out.append(f'  "counts": {_dump(counts)},')
    if rs.meta:
        out.append(f'  "meta": {_dump(dict(rs.meta))},')
    out.append('  "rules": [\n')
    yield "\n".join(out)
    q = _Quoter()
    rules = rs.rules
    last = len(rules) - 1
    for start in range(0, len(rules), chunk):
        part = [_rule_line(r, q) for r in rules[start:start + chunk]]
        yield ",\n".join(part) + ("\n" if start + chunk > last else ",\n")
    yield "  ]\n}\n"


def convert(rs: RuleSet, *, source: str | None = None) -> str:
    """The ggc-rules/1 text of ``rs``; ``source`` (the .gg path as given) is recorded, and the
    provenance spans of the rules refer to it."""
    return "".join(chunks(rs, source=source))
