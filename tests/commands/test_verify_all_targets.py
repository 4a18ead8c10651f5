"""ggc verify --all-targets: every target of a file in one report that names each, the worst
status; and a JUnit report records an input error as <error>."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from ggc.commands.main import main

TWO = "target good { a -- b -- c }\ntarget also { p -- q }\n"
BROKEN = TWO + "target bad { x -- y -- x }\n"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_every_target_is_verified_and_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "two.gg"
    path.write_text(TWO)
    code, out, err = run(capsys, "verify", str(path), "--all-targets")
    assert (code, err) == (0, "")
    assert "target good (3 modules)" in out and "target also (2 modules)" in out
    assert out.endswith(f"all targets of {path} (2): good PASS, also PASS\n")
    for target in ("good", "also"):  # each part is the report of that target alone
        _, alone, _ = run(capsys, "verify", str(path), "--target", target)
        assert alone in out


def test_an_input_error_in_one_target_does_not_stop_the_others(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "broken.gg"
    path.write_text(BROKEN)
    code, out, err = run(capsys, "verify", str(path), "--all-targets")
    assert (code, err) == (1, "")
    assert "bad: input error\n" in out and "edge y -- x is given twice [duplicate-edge]" in out
    assert out.endswith("good PASS, also PASS, bad ERROR\n")
    code, out, _ = run(capsys, "verify", str(path), "--all-targets", "--format", "json")
    doc = json.loads(out)
    assert code == 1 and doc["format"] == "ggc-verify-targets/1" and doc["exit_code"] == 1
    assert [t["target"] for t in doc["targets"]] == ["good", "also", "bad"]
    assert doc["targets"][0]["report"]["verdict"] == "pass"
    assert doc["targets"][2]["error"] == "edge y -- x is given twice"


def test_the_worst_status_wins(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "two.gg"
    path.write_text(TWO)
    assert run(capsys, "verify", str(path), "--all-targets", "--forward-only")[0] == 1
    assert run(capsys, "verify", str(path), "--all-targets", "--modules", "3", "--max-states", "2")[0] == 3


def test_junit_has_every_targets_suites_and_an_error_for_the_broken_one(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "broken.gg"
    path.write_text(BROKEN)
    report = tmp_path / "r.xml"
    code, _, _ = run(capsys, "verify", str(path), "--all-targets", "--format", "junit", "-o", str(report))
    root = ET.fromstring(report.read_text())
    assert code == 1
    assert [s.get("name") for s in root] == ["good all N", "also all N", "bad"]
    error = root[2][0].find("error")
    assert error is not None and error.get("message") == "edge y -- x is given twice"
    assert root.get("errors") == "1" and root.get("failures") == "0" and root.get("tests") == "17"


@pytest.mark.parametrize("text, name", [
    ("target bad { x -- y -- x }\n", "edge y -- x is given twice"),
    ("target bad { x -- }\n", "unexpected"),
    ("\xff", "not UTF-8 text"),
])
def test_junit_records_an_input_error_as_error(text: str, name: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.gg"
    path.write_bytes(text.encode("latin-1"))
    report = tmp_path / "r.xml"
    code, out, err = run(capsys, "verify", str(path), "--format", "junit", "-o", str(report))
    assert code == 1 and out == "" and "error:" in err  # the diagnostics on stderr, as always
    root = ET.fromstring(report.read_text())
    assert (root.get("tests"), root.get("errors"), root.get("failures")) == ("1", "1", "0")
    error = root[0][0].find("error")
    assert error is not None and name in (error.get("message") or "")
    assert error.text is not None and str(path) in error.text


def test_usage_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "two.gg"
    path.write_text(TWO)
    assert run(capsys, "verify", str(path), "--all-targets", "--target", "good")[0] == 2
    assert run(capsys, "verify", str(path), "--all-targets", "--trace-dot", str(tmp_path))[0] == 2
    code, out, err = run(capsys, "verify", str(path))
    assert code == 2 and "choose one with --target NAME" in err
