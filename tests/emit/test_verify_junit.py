"""emit.verify_junit: one suite per N, one case per property, failures where they fail."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ggc.emit import verify_junit
from tests.emit.verify_reports import star_reports


def test_cases_and_failures_match_the_report() -> None:
    for report in star_reports():
        root = ET.fromstring(verify_junit.convert(report))
        cases = root.findall("./testsuite/testcase")
        assert [c.get("name") for c in cases] == [f.name for f in report.runs[0].findings]
        failed = [c.get("name") for c in cases if c.find("failure") is not None]
        assert failed == [f.name for f in report.runs[0].findings if f.verdict == "fail"]
        assert root.get("failures") == str(len(failed))
