"""The layout problem of a target, and the source spans the target keeps for it: a target
compiled from a .gg file gives located diagnostics on its own; one read from a rules.json has
no spans and is the same target."""

from __future__ import annotations

import dataclasses

import pytest

from ggc.dsl.lower import TargetTree
from ggc.dsl.parser import parse_text
from ggc.emit import rules_json
from ggc.inputs import read_source
from ggc.layout import problem_from_target
from ggc.pipeline import compile_source
from ggc.rules.serial import from_json
from tests.conftest import GRAMMARS

GG = sorted(GRAMMARS.glob("*.gg"))


def _targets() -> list[tuple[str, str]]:
    from ggc.dsl.lower import target_names

    out = []
    for path in GG:
        file = parse_text(read_source(str(path)).text, str(path))
        out.extend((str(path), name) for name in target_names(file))
    return out


TARGETS = _targets()


@pytest.mark.parametrize(("path", "name"), TARGETS, ids=[n for _, n in TARGETS])
def test_target_keeps_the_spans_of_its_source(path: str, name: str) -> None:
    compiled = compile_source(path, target=name)
    tree: TargetTree = compiled.tree
    t = compiled.ruleset.target
    assert t.span == tree.span and t.node_spans == tree.node_spans
    assert t.edge_spans == tuple(e.span for e in tree.edges)
    lines = compiled.source.text.splitlines()
    if not t.edge_ports:
        assert t.port_spans == ()
    assert len(t.port_spans) == len(t.edge_ports)
    for ports, spans in zip(t.edge_ports, t.port_spans):
        for port, span in zip(ports, spans):
            if port is None:
                assert span is None
            else:
                assert span is not None
                assert lines[span.line - 1][span.column - 1:span.end_column - 1] == "." + port


@pytest.mark.parametrize(("path", "name"), TARGETS, ids=[n for _, n in TARGETS])
def test_spans_are_not_part_of_the_target(path: str, name: str) -> None:
    rs = compile_source(path, target=name).ruleset
    read = from_json(rules_json.convert(rs, source=path), "rules.json")
    t = read.target
    assert (t.span, t.node_spans, t.edge_spans, t.port_spans) == (None, (), (), ())
    assert t == rs.target and hash(t) == hash(rs.target) and read == rs
    # Nor of rules.json: the file is the same with the spans dropped.
    bare = dataclasses.replace(rs, target=t)
    assert rules_json.convert(bare, source=path) == rules_json.convert(rs, source=path)


@pytest.mark.parametrize(("path", "name"), TARGETS, ids=[n for _, n in TARGETS])
def test_problem_from_target_is_located(path: str, name: str) -> None:
    compiled = compile_source(path, target=name)
    tree = compiled.tree
    p = problem_from_target(compiled.ruleset.target)
    assert (p.source, p.target_span, p.node_spans) == (path, tree.span, tree.node_spans)
    assert p.edge_spans == tuple(e.span for e in tree.edges)
    # Each port annotation is located at the edge that carries it, u's end before v's.
    assert [(a.value, a.span) for a in p.annotations] == [
        (port, e.span) for e in tree.edges for port in (e.port_u, e.port_v) if port is not None]
    # Read back from a rules.json: the same problem without locations.
    read = from_json(rules_json.convert(compiled.ruleset, source=path), "rules.json")
    q = problem_from_target(read.target, source="rules.json")
    assert (q.names, q.edges, q.source, q.target_span, q.node_spans, q.edge_spans) == \
        (p.names, p.edges, "rules.json", None, (), ())
    assert [dataclasses.replace(a, span=None) for a in p.annotations] == list(q.annotations)
