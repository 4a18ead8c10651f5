"""Located diagnostics: the one way ggc tells a user what is wrong with their input.

A :class:`Diagnostic` is data (where, what, a stable kebab-case code, optional notes); it is
rendered as ``file:line:col: error: message [code]`` followed by the source line and a caret.
:class:`GgcError` carries one or more diagnostics and is raised for anything the *user* caused.
:class:`UsageError` is the one a command line causes. Anything else that escapes is ours: the command
layer reports it as an internal error, asking for a bug report. The codes and the exit statuses
they lead to are registered in :mod:`ggc.errorcodes`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ggc.errorcodes import USAGE, exit_status

__all__ = ["Span", "Diagnostic", "GgcError", "UsageError", "SourceFile", "render", "render_error",
           "BUG_REPORT_URL"]

BUG_REPORT_URL = "https://github.com/ggc-robotics/ggc/issues"


@dataclass(frozen=True, slots=True)
class Span:
    """A source range: 1-based line and column, end column exclusive (lark's convention)."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    def to_json(self) -> list[int]:
        """The compact form written into rules.json provenance: ``[line, col, end_line, end_col]``."""
        return [self.line, self.column, self.end_line, self.end_column]


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One finding about the user's input."""

    message: str
    code: str
    span: Span | None = None
    #: For a file that has no location (missing file, bad encoding): the path to name.
    path: str | None = None
    severity: str = "error"
    #: Secondary messages, each optionally located (e.g. "the other use is here").
    notes: tuple[tuple[str, Span | None], ...] = field(default_factory=tuple)
    #: A line of advice on how to fix it.
    hint: str | None = None


class SourceFile:
    """The text of an input file, kept so that diagnostics can quote the offending line."""

    __slots__ = ("path", "text", "_lines")

    def __init__(self, path: str, text: str) -> None:
        self.path = path
        self.text = text
        self._lines: list[str] | None = None

    def line(self, number: int) -> str | None:
        if self._lines is None:
            self._lines = self.text.splitlines()
        if 1 <= number <= len(self._lines):
            return self._lines[number - 1]
        return None


class GgcError(Exception):
    """Raised for input the user can fix. Carries every diagnostic found, in source order; the
    exit status is decided from their codes (:attr:`exit_code`, :func:`ggc.errorcodes.exit_status`).
    """

    def __init__(self, diagnostics: Diagnostic | list[Diagnostic],
                 source: SourceFile | None = None) -> None:
        diags = [diagnostics] if isinstance(diagnostics, Diagnostic) else list(diagnostics)
        if not diags:
            raise ValueError("GgcError needs at least one diagnostic")
        super().__init__(diags[0].message)
        self.diagnostics = diags
        #: The text to quote from, when the caller could not have it (an undecodable file).
        self.source = source

    @property
    def exit_code(self) -> int:
        """The exit status a command ends with on this error (decided by the codes' registry)."""
        return exit_status(d.code for d in self.diagnostics)

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled whole (it crosses from --jobs worker processes to the command): the default
        # would call the class again with the message alone.
        return (_rebuild_error, (type(self), self.args, self.__dict__))


def _rebuild_error(cls: type[GgcError], args: tuple[Any, ...], state: dict[str, Any]) -> GgcError:
    err = cls.__new__(cls)
    Exception.__init__(err, *args)
    err.__dict__.update(state)
    return err


class UsageError(GgcError):
    """The command line is wrong (exit 2). The message says what to do instead; it is rendered
    ``ggc: error: MESSAGE [usage]``."""

    def __init__(self, message: str) -> None:
        super().__init__(Diagnostic(message, USAGE))


def _location(span: Span | None, path: str | None) -> str:
    if span is not None:
        return str(span)
    return path or "ggc"


def _quote(source: SourceFile | None, span: Span | None) -> list[str]:
    if source is None or span is None or span.file != source.path:
        return []
    text = source.line(span.line)
    if text is None:
        return []
    text = text.expandtabs(1)  # one column per character, so the caret lines up
    start = max(span.column - 1, 0)
    if span.end_line == span.line:
        width = max(span.end_column - span.column, 1)
    else:
        width = max(len(text) - start, 1)
    return ["    " + text, "    " + " " * start + "^" + "~" * (width - 1)]


def render(diagnostic: Diagnostic, source: SourceFile | None = None) -> str:
    """Render a diagnostic as compilers do: location, severity, message, code, quoted source."""
    lines = [
        f"{_location(diagnostic.span, diagnostic.path)}: {diagnostic.severity}: "
        f"{diagnostic.message} [{diagnostic.code}]"
    ]
    lines += _quote(source, diagnostic.span)
    for note, span in diagnostic.notes:
        lines.append(f"{_location(span, diagnostic.path) if span else diagnostic.path or 'ggc'}: note: {note}")
        lines += _quote(source, span)
    if diagnostic.hint:
        lines.append(f"    hint: {diagnostic.hint}")
    return "\n".join(lines)



def render_error(error: GgcError, sources: Mapping[str, SourceFile]) -> str:
    """Every diagnostic of ``error``, rendered, one after the other (no final newline). Each
    quotes its line from ``sources`` (the files read, by path) or from the error's own source."""
    out = []
    for d in error.diagnostics:
        src = None
        if d.span is not None:
            src = sources.get(d.span.file)
            if src is None and error.source is not None and error.source.path == d.span.file:
                src = error.source
        out.append(render(d, src))
    return "\n".join(out)
