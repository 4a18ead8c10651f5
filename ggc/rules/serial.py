"""Reading rules.json, format ``ggc-rules/1`` (docs/semantics.md §6; schema in
docs/rules.schema.json). The writer is :mod:`ggc.emit.rules_json`.

Reading accepts any ggc-rules/1 file — RSGP output, hand-written or mutated — and reports every
problem at its line and column.
"""

from __future__ import annotations

import json
import math
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.errorcodes import BAD_FORMAT, BAD_JSON, BAD_RULES, TARGET_TREE
from ggc.rules.check import target_violations
from ggc.rules.ir import FREE_LABEL, Provenance, Rule, RuleKind, RuleSet, Step, Target

__all__ = ["FORMAT", "from_json"]

FORMAT = "ggc-rules/1"


def _locate(text: str, path: list[str | int]) -> tuple[int, int]:
    """1-based (line, column) of the JSON value at ``path`` in ``text`` (best effort)."""
    pos = _find(text, 0, path)
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return line, col


def _skip_ws(text: str, i: int) -> int:
    n = len(text)
    while i < n and text[i] in " \t\r\n":
        i += 1
    return i


def _skip_value(text: str, i: int) -> int:
    i = _skip_ws(text, i)
    if i >= len(text):
        return i
    c = text[i]
    if c == '"':
        i += 1
        while i < len(text) and text[i] != '"':
            i += 2 if text[i] == "\\" else 1
        return i + 1
    if c in "[{":
        depth = 0
        while i < len(text):
            ch = text[i]
            if ch == '"':
                i = _skip_value(text, i)
                continue
            if ch in "[{":
                depth += 1
            elif ch in "]}":
                depth -= 1
                if depth == 0:
                    return i + 1
            i += 1
        return i
    while i < len(text) and text[i] not in ",]} \t\r\n":
        i += 1
    return i


def _find(text: str, i: int, path: list[str | int]) -> int:
    i = _skip_ws(text, i)
    if not path or i >= len(text):
        return i
    key, rest = path[0], path[1:]
    if text[i] == "{" and isinstance(key, str):
        i += 1
        while True:
            i = _skip_ws(text, i)
            if i >= len(text) or text[i] == "}":
                return i
            kstart = i
            i = _skip_value(text, i)
            try:
                k = json.loads(text[kstart:i])
            except ValueError:
                return kstart
            i = _skip_ws(text, i)
            i = _skip_ws(text, i + 1)  # the colon
            if k == key:
                return _find(text, i, rest) if rest else i
            i = _skip_ws(text, _skip_value(text, i))
            if i < len(text) and text[i] == ",":
                i += 1
    if text[i] == "[" and isinstance(key, int):
        i += 1
        for _ in range(key):
            i = _skip_ws(text, _skip_value(text, i))
            if i < len(text) and text[i] == ",":
                i += 1
        return _find(text, i, rest) if rest else _skip_ws(text, i)
    return i


class _Reader:
    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.file = file
        #: The .gg file that provenance spans refer to (the "source" key), if any.
        self.source = file
        self.diags: list[Diagnostic] = []

    def error(self, where: list[str | int], message: str, code: str = BAD_RULES,
              hint: str | None = None) -> None:
        line, col = _locate(self.text, where)
        pointer = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in where).lstrip(".")
        self.diags.append(Diagnostic(f"{pointer}: {message}" if pointer else message, code,
                                     span=Span(self.file, line, col, line, col + 1), hint=hint))


def _is_label(x: Any) -> bool:
    return isinstance(x, str) and x != ""


def _json_limit(exc: ValueError | RecursionError) -> str:
    if isinstance(exc, RecursionError):
        return "it is nested deeper than ggc reads (rules.json is at most a few levels deep)"
    return "it holds a number of thousands of digits (rules.json holds no number that long)"


