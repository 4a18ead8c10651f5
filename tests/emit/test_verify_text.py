"""emit.verify_text: the text report, with and without timings."""

from __future__ import annotations

from ggc.emit import verify_text
from tests.emit.verify_reports import star_reports


def test_the_text_names_the_input_every_property_and_the_result() -> None:
    passing, failing = star_reports()
    text = verify_text.convert(passing)
    assert text.startswith("ggc verify star.gg: target star (9 modules), ")
    assert text.endswith("result: PASS (every property holds for N = 9)\n")
    assert text.count("\n  PASS ") == 6
    bad = verify_text.convert(failing)
    assert "FAIL    completion" in bad and "offending state:" in bad
    assert bad.endswith("result: FAIL\n")


def test_timing_adds_seconds_to_each_run_line_only() -> None:
    passing, _ = star_reports()
    plain, timed = verify_text.convert(passing), verify_text.convert(passing, timing=True)
    assert "states/s" in timed and "states/s" not in plain
    assert len(plain.splitlines()) == len(timed.splitlines())
