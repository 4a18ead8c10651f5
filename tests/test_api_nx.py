"""networkx interop (ggc.nx): targets round-trip through graphs, graphs that are no target are
refused with the language's own diagnostics, and reachable structures come back as graphs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import networkx as nx
import pytest
from hypothesis import HealthCheck, given, settings
from networkx.algorithms.isomorphism import GraphMatcher

from ggc import compile_source, compile_text
from ggc.diagnostics import GgcError, render_error
from ggc.model import ComponentTypes
from ggc.nx import compile_graph, reachable_structures, target_graph, to_gg
from ggc.randtree import random_tree, tree_to_gg
from ggc.rules.ir import RuleSet
from ggc.testing import WrittenTree, target_trees
from ggc.verify import verify_run
from tests.conftest import GRAMMARS

GG = sorted(GRAMMARS.glob("*.gg"))


def rules(rs: RuleSet) -> list[tuple[object, ...]]:
    """The rules without their source spans (a graph's text is not the file's)."""
    return [(r.id, r.kind, r.lhs, r.rhs, r.weight, r.reverse_of, r.irreversible, r.ports, r.provenance.edge)
            for r in rs.rules]


def tee() -> nx.Graph[str]:
    g: nx.Graph[str] = nx.Graph(name="tee", frr=3)
    g.add_edges_from([("a", "b"), ("b", "c"), ("b", "d")])
    g.edges["a", "b"]["ports"] = {"a": "E", "b": "W"}
    g.edges["b", "d"]["ports"] = {"d": "N"}
    return g


def test_a_graph_compiles_as_the_same_target_written_in_gg() -> None:
    by_graph = compile_graph(tee())
    by_text = compile_text("target tee {\n frr = 3\n a.E -- b.W\n b -- c\n b -- d.N\n}\n", "tee.gg")
    assert rules(by_graph.ruleset) == rules(by_text.ruleset)
    assert by_graph.ruleset.target == by_text.ruleset.target
    assert by_graph.source.path == "<networkx:tee>" and by_graph.source.text == to_gg(tee())


def test_keywords_override_the_graph_attributes() -> None:
    rs = compile_graph(tee(), "other", frr=2.5, modules=6, start="c").ruleset
    assert (rs.target.name, rs.frr, rs.modules, rs.start) == ("other", 2.5, 6, "c")


@pytest.mark.parametrize("path", GG, ids=lambda p: p.stem)
def test_every_grammar_round_trips_through_a_graph(path: Path) -> None:
    for target in _targets(path):
        compiled = compile_source(str(path), target)
        g = target_graph(compiled.ruleset)
        assert g.graph["name"] == compiled.tree.name and list(g.nodes) == list(compiled.tree.nodes)
        again = compile_graph(g)
        assert rules(again.ruleset) == rules(compiled.ruleset)
        assert (again.ruleset.frr, again.ruleset.modules, again.ruleset.start) == (
            compiled.ruleset.frr, compiled.ruleset.modules, compiled.ruleset.start)
        assert _same_graph(target_graph(again.ruleset), g)
        # The compiled tree's settings are those written in the graph's text: compare the trees.
        tree, tree_again = target_graph(compiled.tree), target_graph(again.tree)
        tree.graph = tree_again.graph = {}
        assert _same_graph(tree, tree_again)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(target_trees(max_modules=25))
def test_random_trees_round_trip_with_their_ports(tree: WrittenTree) -> None:
    compiled = compile_text(tree.text, "t.gg")
    g = target_graph(compiled.tree)
    assert set(map(frozenset, g.edges)) == set(map(frozenset, tree.edges))
    for (u, v), (pu, pv) in zip(tree.edges, tree.ports):
        assert g.edges[u, v].get("ports", {}) == {k: p for k, p in ((u, pu), (v, pv)) if p is not None}
    assert rules(compile_graph(g).ruleset) == rules(compiled.ruleset)


@pytest.mark.parametrize("seed", range(40))
def test_the_text_keeps_every_nodes_neighbour_order(seed: int) -> None:
    """RSGP breaks ties by a node's neighbour order; graph.edges lists edges node by node, which
    reorders some node's neighbours for some of these shuffled spellings."""
    _, edges = random_tree(20, seed)
    compiled = compile_text(tree_to_gg("t", edges, seed=seed), "t.gg")
    again = compile_graph(target_graph(compiled.ruleset))
    assert rules(again.ruleset) == rules(compiled.ruleset)
    adjacency = {x: [e.v if e.u == x else e.u for e in compiled.tree.edges if x in (e.u, e.v)]
                 for x in compiled.tree.nodes}
    assert again.tree.adjacency() == adjacency


