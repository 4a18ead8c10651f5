"""Graphviz drawings of a target tree and of a rule set (``ggc draw``).

The DOT text is built with the ``graphviz`` package and is deterministic. Rendering to SVG or
PNG runs Graphviz's ``dot`` program; when it is missing the error says how to install it.
"""

from __future__ import annotations

import graphviz

from ggc.diagnostics import Diagnostic, GgcError
from ggc.rules.ir import Rule, RuleKind, RuleSet

__all__ = ["draw_target", "draw_rules", "draw", "render", "FORMATS"]

FORMATS = ("dot", "svg", "png")

_KIND_COLOUR = {RuleKind.CONSTRUCT: "#2e7d32", RuleKind.COMMUNICATE: "#1565c0",
                RuleKind.DESTROY: "#c62828"}


def _target_into(g: graphviz.Graph, rs: RuleSet, prefix: str = "t_") -> None:
    t = rs.target
    finals = t.final_labels or tuple("" for _ in t.nodes)
    start = rs.start
    for node, label in zip(t.nodes, finals):
        text = f"{node}\n{label}" if label else node
        attrs = {"shape": "box", "style": "rounded,filled", "fillcolor": "#fff8e1"}
        if node == start:
            attrs["fillcolor"] = "#ffe082"
            attrs["penwidth"] = "2"
        g.node(prefix + node, text, **attrs)
    ports = t.edge_ports or tuple((None, None) for _ in t.edges)
    for (u, v), (pu, pv) in zip(t.edges, ports):
        attrs = {}
        if pu:
            attrs["taillabel"] = pu
        if pv:
            attrs["headlabel"] = pv
        g.edge(prefix + u, prefix + v, **attrs)


def draw_target(rs: RuleSet) -> graphviz.Graph:
    """The target tree: modules with their final labels (the start leaf highlighted), ports on
    edges."""
    g = graphviz.Graph(name=rs.target.name, graph_attr={"label": f"target {rs.target.name}",
                                                        "labelloc": "t", "fontname": "Helvetica"},
                       node_attr={"fontname": "Helvetica", "fontsize": "11"})
    _target_into(g, rs)
    return g


def _side(g: graphviz.Graph, rule: Rule, side: str, key: str) -> None:
    labels = rule.lhs if side == "l" else rule.rhs
    connected = rule.lhs_connected if side == "l" else rule.rhs_connected
    a, b = f"{key}{side}0", f"{key}{side}1"
    g.node(a, labels[0], shape="box", style="rounded")
    g.node(b, labels[1], shape="box", style="rounded")
    if connected:
        g.edge(a, b, taillabel=rule.ports[0] or "", headlabel=rule.ports[1] or "")
    else:
        g.edge(a, b, style="invis")


def _rule_cluster(g: graphviz.Graph, rule: Rule) -> None:
    key = f"r{rule.id}_"
    title = f"r{rule.id}  {rule.kind.value}  w={rule.weight}"
    if rule.irreversible:
        title += "  (irreversible)"
    if rule.reverse_of is not None:
        title += f"  reverses r{rule.reverse_of}"
    with g.subgraph(name=f"cluster_{key}") as c:
        c.attr(label=title, color=_KIND_COLOUR[rule.kind], fontcolor=_KIND_COLOUR[rule.kind],
               style="rounded")
        _side(c, rule, "l", key)
        c.node(f"{key}arrow", "⇒", shape="plaintext")
        _side(c, rule, "r", key)
        c.edge(f"{key}l1", f"{key}arrow", style="invis")
        c.edge(f"{key}arrow", f"{key}r0", style="invis")


def _rules_into(g: graphviz.Graph, rs: RuleSet) -> None:
    reversal_of: dict[int, Rule] = {r.reverse_of: r for r in rs.rules if r.reverse_of is not None}
    for f in rs.forward_rules:
        with g.subgraph(name=f"cluster_pair{f.id}") as pair:
            pair.attr(label="", style="dashed", color="#9e9e9e")
            _rule_cluster(pair, f)
            rev = reversal_of.get(f.id)
            if rev is not None:
                _rule_cluster(pair, rev)
    forward_ids = {f.id for f in rs.forward_rules}
    for r in rs.rules:  # reversals of rules that are themselves reversals, or of unknown ids
        if r.reverse_of is not None and r.reverse_of not in forward_ids:
            _rule_cluster(g, r)


def draw_rules(rs: RuleSet) -> graphviz.Graph:
    """The rule set: each rule a small two-module picture; a forward rule and its reversal are
    grouped in one dashed box."""
    g = graphviz.Graph(name=f"{rs.target.name}_rules",
                       graph_attr={"rankdir": "LR", "label": f"rules of {rs.target.name}",
                                   "labelloc": "t", "fontname": "Helvetica", "newrank": "true"},
                       node_attr={"fontname": "Helvetica", "fontsize": "10"},
                       edge_attr={"fontsize": "9"})
    _rules_into(g, rs)
    return g


def draw(rs: RuleSet, what: str = "all") -> graphviz.Graph:
    """``what`` is ``target``, ``rules`` or ``all`` (the target above its rules)."""
    if what == "target":
        return draw_target(rs)
    if what == "rules":
        return draw_rules(rs)
    g = graphviz.Graph(name=rs.target.name, graph_attr={"fontname": "Helvetica", "compound": "true"},
                       node_attr={"fontname": "Helvetica", "fontsize": "10"},
                       edge_attr={"fontsize": "9"})
    with g.subgraph(name="cluster_target") as t:
        t.attr(label=f"target {rs.target.name}", style="rounded")
        _target_into(t, rs)
    with g.subgraph(name="cluster_rules") as r:
        r.attr(label="rules", style="rounded")
        _rules_into(r, rs)
    return g


def render(graph: graphviz.Graph, fmt: str) -> bytes:
    """DOT text (``fmt='dot'``) or the picture rendered by Graphviz's ``dot`` program."""
    if fmt == "dot":
        return str(graph.source).encode("utf-8")
    try:
        return bytes(graph.pipe(format=fmt, quiet=True))
    except graphviz.ExecutableNotFound:
        raise GgcError(Diagnostic(
            f"drawing .{fmt} needs Graphviz's 'dot' program, which is not installed",
            "graphviz-missing",
            hint="install Graphviz (Debian/Ubuntu: apt-get install graphviz; macOS: brew install "
                 "graphviz; conda: conda install graphviz), or write .dot and render it elsewhere")
        ) from None
    except graphviz.CalledProcessError as exc:  # pragma: no cover - dot failing on our own DOT
        raise RuntimeError(f"Graphviz failed: {exc.stderr!r}") from exc
