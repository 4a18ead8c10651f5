"""A ``ggc verify`` report as text (docs/verify.md): a line per N and per property, each failing
property's shortest trace and offending state, and the result line.

The text is written by :func:`ggc.verify.report.text_report`, which the pre-commit hook
(:mod:`ggc.verify.hook`, a part of ``ggc.verify``) prints as well; this module is the entry the
command line calls, in the shape every writer of :mod:`ggc.emit` shares.
"""

from __future__ import annotations

from ggc.verify.report import Report, text_report

__all__ = ["convert"]


def convert(report: Report, *, timing: bool = False) -> str:
    """The text of ``report``; with ``timing`` each N's line adds its seconds and states/s
    (the report is otherwise the same on every run)."""
    return text_report(report, timing)