def test_nodes_of_any_kind_take_their_names_from_the_name_attribute() -> None:
    g = nx.balanced_tree(2, 2)
    nx.set_node_attributes(g, {n: f"m{n}" for n in g}, "name")
    rs = compile_graph(g, "bintree").ruleset
    assert rs.target.nodes == tuple(f"m{n}" for n in g)
    assert nx.is_isomorphic(target_graph(rs), g)


# -- refusals: the language's diagnostics ----------------------------------------------------

def _refusal(g: nx.Graph[Any], **kw: Any) -> GgcError:
    with pytest.raises(GgcError) as exc:
        compile_graph(g, **kw)
    return exc.value


def _language(text: str) -> list[tuple[str, str]]:
    with pytest.raises(GgcError) as exc:
        compile_text(text, "t.gg")
    return [(d.code, d.message) for d in exc.value.diagnostics]


@pytest.mark.parametrize("code, edges", [
    ("cycle", [("a", "b"), ("b", "c"), ("c", "a")]),
    ("self-loop", [("a", "b"), ("b", "b")]),
    ("disconnected", [("a", "b"), ("c", "d")]),
    ("too-many-neighbours", [("h", x) for x in "abcde"]),
], ids=lambda x: x if isinstance(x, str) else "")
def test_a_graph_that_is_no_tree_gets_the_languages_diagnostics(code: str, edges: list[tuple[str, str]]) -> None:
    g: nx.Graph[str] = nx.Graph(name="t")
    g.add_edges_from(edges)
    error = _refusal(g)
    # The same mistakes, in the same words, as the graph's edges written in a .gg file by hand.
    written = "\n".join(line for line in to_gg(g).splitlines() if " -- " in line)
    assert [(d.code, d.message) for d in error.diagnostics] == _language(f"target t {{\n{written}\n}}\n")
    assert [d.code for d in error.diagnostics] == [code]
    for d in error.diagnostics:
        assert d.span is not None and d.span.file == "<networkx:t>"
    # Rendered, it quotes the offending line of the graph's text: no other file is needed.
    rendered = render_error(error, {})
    first = error.diagnostics[0]
    assert rendered.startswith(f"<networkx:t>:{first.span.line}:{first.span.column}: error: ")  # type: ignore[union-attr]
    assert "\n    " in rendered and "^" in rendered


def test_the_cycle_diagnostic_names_every_edge_of_the_cycle() -> None:
    error = _refusal(nx.cycle_graph(["a", "b", "c", "d"]))
    (d,) = error.diagnostics
    assert d.code == "cycle"
    for u, v in [("a", "b"), ("b", "c"), ("c", "d"), ("d", "a")]:
        assert f"{u} -- {v}" in d.message or f"{v} -- {u}" in d.message
    assert len(d.notes) == 3


def test_an_isolated_node_disconnects_the_target() -> None:
    g: nx.Graph[str] = nx.path_graph(["a", "b"])
    g.add_node("lonely")
    (d,) = _refusal(g).diagnostics
    assert d.code == "disconnected" and "{lonely}" in d.message


@pytest.mark.parametrize("build, code", [
    (lambda: _with_ports({"a": "Q"}), "unknown-port"),
    (lambda: _reused_port(), "port-reused"),
    (lambda: nx.empty_graph(["a"]), "one-module"),
    (lambda: nx.Graph(), "empty-target"),
    (lambda: nx.path_graph(["a", "b"]), "bad-setting"),
], ids=["unknown-port", "port-reused", "one-module", "empty", "bad-start"])
def test_other_mistakes_are_the_languages_too(build: Any, code: str) -> None:
    kw = {"start": "nobody"} if code == "bad-setting" else {}
    assert [d.code for d in _refusal(build(), **kw).diagnostics] == [code]


def _with_ports(ports: dict[str, str]) -> nx.Graph[str]:
    g: nx.Graph[str] = nx.path_graph(["a", "b"])
    g.edges["a", "b"]["ports"] = ports
    return g


def _reused_port() -> nx.Graph[str]:
    g: nx.Graph[str] = nx.path_graph(["a", "b", "c"])
    g.edges["a", "b"]["ports"] = {"b": "N"}
    g.edges["b", "c"]["ports"] = {"b": "N"}
    return g


