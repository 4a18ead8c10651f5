"""Fuzz the front end: any text either compiles or fails with a located ggc error — never a
crash. Texts come from the grammar itself (ggc.testing.gg_texts, on hypothesis.extra.lark.from_lark),
from grammatical texts with random damage, and from arbitrary characters."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggc.diagnostics import GgcError
from ggc.dsl.parser import _parser, parse_text
from ggc.pipeline import compile_text
from ggc.testing import gg_texts

GRAMMATICAL = gg_texts()


def outcome(text: str) -> str:
    try:
        compile_text(text, "fuzz.gg")
    except GgcError as exc:
        for d in exc.diagnostics:
            assert d.code and d.message
            if d.code not in ("target-ambiguous", "unknown-target"):
                assert d.span is not None and d.span.file == "fuzz.gg", d
                assert d.span.line >= 1 and d.span.column >= 1
        return "error"
    return "ok"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(GRAMMATICAL)
def test_grammatical_text(text: str) -> None:
    outcome(text)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(GRAMMATICAL, st.lists(st.tuples(st.integers(0, 10**6), st.sampled_from(
    ["", "-", "{", "}", ".", ";", "\n", "--", "[", "]", ":", "(", ")", "é", "\x00", "1..", "=", "#"])), max_size=4))
def test_damaged_text(text: str, edits: list[tuple[int, str]]) -> None:
    for pos, piece in edits:
        p = pos % (len(text) + 1)
        text = text[:p] + piece + text[p + 1:]
    outcome(text)


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.characters(codec="utf-8"), max_size=80))
def test_arbitrary_text(text: str) -> None:
    outcome(text)


def test_huge_range_is_refused_not_built() -> None:
    assert outcome("target t { s[1..99999999] }") == "error"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(GRAMMATICAL, gg_texts(_parser(simple_chains=False))))
def test_one_token_chains_build_the_same_ast(text: str) -> None:
    """The SIMPLE_CHAIN fast path and the element-by-element rule agree on every text: the
    same AST (spans included) or the same error."""
    def parse(simple: bool) -> object:
        try:
            return parse_text(text, "f.gg", simple_chains=simple)
        except GgcError as exc:
            return [(d.code, d.span) for d in exc.diagnostics]

    fast, general = parse(True), parse(False)
    if isinstance(fast, list) and isinstance(general, list):
        assert [c for c, _ in fast] == [c for c, _ in general]
    else:
        assert fast == general
