"""The hostile-input suite (tests/hostile/cases.py): every case ends in a documented outcome —
success, a clear diagnostic, or a verdict of ggc verify — within the time and memory bounds of
tests/hostile/runner.py; never an internal error, a traceback, a hang or a kill. The default
tier runs a fixed sample of the cases, the slow tier all of them and checks docs/hostile.md's
table against what they ended in."""

from __future__ import annotations

import pytest

from tests.hostile.cases import all_cases
from tests.hostile.runner import ACCEPTABLE, Outcome, run
from tests.hostile.table import documented, table

#: The default tier runs every SAMPLE-th case of each class (a fixed sample that reaches
#: every class, however many cases a new option adds to another).
SAMPLE = 16


def _failures(outcomes: list[Outcome]) -> str:
    return "\n".join(f"{o.kind}: {o.case.ident} (exit {o.status}, {o.seconds:.1f} s): "
                     f"{o.stderr.strip()[-300:]}" for o in outcomes if not o.ok)


def test_the_sample_ends_acceptably() -> None:
    cases = all_cases()
    classes = dict.fromkeys(c.klass for c in cases)
    sample = [c for k in classes for c in [c for c in cases if c.klass == k][::SAMPLE]]
    assert {c.klass for c in sample} == set(classes)
    outcomes = list(run(sample))
    assert all(o.ok for o in outcomes), _failures(outcomes)


@pytest.mark.slow
def test_every_case_ends_acceptably_and_the_table_is_current() -> None:
    outcomes = list(run(all_cases()))
    assert all(o.ok for o in outcomes), _failures(outcomes)
    assert table(outcomes) == documented(), (
        "docs/hostile.md's table is out of date: run python -m tests.hostile --write")


def test_the_outcomes_are_told_apart() -> None:
    # The classification is what the suite relies on: check it on made-up outcomes.
    from tests.hostile.cases import Case

    def kind(status: int | None, err: str, out: str = "", argv: tuple[str, ...] = ("compile",)) -> str:
        return Outcome(Case("k", "n", argv), status, out, err, 0.0, 0).kind

    assert kind(0, "") == "success"
    assert kind(1, "in.gg:1:17: error: unexpected '}' [syntax]\n") == "located error"
    assert kind(1, "/dev/full: error: cannot write [output-unwritable]\n") == "error naming a file"
    assert kind(2, "usage: ggc …\nggc simulate: error: argument --trials [usage]\n") == "usage error"
    assert kind(1, "", "result: FAIL", ("verify",)) == "verify: fails"
    assert kind(3, "", "", ("verify",)) == "verify: undecided"
    assert kind(3, "") == "unclear error"
    assert kind(70, "ggc: internal error: this is a bug\n") == "internal error"
    assert kind(1, "Traceback (most recent call last):\n") == "traceback"
    assert kind(None, "") == "time bound"
    assert kind(-9, "") == "killed"
    assert kind(1, "something went wrong\n") == "unclear error"
    assert set(ACCEPTABLE).isdisjoint({"internal error", "traceback", "time bound", "killed"})
