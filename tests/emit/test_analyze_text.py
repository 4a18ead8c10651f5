"""emit.analyze_text: the text report of ggc analyze, line by line."""

from __future__ import annotations

from ggc.analyze.optimise import FrrOptimum
from ggc.emit import analyze_text
from tests.emit.analyze_reports import incomplete_report, snake_report


def test_the_report_names_input_chain_time_and_applications() -> None:
    report = snake_report()
    lines = analyze_text.convert(report).splitlines()
    assert lines[0] == "ggc analyze snake5.gg: target snake5 (5 modules), " \
                       f"{len(report.ruleset.rules)} rules, semantics thesis, N = 6"
    assert lines[1].startswith(f"chain: {report.states:,} states, ")
    assert lines[2].startswith("FRR 3: expected time ") and " frames, std " in lines[2]
    assert lines[3].startswith("P(complete within t): 50% by ")
    assert lines[4].startswith("expected applications: construct ")
    assert len(lines) == 5
    assert analyze_text.convert(snake_report(timing=True)).splitlines()[5].startswith("seconds: ")


def test_a_table_or_an_optimum_comes_before_the_chain() -> None:
    table = analyze_text.convert(snake_report(scan=((1, 10.0), (2, 20.0)))).splitlines()
    assert table[1:4] == ["FRR   expected time (frames)", "  1   10", "  2   20"]
    best = FrrOptimum(2, 20.0, 2.25, 19.5, ((1, 10.0), (2, 20.0)))
    opt = analyze_text.convert(snake_report(optimum=best, optimise_range=(1, 2))).splitlines()
    assert opt[1:3] == ["optimal FRR (integer, 1..2): 2  expected time 20 frames",
                        "optimal FRR (real):    2.2500  expected time 19.5 frames"]


def test_infinite_times_read_inf() -> None:
    lines = analyze_text.convert(incomplete_report()).splitlines()
    assert lines[1] == "optimal FRR: none in 1..2: completion is not certain at any"
    assert lines[3] == "FRR 3: expected time inf, std inf; completes with probability 0.5"