def from_json(text: str, file: str = "<rules.json>") -> RuleSet:
    """Read a ggc-rules/1 document: any *well-formed* one, whatever its rules do.

    Well formed means the format's shape (docs/rules-json.md): the keys and their types, a
    target that is a tree of at least two modules, rules with unique positive ids (not
    necessarily contiguous or in order: the rules are kept in id order), a kind that agrees with
    the connection flags, positive weights. What the rules then get wrong — a ``reverse_of``
    that names no rule, zero or several irreversible rules, labels no rule produces — is for
    the verifier to judge (:mod:`ggc.rules.check`), not a reason to refuse the file.

    Raises
    ------
    GgcError
        ``bad-json`` for text that is not JSON, ``bad-rules`` (located at the offending value)
        for anything that breaks the format.
    """
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GgcError(Diagnostic(f"not valid JSON: {exc.msg}", BAD_JSON,
                                  span=Span(file, exc.lineno, exc.colno, exc.lineno, exc.colno + 1))) from None
    except (ValueError, RecursionError) as exc:  # a number of thousands of digits; nesting too deep
        raise GgcError(Diagnostic(f"cannot read this JSON: {_json_limit(exc)}", BAD_JSON, path=file)) from None
    rd = _Reader(text, file)
    if not isinstance(doc, dict):
        rd.error([], "a rules file is a JSON object")
        raise GgcError(rd.diags)
    if isinstance(doc.get("source"), str):
        rd.source = doc["source"]
    if doc.get("format") != FORMAT:
        rd.error(["format"] if "format" in doc else [],
                 f"unsupported format {doc.get('format')!r}; expected {FORMAT!r}", BAD_FORMAT)
        raise GgcError(rd.diags)
    free = doc.get("free_label", FREE_LABEL)
    if not _is_label(free):
        rd.error(["free_label"], "free_label must be a non-empty string")
        free = FREE_LABEL
    target = _read_target(rd, doc.get("target"))
    rules_doc = doc.get("rules")
    rules: list[Rule] = []
    if not isinstance(rules_doc, list) or not rules_doc:
        rd.error(["rules"] if "rules" in doc else [], "rules must be a non-empty list")
    else:
        for i, rdoc in enumerate(rules_doc):
            rule = _read_rule(rd, i, rdoc)
            if rule is not None:
                rules.append(rule)
    settings = doc.get("settings", {})
    if not isinstance(settings, dict):
        rd.error(["settings"], "settings must be an object")
        settings = {}
    frr = settings.get("frr", 1)
    if isinstance(frr, bool) or not isinstance(frr, (int, float)) or not frr > 0 or not math.isfinite(frr):
        rd.error(["settings", "frr"], "frr must be a positive number")
        frr = 1
    modules = settings.get("modules")
    if modules is not None and (isinstance(modules, bool) or not isinstance(modules, int) or modules < 1):
        rd.error(["settings", "modules"], "modules must be a positive whole number")
        modules = None
    start = settings.get("start")
    if start is not None and not isinstance(start, str):
        rd.error(["settings", "start"], "start must be a module name")
        start = None
    meta_doc = doc.get("meta", {})
    meta = tuple(sorted((str(k), str(v)) for k, v in meta_doc.items())) if isinstance(meta_doc, dict) else ()
    if rd.diags or target is None:
        raise GgcError(rd.diags)
    ids = [r.id for r in rules]
    if len(set(ids)) != len(ids):
        seen: set[int] = set()
        for i, r in enumerate(rules):
            if r.id in seen:
                rd.error(["rules", i, "id"], f"rule id {r.id} is used twice")
            seen.add(r.id)
    if rd.diags:
        raise GgcError(rd.diags)
    rules.sort(key=lambda r: r.id)
    return RuleSet(target, tuple(rules), free, frr, modules, start, meta)


def _read_target(rd: _Reader, t: Any) -> Target | None:
    if not isinstance(t, dict):
        rd.error(["target"], "target must be an object with name, nodes and edges")
        return None
    name = t.get("name")
    nodes = t.get("nodes")
    edges = t.get("edges")
    ok = True
    if not isinstance(name, str):
        rd.error(["target", "name"], "target.name must be a string")
        ok = False
    if not isinstance(nodes, list) or not all(isinstance(n, str) for n in nodes) or len(set(nodes)) != len(nodes):
        rd.error(["target", "nodes"], "target.nodes must be a list of distinct module names")
        return None
    if not isinstance(edges, list):
        rd.error(["target", "edges"], "target.edges must be a list of [u, v] pairs")
        return None
    names = set(nodes)
    pairs: list[tuple[str, str]] = []
    for i, e in enumerate(edges):
        if (not isinstance(e, list) or len(e) != 2 or not all(isinstance(x, str) for x in e)
                or e[0] not in names or e[1] not in names or e[0] == e[1]):
            rd.error(["target", "edges", i], "an edge is a pair of two different module names of target.nodes")
            ok = False
        else:
            pairs.append((e[0], e[1]))
    if ok:
        # A target that is no tree is refused by every reader, not only judged by verify.
        for v in target_violations(Target(str(name), tuple(nodes), tuple(pairs))):
            if v.code == TARGET_TREE:
                rd.error(["target", "edges"], f"the target must be a tree: {v.message}")
                ok = False
    ports_doc = t.get("edge_ports", [])
    edge_ports: list[tuple[str | None, str | None]] = []
    if ports_doc:
        if not isinstance(ports_doc, list) or len(ports_doc) != len(edges):
            rd.error(["target", "edge_ports"], "edge_ports must list one [port, port] pair per edge")
            ok = False
        else:
            for i, p in enumerate(ports_doc):
                if not isinstance(p, list) or len(p) != 2 or not all(x is None or isinstance(x, str) for x in p):
                    rd.error(["target", "edge_ports", i], "a port pair is [port or null, port or null]")
                    ok = False
                else:
                    edge_ports.append((p[0], p[1]))
    finals_doc = t.get("final_labels")
    finals: tuple[str, ...] | None = None
    if finals_doc is not None:
        if not isinstance(finals_doc, dict) or set(finals_doc) != names or not all(
                _is_label(v) for v in finals_doc.values()):
            rd.error(["target", "final_labels"], "final_labels maps every module to its final label")
            ok = False
        else:
            finals = tuple(finals_doc[n] for n in nodes)
    if not ok:
        return None
    if all(p == (None, None) for p in edge_ports):
        edge_ports = []  # canonical: no ports given
    return Target(str(name), tuple(nodes), tuple(pairs), tuple(edge_ports), finals)


