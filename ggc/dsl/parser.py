"""Parse .gg text into the located AST (:mod:`ggc.dsl.ast`).

Parsing is two passes, as lark recommends: lark builds its parse tree with positions
(``propagate_positions=True``), then :func:`_build` walks it into frozen AST nodes. Every lark
error becomes a located :class:`~ggc.diagnostics.GgcError` that says what was expected.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from importlib import resources

import lark
from lark import Lark, Token, Tree

from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.dsl import ast
from ggc.errorcodes import EMPTY_FILE, NUMBER_TOO_LARGE, SYNTAX

__all__ = ["parse_text", "grammar_text"]


def grammar_text() -> str:
    """The lark grammar of the .gg language (shipped as package data)."""
    return resources.files("ggc.dsl").joinpath("ggc.lark").read_text(encoding="utf-8")


@functools.lru_cache(maxsize=2)
def _parser(simple_chains: bool = True) -> Lark:
    """The LALR parser. ``simple_chains=False`` drops the one-token fast path for plain chains
    (the tests compare both: they must build the same AST for every text)."""
    text = grammar_text()
    if not simple_chains:
        text = text.replace("     | SIMPLE_CHAIN                         -> simple_chain\n", "")
    return Lark(
        text,
        parser="lalr",
        lexer="contextual",
        propagate_positions=True,
        maybe_placeholders=False,
    )


_SIMPLE_ELEMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\.([A-Za-z_][A-Za-z0-9_]*))?")


# How lark's terminal names read to a user.
_TERMINAL_WORDS = {
    "NAME": "a name",
    "INT": "a whole number",
    "SIGNED_NUMBER": "a number",
    "$END": "the end of the file",
}


def _describe_terminal(name: str) -> str:
    if name in _TERMINAL_WORDS:
        return _TERMINAL_WORDS[name]
    try:
        pattern = _parser().get_terminal(name).pattern
    except KeyError:
        return name
    if isinstance(pattern, lark.lexer.PatternStr):
        return f"'{pattern.value}'"
    return name.lower()


def _expected(names: Iterable[str]) -> str:
    described: set[str] = set()
    for n in names:
        if n == "_SEP":  # one terminal for both statement separators
            described |= {"';'", "a newline"}
        else:
            described.add(_describe_terminal(n))
    words = sorted(described, key=lambda w: (w.startswith("a "), w))
    if not words:
        return "something else"
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " or " + words[-1]


def _found(token: Token) -> str:
    if token.type == "$END":
        return "end of file"
    if token.type == "_SEP":
        return "end of line" if "\n" in token else "';'"
    return f"'{token}'"


def _syntax_error(exc: lark.exceptions.UnexpectedInput, text: str, path: str) -> GgcError:
    line = getattr(exc, "line", None)
    column = getattr(exc, "column", None)
    if not isinstance(line, int) or line < 1:
        # Unexpected end of input: point just past the last character.
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    assert isinstance(column, int)
    if isinstance(exc, lark.exceptions.UnexpectedCharacters):
        pos = exc.pos_in_stream if isinstance(exc.pos_in_stream, int) else -1
        char = text[pos] if 0 <= pos < len(text) else ""
        message = f"unexpected character {char!r}"
        allowed = exc.allowed or set()
        if allowed:
            message += f"; expected {_expected(allowed)}"
        span = Span(path, line, column, line, column + 1)
        hint = "names are [A-Za-z_][A-Za-z0-9_]*; edges are written 'a -- b'"
        return GgcError(Diagnostic(message, SYNTAX, span=span, hint=hint))
    if isinstance(exc, lark.exceptions.UnexpectedToken):
        token = exc.token
        expected = exc.expected or set()
        message = f"unexpected {_found(token)}; expected {_expected(expected)}"
        opened = _unclosed_brace(text)
        if token.type == "$END" and opened is not None:
            message = (f"unexpected end of file: the '{{' at line {opened[0]}, column {opened[1]} "
                       "is never closed")
            return GgcError(Diagnostic(message, SYNTAX, span=Span(path, line, column, line, column + 1),
                                       notes=(("the block opens here",
                                               Span(path, opened[0], opened[1], opened[0], opened[1] + 1)),),
                                       hint="add '}' at the end of the block"))
        width = max(len(str(token)), 1) if token.type not in ("$END", "_SEP") else 1
        span = Span(path, line, column, line, column + width)
        return GgcError(Diagnostic(message, SYNTAX, span=span))
    if isinstance(exc, lark.exceptions.UnexpectedEOF):
        message = f"unexpected end of file; expected {_expected([str(t) for t in exc.expected])}"
        return GgcError(Diagnostic(message, SYNTAX, span=Span(path, line, column, line, column + 1)))
    return GgcError(Diagnostic(str(exc).splitlines()[0], SYNTAX,
                               span=Span(path, line, column, line, column + 1)))


def _unclosed_brace(text: str) -> tuple[int, int] | None:
    """(line, column) of the last '{' that no '}' closes, ignoring comments."""
    stack: list[tuple[int, int]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        for col, ch in enumerate(line.split("#", 1)[0], start=1):
            if ch == "{":
                stack.append((number, col))
            elif ch == "}" and stack:
                stack.pop()
    return stack[-1] if stack else None


def parse_text(text: str, path: str = "<string>", *, simple_chains: bool = True) -> ast.File:
    """Parse .gg source text.

    Raises
    ------
    GgcError
        ``empty-file`` when the text holds no definition, ``syntax`` for malformed text.
    """
    try:
        tree = _parser(simple_chains).parse(text)
    except lark.exceptions.UnexpectedInput as exc:
        raise _syntax_error(exc, text, path) from None
    builder = _Builder(path)
    result = builder.file(tree)
    if not result.definitions:
        raise GgcError(
            Diagnostic("the file defines no target", EMPTY_FILE,
                       span=Span(path, 1, 1, 1, 1),
                       hint="write a target, e.g. 'target snake { a -- b -- c }'")
        )
    return result


#: Whole numbers in a .gg file have at most this many digits: a count above 10^18 could never
#: be built, and Python refuses to convert much longer ones anyway.
MAX_DIGITS = 18


class _Builder:
    """Walks lark's parse tree into AST nodes (the second pass)."""

    __slots__ = ("path",)

    def __init__(self, path: str) -> None:
        self.path = path

    def span(self, node: Tree[Token] | Token) -> Span:
        if isinstance(node, Token):
            return Span(self.path, node.line or 1, node.column or 1,
                        node.end_line or node.line or 1, node.end_column or node.column or 1)
        meta = node.meta
        if getattr(meta, "empty", True):
            return Span(self.path, 1, 1, 1, 1)
        return Span(self.path, meta.line, meta.column, meta.end_line, meta.end_column)

    def integer(self, token: Token) -> int:
        """A whole number, or a located error when it has more than :data:`MAX_DIGITS` digits."""
        text = str(token)
        if len(text.lstrip("+-")) > MAX_DIGITS:
            raise GgcError(Diagnostic(f"number with {len(text.lstrip('+-')):,} digits; ggc reads whole "
                                      f"numbers of at most {MAX_DIGITS} digits", NUMBER_TOO_LARGE,
                                      span=self.span(token)))
        return int(text)

    def name(self, token: Token) -> ast.Name:
        return ast.Name(str(token), Span(self.path, token.line or 1, token.column or 1,
                                         token.end_line or 1, token.end_column or 1))

    def file(self, tree: Tree[Token]) -> ast.File:
        defs: list[ast.Definition] = []
        for child in tree.children:
            assert isinstance(child, Tree)
            if child.data == "target":
                defs.append(self.target(child))
            else:
                defs.append(self.part(child))
        return ast.File(self.path, tuple(defs), self.span(tree))

    def target(self, tree: Tree[Token]) -> ast.Target:
        name_tok, body = tree.children
        assert isinstance(name_tok, Token) and isinstance(body, Tree)
        return ast.Target(self.name(name_tok), self.body(body), self.span(tree))

    def part(self, tree: Tree[Token]) -> ast.Part:
        name_tok = tree.children[0]
        assert isinstance(name_tok, Token)
        params: tuple[ast.Param, ...] = ()
        body = tree.children[-1]
        if len(tree.children) == 3:
            ptree = tree.children[1]
            assert isinstance(ptree, Tree)
            params = tuple(self.param(p) for p in ptree.children if isinstance(p, Tree))
        assert isinstance(body, Tree)
        return ast.Part(self.name(name_tok), params, self.body(body), self.span(tree))

    def param(self, tree: Tree[Token]) -> ast.Param:
        name_tok = tree.children[0]
        assert isinstance(name_tok, Token)
        default_tok = tree.children[1] if len(tree.children) > 1 else None
        default = self.integer(default_tok) if isinstance(default_tok, Token) else None
        return ast.Param(self.name(name_tok), default, self.span(tree))

    def body(self, tree: Tree[Token]) -> tuple[ast.Statement, ...]:
        out: list[ast.Statement] = []
        chain = self.chain
        simple = self.simple_chain
        for child in tree.children:
            assert isinstance(child, Tree)
            if child.data == "chain":
                out.append(chain(child))
            elif child.data == "simple_chain":
                tok = child.children[0]
                assert isinstance(tok, Token)
                out.append(simple(tok))
            else:
                out.append(self.setting(child))
        return tuple(out)

    def simple_chain(self, tok: Token) -> ast.Chain:
        """Split a SIMPLE_CHAIN token (one line: names, ports, '--') into the chain the
        general rule builds, with the same spans."""
        path, line = self.path, tok.line or 1
        base = (tok.column or 1)
        elements: list[ast.Element] = []
        for m in _SIMPLE_ELEMENT.finditer(str(tok)):
            start = base + m.start()
            name_span = Span(path, line, start, line, start + len(m.group(1)))
            name = ast.Name(m.group(1), name_span)
            if m.group(2) is None:
                elements.append(ast.ModuleRef(name, None, name_span))
                continue
            end = base + m.end()
            port_span = Span(path, line, start + len(m.group(1)), line, end)
            port = ast.Port(ast.Name(m.group(2), Span(path, line, end - len(m.group(2)), line, end)),
                            port_span)
            elements.append(ast.ModuleRef(name, port, Span(path, line, start, line, end)))
        return ast.Chain(tuple(elements), self.span(tok))

    def setting(self, tree: Tree[Token]) -> ast.Setting:
        key_tok, value_tree = tree.children
        assert isinstance(key_tok, Token) and isinstance(value_tree, Tree)
        raw = value_tree.children[0]
        assert isinstance(raw, Token)
        value: float | int | ast.Name
        if value_tree.data == "number":
            text = str(raw)
            value = self.integer(raw) if text.lstrip("+-").isdigit() else float(text)
        else:
            value = self.name(raw)
        return ast.Setting(self.name(key_tok), value, self.span(raw), self.span(tree))

    def chain(self, tree: Tree[Token]) -> ast.Chain:
        elements: list[ast.Element] = []
        for e in tree.children:
            if isinstance(e, Token):  # a plain module name, inlined by the grammar
                span = self.span(e)
                elements.append(ast.ModuleRef(ast.Name(str(e), span), None, span))
            else:
                elements.append(self.element(e))
        return ast.Chain(tuple(elements), self.span(tree))

    def port(self, children: list[Tree[Token] | Token]) -> ast.Port | None:
        last = children[-1] if children else None
        if isinstance(last, Tree) and last.data == "port":
            tok = last.children[0]
            assert isinstance(tok, Token)
            return ast.Port(self.name(tok), self.span(last))
        return None

    def bound(self, tree: Tree[Token]) -> ast.Bound:
        tok = tree.children[0]
        assert isinstance(tok, Token)
        if tree.data == "int_bound":
            return ast.Bound(self.integer(tok), self.span(tok))
        return ast.Bound(self.name(tok), self.span(tok))

    def element(self, tree: Tree[Token]) -> ast.Element:
        children = tree.children
        port = self.port(children)
        span = self.span(tree)
        if tree.data == "module":
            tok = children[0]
            assert isinstance(tok, Token)
            return ast.ModuleRef(self.name(tok), port, span)
        if tree.data == "range":
            stem, low, high = children[0], children[1], children[2]
            assert isinstance(stem, Token) and isinstance(low, Tree) and isinstance(high, Tree)
            return ast.RangeRef(self.name(stem), self.bound(low), self.bound(high), port, span)
        inst, part = children[0], children[1]
        assert isinstance(inst, Token) and isinstance(part, Token)
        args: tuple[ast.Bound, ...] = ()
        if len(children) > 2 and isinstance(children[2], Tree) and children[2].data == "args":
            args = tuple(self.bound(b) for b in children[2].children if isinstance(b, Tree))
        return ast.InstanceRef(self.name(inst), self.name(part), args, port, span)
