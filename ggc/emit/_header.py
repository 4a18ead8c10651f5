"""The one way every writer of :mod:`ggc.emit` names itself in what it writes: the ``format`` and
``generator`` keys that open a JSON output (docs/semantics.md §6), the comment banners of the
text formats, and the generator string both carry."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from ggc.version import __version__

__all__ = ["generator", "header", "header_lines", "comment"]

#: Comment syntax per style: (first line's opening, the other lines' opening, closing).
_COMMENT = {
    "#": ("# ", "# ", ""),
    "//": ("// ", "// ", ""),
    "/*": ("/* ", " * ", " */"),
    "<!--": ("<!-- ", "     ", " -->"),
}


def generator() -> str:
    """The program that wrote an output, as every output records it: ``ggc <version>``."""
    return f"ggc {__version__}"


def header(format: str, *, source: str | None = None, null_source: bool = False,
           with_generator: bool = True) -> dict[str, Any]:
    """The keys that open a JSON output, in order: ``format``, ``generator`` (unless
    ``with_generator`` is false) and ``source``, the input it was made from. Without a
    ``source`` the key is left out, or written as null with ``null_source`` (for the formats
    whose readers expect it)."""
    out: dict[str, Any] = {"format": format}
    if with_generator:
        out["generator"] = generator()
    if source is not None or null_source:
        out["source"] = source
    return out


def header_lines(fields: Mapping[str, Any]) -> list[str]:
    """``fields`` as the opening lines of a JSON object written one key a line (two spaces of
    indent, a comma after each: more keys follow)."""
    return [f"  {json.dumps(k)}: {json.dumps(v, ensure_ascii=False)}," for k, v in fields.items()]


def comment(lines: Sequence[str], style: str) -> list[str]:
    """``lines`` as a comment in ``style`` (``#``, ``//``, ``/*`` or ``<!--``): one output line
    each; a block comment opens on the first line and closes on the last."""
    first, rest, close = _COMMENT[style]
    out = [(first if i == 0 else rest) + line for i, line in enumerate(lines)]
    if out and close:
        out[-1] += close
    return out
