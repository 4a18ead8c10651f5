"""Graphviz drawings of a target tree and of a rule set (``ggc draw``): DOT text, or the picture
Graphviz renders from it (SVG, PNG).

The DOT text is built with the ``graphviz`` package and is deterministic. Rendering to SVG or
PNG runs Graphviz's ``dot`` program; when it is missing the error says how to install it.
"""

from __future__ import annotations

import graphviz

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import GRAPHVIZ_MISSING
from ggc.rules.ir import Rule, RuleKind, RuleSet

__all__ = ["convert", "FORMATS"]

#: What :func:`convert` writes: DOT text or a picture rendered from it.
FORMATS = ("dot", "svg", "png")

_KIND_COLOUR = {RuleKind.CONSTRUCT: "#2e7d32", RuleKind.COMMUNICATE: "#1565c0",
                RuleKind.DESTROY: "#c62828"}


def _target_into(g: graphviz.Graph, rs: RuleSet, prefix: str = "t_") -> None:
    t = rs.target
    finals = t.final_labels or tuple("" for _ in t.nodes)
    start = rs.start
    for node, label in zip(t.nodes, finals):
        text = f"{node}\\n{label}" if label else node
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


def _draw_target(rs: RuleSet) -> graphviz.Graph:
    """The target tree: modules with their final labels (the start leaf highlighted), ports on
    edges."""
    g = graphviz.Graph(name=rs.target.name, graph_attr={"label": f"target {rs.target.name}",
                                                        "labelloc": "t", "fontname": "Helvetica"},
                       node_attr={"fontname": "Helvetica", "fontsize": "11"},
                       edge_attr={"fontname": "Helvetica", "fontsize": "9"})
    _target_into(g, rs)
    return g


def _esc(text: object) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def _rule_row(rule: Rule) -> str:
    """One table row: the rule's name, then its two sides as module boxes; a connection is a
    line between the boxes, labelled with the docking ports when the target names them."""
    colour = _KIND_COLOUR[rule.kind]
    title = f"r{rule.id} {rule.kind.value}  w={rule.weight}"
    if rule.irreversible:
        title += "  irreversible"
    if rule.reverse_of is not None:
        title += f"  (reverses r{rule.reverse_of})"

    def side(labels: tuple[str, str], connected: bool) -> str:
        link = "—" if connected else "&nbsp;"
        ports = rule.ports
        if connected and (ports[0] or ports[1]):
            link = f"{_esc(ports[0] or '')}—{_esc(ports[1] or '')}"
        return (f'<TD BORDER="1" STYLE="rounded" CELLPADDING="4">{_esc(labels[0])}</TD>'
                f'<TD>{link}</TD>'
                f'<TD BORDER="1" STYLE="rounded" CELLPADDING="4">{_esc(labels[1])}</TD>')

    return (f'<TR><TD ALIGN="LEFT"><FONT COLOR="{colour}">{_esc(title)}</FONT></TD>'
            f'{side(rule.lhs, rule.lhs_connected)}<TD>&nbsp;⇒&nbsp;</TD>'
            f'{side(rule.rhs, rule.rhs_connected)}</TR>')


def _rules_into(g: graphviz.Graph, rs: RuleSet) -> None:
    """One node per forward rule: a table with the rule and, under it, its reversal. The nodes
    are chained by invisible edges so that they read top to bottom in growth order."""
    reversal_of: dict[int, Rule] = {r.reverse_of: r for r in rs.rules if r.reverse_of is not None}
    forward_ids = {f.id for f in rs.forward_rules}
    groups: list[tuple[str, list[Rule]]] = []
    for f in rs.forward_rules:
        rev = reversal_of.get(f.id)
        groups.append((f"rule{f.id}", [f] + ([rev] if rev is not None else [])))
    for r in rs.rules:  # reversals of reversals or of unknown rules (hand-written sets)
        if r.reverse_of is not None and r.reverse_of not in forward_ids:
            groups.append((f"rule{r.id}", [r]))
    previous = None
    for name, rules in groups:
        rows = "".join(_rule_row(r) for r in rules)
        g.node(name, f'<<TABLE BORDER="1" STYLE="rounded" CELLBORDER="0" CELLSPACING="3" '
                     f'COLOR="#9e9e9e">{rows}</TABLE>>', shape="plaintext")
        if previous is not None:
            g.edge(previous, name, style="invis")
        previous = name


def _draw_rules(rs: RuleSet) -> graphviz.Graph:
    """The rule set: each rule a small two-module picture; a forward rule and its reversal are
    grouped in one box, in growth order."""
    g = graphviz.Graph(name=f"{rs.target.name}_rules",
                       graph_attr={"label": f"rules of {rs.target.name}", "labelloc": "t",
                                   "fontname": "Helvetica", "ranksep": "0.1"},
                       node_attr={"fontname": "Helvetica", "fontsize": "10"},
                       edge_attr={"fontname": "Helvetica", "fontsize": "9"})
    _rules_into(g, rs)
    return g


def _draw(rs: RuleSet, what: str) -> graphviz.Graph:
    """``what`` is ``target``, ``rules`` or ``all`` (the target above its rules)."""
    if what == "target":
        return _draw_target(rs)
    if what == "rules":
        return _draw_rules(rs)
    g = graphviz.Graph(name=rs.target.name, graph_attr={"fontname": "Helvetica", "ranksep": "0.1"},
                       node_attr={"fontname": "Helvetica", "fontsize": "10"},
                       edge_attr={"fontname": "Helvetica", "fontsize": "9"})
    with g.subgraph(name="cluster_target") as t:
        t.attr(label=f"target {rs.target.name}", style="rounded")
        _target_into(t, rs)
    with g.subgraph(name="cluster_rules") as r:
        r.attr(label="rules (forward rule above its reversal, in growth order)", style="rounded")
        _rules_into(r, rs)
    return g


def convert(rs: RuleSet, *, what: str = "all", fmt: str = "dot") -> bytes:
    """The drawing of ``rs``'s target (``what='target'``), its rules (``'rules'``) or both, the
    target above its rules (``'all'``): DOT text (``fmt='dot'``) or the picture Graphviz's
    ``dot`` program renders (``'svg'``, ``'png'``).

    Raises
    ------
    GgcError : ``graphviz-missing`` when a picture is asked for and ``dot`` is not installed.
    """
    graph = _draw(rs, what)
    if fmt == "dot":
        return str(graph.source).encode("utf-8")
    try:
        return bytes(graph.pipe(format=fmt, quiet=True))
    except graphviz.ExecutableNotFound:
        raise GgcError(Diagnostic(
            f"drawing .{fmt} needs Graphviz's 'dot' program, which is not installed",
            GRAPHVIZ_MISSING,
            hint="install Graphviz (Debian/Ubuntu: apt-get install graphviz; macOS: brew install "
                 "graphviz; conda: conda install graphviz), or write .dot and render it elsewhere")
        ) from None
    except graphviz.CalledProcessError as exc:  # pragma: no cover - dot failing on our own DOT
        raise RuntimeError(f"Graphviz failed: {exc.stderr!r}") from exc
