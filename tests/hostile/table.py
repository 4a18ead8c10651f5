"""The hostile-input suite's table: per class of case, how many cases ended in each outcome.
docs/hostile.md carries it between two markers; the slow tier checks that it is current."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from tests.hostile.runner import ACCEPTABLE, BAD, Outcome

DOC = Path(__file__).resolve().parent.parent.parent / "docs" / "hostile.md"
BEGIN = "<!-- hostile-table: begin (python -m tests.hostile --write) -->"
END = "<!-- hostile-table: end -->"


def table(outcomes: Sequence[Outcome]) -> str:
    """The Markdown table: one row per class (in the order cases are generated), one column per
    outcome that occurred (acceptable ones first), and the totals."""
    classes = list(dict.fromkeys(o.case.klass for o in outcomes))
    counts = Counter((o.case.klass, o.kind) for o in outcomes)
    kinds = [k for k in (*ACCEPTABLE, *BAD) if any(counts[c, k] for c in classes)]
    head = ["class", "cases", *kinds]
    rows = [head, ["---"] * len(head)]
    for c in classes:
        n = sum(counts[c, k] for k in kinds)
        rows.append([c, str(n), *(str(counts[c, k]) if counts[c, k] else "·" for k in kinds)])
    rows.append(["**all**", f"**{len(outcomes)}**",
                 *(f"**{sum(counts[c, k] for c in classes)}**" for k in kinds)])
    return "\n".join("| " + " | ".join(r) + " |" for r in rows) + "\n"


def documented() -> str:
    """The table as docs/hostile.md has it."""
    text = DOC.read_text(encoding="utf-8")
    return text[text.index(BEGIN) + len(BEGIN):text.index(END)].strip("\n") + "\n"


def write(outcomes: Sequence[Outcome]) -> None:
    """Put the table of ``outcomes`` into docs/hostile.md."""
    text = DOC.read_text(encoding="utf-8")
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    DOC.write_text(text[:start] + "\n" + table(outcomes) + text[end:], encoding="utf-8")
