"""The offending states of a ``ggc verify`` report as Graphviz files (``--trace-dot``,
docs/verify.md): one file per failing or warning property that has a trace, the state drawn with
the trace that reaches it.
"""

from __future__ import annotations

from ggc.verify.report import Report
from ggc.verify.trace import state_dot

__all__ = ["convert"]


def convert(report: Report) -> dict[str, str]:
    """The DOT files of ``report`` by name, ``N<modules>-<property>.dot``; none when nothing
    failed or warned with a trace."""
    out: dict[str, str] = {}
    for r in report.runs:
        for f in r.findings:
            if f.trace is None or f.verdict not in ("fail", "warn"):
                continue
            title = f"{report.ruleset.target.name}, N = {r.modules}: {f.name} {f.verdict.upper()}: {f.figure}"
            out[f"N{r.modules}-{f.name}.dot"] = state_dot(report.types, f.trace.state, title, f.trace.steps)
    return out
