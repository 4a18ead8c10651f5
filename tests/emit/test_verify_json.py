"""emit.verify_json: ggc-verify/1, valid against its schema, the header first."""

from __future__ import annotations

import json

import jsonschema

from ggc.emit import verify_json
from ggc.verify.report import FORMAT, JSON_SCHEMA
from tests.emit.verify_reports import star_reports


def test_both_reports_follow_the_schema_and_open_with_format_and_input() -> None:
    for report in star_reports():
        text = verify_json.convert(report)
        doc = json.loads(text)
        jsonschema.validate(doc, JSON_SCHEMA)
        assert list(doc)[:2] == ["format", "input"] and doc["format"] == FORMAT
        assert doc["input"] == "star.gg" and doc["verdict"] == report.verdict
        assert text.startswith('{\n  "format": "ggc-verify/1",\n')


def test_a_failing_property_carries_its_trace() -> None:
    _, failing = star_reports()
    props = {p["name"]: p for p in json.loads(verify_json.convert(failing))["runs"][0]["properties"]}
    assert props["completion"]["verdict"] == "fail" and props["completion"]["trace"]["steps"]
    assert props["safety"]["trace"] is None
