"""A ``ggc verify`` report as JUnit XML (docs/verify.md): one ``<testsuite>`` per N with one
``<testcase>`` per property (a failure with its trace, an error when undecided), and one suite for
the ``--all-n`` claims.
"""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from ggc.verify.report import Report
from ggc.verify.trace import render_state

__all__ = ["convert"]


def convert(report: Report) -> str:
    """The JUnit XML document of ``report``."""
    name = report.ruleset.target.name
    suites = []
    total = fails = errors = 0
    for r in report.runs:
        cases = []
        nf = ne = 0
        for f in r.findings:
            body = ""
            text = "\n".join(f.details)
            if f.trace is not None:
                text += "\n" + "\n".join(s.text() for s in f.trace.steps)
                text += "\n" + "\n".join(render_state(report.types, f.trace.state))
            if f.verdict == "fail":
                nf += 1
                body = f"<failure message={quoteattr(f.figure)}>{escape(text.strip())}</failure>"
            elif f.verdict == "unknown":
                ne += 1
                body = f"<error message={quoteattr(f.figure)}/>"
            elif f.verdict == "warn":
                body = f"<system-out>{escape(f.figure + chr(10) + text.strip())}</system-out>"
            cases.append(f'    <testcase classname="ggc.verify.{escape(name)}.N{r.modules}" '
                         f'name="{f.name}">{body}</testcase>')
        total += len(r.findings)
        fails += nf
        errors += ne
        suites.append(f'  <testsuite name="{escape(name)} N={r.modules}" tests="{len(r.findings)}" '
                      f'failures="{nf}" errors="{ne}">\n' + "\n".join(cases) + "\n  </testsuite>")
    if report.all_n is not None:
        cases = []
        nf = 0
        for claim in report.all_n.claims:
            body = ""
            if claim.verdict == "fail":
                nf += 1
                body = f"<failure message={quoteattr(claim.text)}/>"
            elif claim.verdict == "unproved":
                body = f"<skipped message={quoteattr(claim.text)}/>"
            cases.append(f'    <testcase classname="ggc.verify.{escape(name)}.all_n" '
                         f'name="{claim.name}">{body}</testcase>')
        total += len(cases)
        fails += nf
        suites.append(f'  <testsuite name="{escape(name)} all N" tests="{len(cases)}" failures="{nf}" '
                      f'errors="0">\n' + "\n".join(cases) + "\n  </testsuite>")
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuites name="ggc verify" tests="{total}" '
            f'failures="{fails}" errors="{errors}">\n' + "\n".join(suites) + "\n</testsuites>\n")
