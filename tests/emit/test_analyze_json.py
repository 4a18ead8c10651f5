"""emit.analyze_json: ggc-analyze/1, keys in order, infinite times null."""

from __future__ import annotations

import json

from ggc.analyze.report import FORMAT
from ggc.emit import analyze_json
from tests.emit.analyze_reports import incomplete_report, snake_report


def test_the_document_opens_with_format_and_input_and_holds_the_analysis() -> None:
    report = snake_report()
    text = analyze_json.convert(report)
    assert text.startswith(f'{{\n "format": "{FORMAT}",\n "input": "snake5.gg",\n')
    doc = json.loads(text)
    assert list(doc) == ["format", "input", "target", "rules", "modules", "semantics", "time_unit",
                         "states", "frr", "transitions", "expected_time", "std",
                         "completion_probability", "applications", "curve", "solver"]
    assert doc["expected_time"] == report.analysis.expected and len(doc["curve"]["time"]) == 11
    assert "seconds" in json.loads(analyze_json.convert(snake_report(timing=True)))


def test_a_table_is_listed_and_infinite_times_are_null() -> None:
    assert json.loads(analyze_json.convert(snake_report(scan=((1, 10.0),))))["scan"] == [[1, 10.0]]
    doc = json.loads(analyze_json.convert(incomplete_report()))
    assert doc["expected_time"] is None and doc["applications"]["construct"] is None
    assert doc["optimise"] == {"range": [1, 2], "integer_frr": None, "integer_time": None,
                               "real_frr": None, "real_time": None, "scan": [[1, None], [2, None]]}
