"""A ``ggc verify`` report as JUnit XML (docs/verify.md): one ``<testsuite>`` per N with one
``<testcase>`` per property (a failure with its trace, an error when undecided), and one suite for
the claims for every N (a failure with its counterexample, a skip when not proved); each suite's
``<properties>`` say whether ports and geometry were checked. An input that
could not be verified is one suite whose one case is an ``<error>`` carrying the diagnostics;
``--all-targets`` puts every target's suites in one document.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import escape, quoteattr

from ggc.verify.report import Report
from ggc.verify.trace import render_state

__all__ = ["InputError", "convert", "convert_all"]


@dataclass(frozen=True, slots=True)
class InputError:
    """An input (a file, or one target of it) that could not be verified: its name, the first
    diagnostic's message and every diagnostic as rendered for a terminal."""

    name: str
    message: str
    text: str


def _value(value: object) -> str:
    """A property's value as JUnit writes it (booleans in lower case)."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def _suites(report: Report) -> tuple[list[str], int, int, int]:
    """The suites of one report, and its numbers of tests, failures and errors."""
    name = report.ruleset.target.name
    # Every suite records which readings of the target were checked.
    props = "    <properties>\n" + "".join(
        f'      <property name="{key}" value={quoteattr(_value(value))}/>\n'
        for key, value in report.checks.to_json().items() if value is not None) + "    </properties>\n"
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
                      f'failures="{nf}" errors="{ne}">\n' + props + "\n".join(cases) + "\n  </testsuite>")
    if report.all_n is not None:
        cases = []
        nf = 0
        for claim in report.all_n.claims:
            body = ""
            text = escape("\n".join(claim.details))
            if claim.verdict == "fail":
                nf += 1
                body = f"<failure message={quoteattr(claim.text)}>{text}</failure>"
            elif claim.verdict == "unproved":
                body = f"<skipped message={quoteattr(claim.text)}/>"
            elif claim.verdict == "warn":
                body = f"<system-out>{escape(claim.text)}\n{text}</system-out>"
            cases.append(f'    <testcase classname="ggc.verify.{escape(name)}.all_n" '
                         f'name="{claim.name}">{body}</testcase>')
        total += len(cases)
        fails += nf
        suites.append(f'  <testsuite name="{escape(name)} all N" tests="{len(cases)}" failures="{nf}" '
                      f'errors="0">\n' + props + "\n".join(cases) + "\n  </testsuite>")
    return suites, total, fails, errors


def _error_suite(err: InputError) -> str:
    return (f'  <testsuite name={quoteattr(err.name)} tests="1" failures="0" errors="1">\n'
            f'    <testcase classname={quoteattr("ggc.verify." + err.name)} name="input">'
            f'<error message={quoteattr(err.message)} type="input-error">{escape(err.text)}</error>'
            f'</testcase>\n  </testsuite>')


def convert_all(results: Sequence[Report | InputError]) -> str:
    """One JUnit XML document for several reports and input errors, in the order given."""
    suites: list[str] = []
    total = fails = errors = 0
    for res in results:
        if isinstance(res, InputError):
            suites.append(_error_suite(res))
            total += 1
            errors += 1
            continue
        s, t, f, e = _suites(res)
        suites.extend(s)
        total += t
        fails += f
        errors += e
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuites name="ggc verify" tests="{total}" '
            f'failures="{fails}" errors="{errors}">\n' + "\n".join(suites) + "\n</testsuites>\n")


def convert(report: Report | InputError) -> str:
    """The JUnit XML document of ``report`` (or of an input that could not be verified)."""
    return convert_all([report])
