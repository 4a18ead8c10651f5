"""The .gg language: the core contract form, ports, parts, ranges, settings, several targets."""

from __future__ import annotations

import pytest

from ggc.diagnostics import GgcError
from ggc.dsl import ast
from ggc.dsl.lower import lower, select_target
from ggc.dsl.parser import grammar_text, parse_text
from ggc.pipeline import compile_text
from tests.conftest import ROOT

CONTRACT = """# comment
target snake5 {
    h -- s1 -- s2
    s2 -- s3 -- t      # more edges
}
"""


def tree_of(text: str, target: str | None = None):  # type: ignore[no-untyped-def]
    f = parse_text(text, "t.gg")
    return lower(f, select_target(f, target))


def test_contract_form_compiles() -> None:
    c = compile_text(CONTRACT, "snake5.gg")
    assert c.tree.nodes == ("h", "s1", "s2", "s3", "t")
    assert [(e.u, e.v) for e in c.tree.edges] == [("h", "s1"), ("s1", "s2"), ("s2", "s3"), ("s3", "t")]
    assert c.ruleset.target.name == "snake5"


def test_every_ast_node_has_a_span() -> None:
    f = parse_text("part leg(n = 2) {\n  s[1..n]\n}\ntarget t {\n  a.E -- b.W -- x:leg(3)\n  frr = 2\n}\n", "p.gg")
    seen = 0

    def walk(node: object) -> None:
        nonlocal seen
        if isinstance(node, tuple):
            for x in node:
                walk(x)
            return
        if not hasattr(node, "__dataclass_fields__"):
            return
        if hasattr(node, "span"):
            span = node.span  # type: ignore[attr-defined]
            assert span.file == "p.gg" and span.line >= 1 and span.column >= 1, node
            seen += 1
        for name in node.__dataclass_fields__:  # type: ignore[attr-defined]
            walk(getattr(node, name))

    walk(f)
    assert seen > 15


def test_spans_point_at_the_text() -> None:
    text = "target t {\n    alpha.E -- beta\n}\n"
    f = parse_text(text, "x.gg")
    target = f.definitions[0]
    assert isinstance(target, ast.Target)
    chain = target.body[0]
    assert isinstance(chain, ast.Chain)
    first = chain.elements[0]
    assert isinstance(first, ast.ModuleRef) and first.port is not None
    assert (first.name.span.line, first.name.span.column, first.name.span.end_column) == (2, 5, 10)
    assert (first.port.name.span.column, first.port.name.span.end_column) == (11, 12)
    assert (chain.span.line, chain.span.column, chain.span.end_column) == (2, 5, 20)


def test_semicolons_newlines_and_comments_are_equivalent() -> None:
    a = tree_of("target t { a -- b; b -- c ; c -- d }")
    b = tree_of("target t\n{\n\n  a -- b   # one\n\n  b--c\n  c  --  d\n\n}\n")
    assert a.nodes == b.nodes and [(e.u, e.v) for e in a.edges] == [(e.u, e.v) for e in b.edges]


def test_ports_are_attached_to_their_edge_ends() -> None:
    t = tree_of("target t { a.E -- b.W; b.N -- c }")
    assert [(e.u, e.port_u, e.v, e.port_v) for e in t.edges] == [("a", "E", "b", "W"), ("b", "N", "c", None)]


def test_parts_instantiate_with_fresh_names_and_attach_at_their_root() -> None:
    t = tree_of("part leg { hip -- knee -- foot }\ntarget t { body -- l:leg; body -- r:leg }")
    assert t.nodes == ("body", "l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot")
    assert ("body", "l_hip") in [(e.u, e.v) for e in t.edges]
    assert ("body", "r_hip") in [(e.u, e.v) for e in t.edges]


def test_nested_parts_and_parameters() -> None:
    text = "part seg(n = 2) { s[1..n] }\npart arm(k) { j -- x:seg(k) }\ntarget t { hub -- a:arm(3) }"
    t = tree_of(text)
    assert t.nodes == ("hub", "a_j", "a_x_s1", "a_x_s2", "a_x_s3")


def test_range_is_a_chain() -> None:
    t = tree_of("target t { h -- s[1..4] -- tail }")
    assert [(e.u, e.v) for e in t.edges] == [("h", "s1"), ("s1", "s2"), ("s2", "s3"), ("s3", "s4"), ("s4", "tail")]


def test_settings() -> None:
    t = tree_of("target t { a -- b -- c; frr = 2.5; modules = 7; start = c }")
    assert (t.settings.frr, t.settings.modules, t.settings.start) == (2.5, 7, "c")
    c = compile_text("target t { a -- b -- c; frr = 2.5; modules = 7; start = c }")
    assert c.ruleset.frr == 2.5 and c.ruleset.modules == 7 and c.ruleset.start == "c"
    assert all(r.weight == 2.5 for r in c.ruleset.forward_rules)


def test_several_targets_are_chosen_by_name() -> None:
    text = "target one { a -- b }\ntarget two { x -- y -- z }"
    assert tree_of(text, "two").nodes == ("x", "y", "z")
    with pytest.raises(GgcError) as exc:
        tree_of(text)
    assert exc.value.exit_code == 2 and exc.value.diagnostics[0].code == "target-ambiguous"
    with pytest.raises(GgcError) as exc:
        tree_of(text, "three")
    assert exc.value.diagnostics[0].code == "unknown-target"


def test_keywords_are_not_reserved_inside_bodies() -> None:
    t = tree_of("target t { target -- part }")
    assert t.nodes == ("target", "part")


def test_grammar_is_package_data() -> None:
    """The grammar is read from the installed package, not from a path next to the sources."""
    from importlib import resources

    shipped = resources.files("ggc.dsl").joinpath("ggc.lark").read_text(encoding="utf-8")
    assert grammar_text() == shipped and "target:" in shipped
    # Python 3.10 has no tomllib: the package-data line is checked as text.
    assert '"ggc.dsl" = ["*.lark"]' in (ROOT / "pyproject.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize("text", ["target t { a -- b", "target t a -- b }", "tar get t { }", "target t { a -- -- b }"])
def test_syntax_errors_are_located(text: str) -> None:
    with pytest.raises(GgcError) as exc:
        parse_text(text, "s.gg")
    d = exc.value.diagnostics[0]
    assert d.code == "syntax" and d.span is not None and d.span.file == "s.gg"
    assert "expected" in d.message or "never closed" in d.message