@pytest.mark.parametrize("build, needle", [
    (lambda: nx.path_graph(3), "node 0 has no module name: give it a 'name' attribute"),
    (lambda: nx.relabel_nodes(nx.path_graph(2), {0: "a", 1: "b c"}), "'b c', not a .gg name"),
    (lambda: _named({"x": "a", "y": "a"}), "nodes 'x' and 'y' are both called 'a'"),
    (lambda: _with_ports({"z": "N"}), "'ports' must map the edge's ends"),
    (lambda: _with_ports(["N", "S"]), "'ports' must map the edge's ends"),  # type: ignore[arg-type]
    (lambda: _with_ports({"a": 3}), "the port of a is 3, not a port name"),  # type: ignore[dict-item]
    (lambda: _graph_attr(frr=math.inf), "frr is inf, not a finite number"),
    (lambda: _graph_attr(modules=2.5), "modules is 2.5, not a whole number"),
    (lambda: _graph_attr(name="path graph"), "the target's name (the graph's 'name' attribute, or name=…) is 'path graph'"),
], ids=["int-nodes", "bad-name", "same-name", "ports-keys", "ports-type", "port-value", "frr", "modules", "name"])
def test_what_the_language_cannot_express_is_a_value_error(build: Any, needle: str) -> None:
    with pytest.raises(ValueError) as exc:
        compile_graph(build())
    assert needle in str(exc.value)


def _named(names: dict[str, str]) -> nx.Graph[str]:
    g: nx.Graph[str] = nx.path_graph(list(names))
    nx.set_node_attributes(g, names, "name")
    return g


def _graph_attr(**attrs: Any) -> nx.Graph[str]:
    g: nx.Graph[str] = nx.path_graph(["a", "b"])
    g.graph.update(attrs)
    return g


# -- reachable structures --------------------------------------------------------------------

@pytest.mark.parametrize("name", ["snake5", "star"])
def test_reachable_structures_are_the_verifiers_types_as_graphs(name: str) -> None:
    rs = compile_source(str(GRAMMARS / f"{name}.gg")).ruleset
    structures = reachable_structures(rs)
    target = target_graph(rs)
    assert structures and structures[0].number_of_nodes() == 2  # the seed comes first
    for s in structures:
        assert nx.is_tree(s) and all(isinstance(lab, str) for _, lab in s.nodes(data="label"))
        # Every structure RSGP builds is a piece of the target (the safety property).
        assert GraphMatcher(target, s).subgraph_is_monomorphic()
        assert s.graph["complete"] == (s.number_of_nodes() == target.number_of_nodes())
    complete = [s for s in structures if s.graph["complete"]]
    assert len(complete) == 1
    assert sorted(lab for _, lab in complete[0].nodes(data="label")) == sorted(rs.target.final_labels or ())
    # As many as the verifier counts, each once up to isomorphism (labels included).
    run = verify_run(ComponentTypes(rs), rs.target.size)
    assert len(structures) == run.findings[0].numbers["types"] - 1
    same = nx.algorithms.isomorphism.categorical_node_match("label", None)
    for i, s in enumerate(structures):
        assert not any(nx.is_isomorphic(s, t, node_match=same) for t in structures[i + 1:])


def test_more_modules_reach_more_structures_and_the_state_limit_is_an_error() -> None:
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    assert len(reachable_structures(rs, 7)) >= len(reachable_structures(rs, 5))
    with pytest.raises(GgcError) as exc:
        reachable_structures(rs, 7, max_states=10)
    assert [d.code for d in exc.value.diagnostics] == ["state-limit"]


def _targets(path: Path) -> list[str]:
    from ggc.dsl.lower import target_names
    from ggc.dsl.parser import parse_text

    return target_names(parse_text(path.read_text(encoding="utf-8"), str(path)))


def _same_graph(a: nx.Graph[str], b: nx.Graph[str]) -> bool:
    """Equal as graphs with attributes (nx.utils.graphs_equal also compares edge orientation
    through the adjacency order, which a graph does not promise)."""
    return (a.graph == b.graph and dict(a.nodes(data=True)) == dict(b.nodes(data=True))
            and {frozenset(e): d for *e, d in a.edges(data=True)} == {frozenset(e): d for *e, d in b.edges(data=True)})