#: The largest rule id: ids are kept in 32-bit signed integers by the explorers' tables.
MAX_RULE_ID = 2**31 - 1


def _read_rule(rd: _Reader, i: int, d: Any) -> Rule | None:
    where: list[str | int] = ["rules", i]
    if not isinstance(d, dict):
        rd.error(where, "a rule is a JSON object")
        return None
    ok = True
    rid = d.get("id")
    if isinstance(rid, bool) or not isinstance(rid, int) or rid < 1:
        rd.error(where + ["id"], "id must be a positive whole number")
        ok = False
    elif rid > MAX_RULE_ID:
        rd.error(where + ["id"], f"id {rid} is above {MAX_RULE_ID:,}, the largest rule id")
        ok = False
    lhs, rhs = d.get("lhs"), d.get("rhs")
    for key, side in (("lhs", lhs), ("rhs", rhs)):
        if not isinstance(side, list) or len(side) != 2 or not all(_is_label(x) for x in side):
            rd.error(where + [key], f"{key} must be a pair of labels (non-empty strings)")
            ok = False
    lc, rc = d.get("lhs_connected"), d.get("rhs_connected")
    if not isinstance(lc, bool) or not isinstance(rc, bool):
        rd.error(where + ["lhs_connected" if not isinstance(lc, bool) else "rhs_connected"],
                 "lhs_connected and rhs_connected must be true or false")
        return None
    try:
        kind = RuleKind(d.get("kind"))
    except ValueError:
        rd.error(where + ["kind"], f"kind must be construct, destroy or communicate, not {d.get('kind')!r}")
        return None
    if kind.connected != (lc, rc):
        expected = RuleKind.of(lc, rc)
        rd.error(where + ["kind"], f"kind '{kind.value}' disagrees with the connection flags "
                                   f"(lhs_connected={str(lc).lower()}, rhs_connected={str(rc).lower()}"
                                   + (f" make it '{expected.value}')" if expected else ", which no kind has)"))
        ok = False
    weight = d.get("weight", 1)
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight > 0 or not math.isfinite(weight):
        rd.error(where + ["weight"], "weight must be a positive number")
        ok = False
    rev = d.get("reverse_of")
    if rev is not None and (isinstance(rev, bool) or not isinstance(rev, int)):
        rd.error(where + ["reverse_of"], "reverse_of must be a rule id or null")
        ok = False
    irr = d.get("irreversible", False)
    if not isinstance(irr, bool):
        rd.error(where + ["irreversible"], "irreversible must be true or false")
        ok = False
    ports_doc = d.get("ports", [None, None])
    if ports_doc is None:
        ports_doc = [None, None]
    if not isinstance(ports_doc, list) or len(ports_doc) != 2 or not all(
            p is None or isinstance(p, str) for p in ports_doc):
        rd.error(where + ["ports"], "ports must be [port or null, port or null]")
        ok = False
    prov = Provenance(Step.GIVEN)
    pd = d.get("provenance")
    if isinstance(pd, dict):
        try:
            step = Step(pd.get("step", "given"))
        except ValueError:
            step = Step.GIVEN
        edge = pd.get("edge")
        span = pd.get("span")
        prov = Provenance(
            step,
            (edge[0], edge[1]) if isinstance(edge, list) and len(edge) == 2 and all(isinstance(x, str) for x in edge) else None,
            Span(rd.source, *span) if isinstance(span, list) and len(span) == 4 and all(
                isinstance(x, int) and not isinstance(x, bool) for x in span) else None,
        )
    if not ok:
        return None
    assert isinstance(lhs, list) and isinstance(rhs, list) and isinstance(rid, int)
    return Rule(rid, kind, (lhs[0], lhs[1]), (rhs[0], rhs[1]), weight, rev, irr,
                (ports_doc[0], ports_doc[1]), prov)
