"""The ggc verify command line: exit codes, the state limit, report formats, trace files."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import pytest

from ggc.commands.main import main
from ggc.verify.report import JSON_SCHEMA

ROOT = Path(__file__).resolve().parents[2]
HEXAPOD = str(ROOT / "grammars" / "hexapod.gg")
STAR = str(ROOT / "grammars" / "star.gg")


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_hexapod_passes_for_every_n(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "verify", HEXAPOD)
    assert code == 0
    assert out.endswith("result: PASS (for every N \u2265 23)\n")
    assert out.count("\n  PROVED ") == 8 and "states" not in out
    assert err == ""
    assert run(capsys, "verify", HEXAPOD, "--all-n")[1] == out  # --all-n is the default


def test_hexapod_passes_at_one_n_and_prints_the_state_count(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "verify", HEXAPOD, "--modules", "23")
    assert code == 0
    assert "2,445 states" in out
    assert out.count("\n  PASS ") == 6
    assert out.endswith("result: PASS (every property holds for N = 23)\n")


def test_forward_only_hexapod_fails_completion_with_a_trace(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "verify", HEXAPOD, "--forward-only")
    assert code == 1
    assert "FAIL    completion" in out
    assert "shortest trace from all-free (12 steps)" in out
    assert "r1 [construct] A   A =>" in out


def test_a_forward_only_rules_json_from_compile_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "fwd.json"
    assert main(["compile", STAR, "--forward-only", "-o", str(rules), "-q"]) == 0
    code, out, _ = run(capsys, "verify", str(rules))
    assert code == 1 and "FAIL    completion" in out
    full = tmp_path / "rsgp.json"
    assert main(["compile", STAR, "-o", str(full), "-q"]) == 0
    assert run(capsys, "verify", str(full))[0] == 0


def test_the_state_limit_exits_3_and_says_how_to_go_further(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "verify", HEXAPOD, "--modules", "23", "--max-states", "100")
    assert code == 3
    assert "state limit 100 reached" in out and "--max-states" in out
    assert "UNKNOWN completion" in out


def test_a_failure_found_within_the_limit_is_still_a_failure(capsys: pytest.CaptureFixture[str]) -> None:
    # Forward-only: the first transition already cannot be undone, whatever the limit.
    code, out, _ = run(capsys, "verify", HEXAPOD, "--forward-only", "--max-states", "50")
    assert code == 1 and "FAIL    single-irreversible" in out


@pytest.mark.parametrize("argv,needle", [
    (["verify", HEXAPOD, "--modules", "0"], "[usage]"),
    (["verify", HEXAPOD, "--modules", "5..3"], "[usage]"),
    (["verify", HEXAPOD, "--modules", "x"], "[usage]"),
    (["verify", HEXAPOD, "--max-states", "0"], "[usage]"),
    (["verify", HEXAPOD, "--format", "xml"], "[usage]"),
])
def test_usage_errors_exit_2_without_a_traceback(capsys: pytest.CaptureFixture[str], argv: list[str],
                                                            needle: str) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert needle in err
    assert "Traceback" not in err + out


def test_input_errors_exit_1_as_in_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "verify", "no/such/file.gg")
    assert code == 1 and "[file-not-found]" in err and out == ""
    assert "Traceback" not in err


def test_a_malformed_rules_json_is_located(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "ggc-rules/1", "target": {"name": "t", "nodes": ["a", "b"], '
                   '"edges": [["a", "b"]]}, "rules": [{"id": 1, "kind": "construct", "lhs": ["A"]}]}')
    code, _, err = run(capsys, "verify", str(bad))
    assert code == 1
    assert f"{bad}:1:" in err and "error:" in err


def test_json_report_follows_its_schema(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, want in ((["verify", HEXAPOD, "--format", "json", "--all-n"], 0),
                       (["verify", STAR, "--forward-only", "--format", "json", "--modules", "9..10"], 1),
                       (["verify", HEXAPOD, "--format", "json", "--modules", "23", "--max-states", "100"], 3),
                       (["verify", HEXAPOD, "--format", "json"], 0)):
        code, out, _ = run(capsys, *argv)
        assert code == want
        doc = json.loads(out)
        jsonschema.validate(doc, JSON_SCHEMA)
        assert doc["exit_code"] == want
    doc = json.loads(run(capsys, "verify", STAR, "--forward-only", "--format", "json")[1])
    completion = doc["runs"][0]["properties"][1]
    assert completion["name"] == "completion" and completion["verdict"] == "fail"
    assert completion["trace"]["steps"][0]["kind"] == "construct"


def test_junit_report_has_one_case_per_property(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "verify", STAR, "--forward-only", "--format", "junit", "--all-n")
    assert code == 1
    root = ET.fromstring(out)
    suites = root.findall("testsuite")
    assert len(suites) == 2
    cases = suites[0].findall("testcase")
    assert [c.get("name") for c in cases] == ["safety", "completion", "stability", "single-irreversible",
                                              "reversibility", "lint"]
    assert cases[1].find("failure") is not None and cases[0].find("failure") is None
    assert int(root.get("failures") or 0) >= 3


def test_reports_are_deterministic(capsys: pytest.CaptureFixture[str]) -> None:
    first = run(capsys, "verify", STAR, "--forward-only", "--format", "json", "--all-n")[1]
    second = run(capsys, "verify", STAR, "--forward-only", "--format", "json", "--all-n")[1]
    assert first == second


def test_trace_dot_writes_the_offending_states(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "traces"
    code, _, _ = run(capsys, "verify", STAR, "--forward-only", "--trace-dot", str(out_dir))
    assert code == 1
    files = sorted(os.listdir(out_dir))
    assert "N9-completion.dot" in files
    text = (out_dir / "N9-completion.dot").read_text()
    assert text.startswith("graph state {") and "--" in text


def test_report_to_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    report = tmp_path / "verify.xml"
    code, out, _ = run(capsys, "verify", HEXAPOD, "--format", "junit", "-o", str(report))
    assert code == 0 and out == ""
    assert ET.parse(report).getroot().get("failures") == "0"


def test_strict_turns_lint_findings_into_failures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "r.json"
    assert main(["compile", STAR, "-o", str(rules), "-q"]) == 0
    doc = json.loads(rules.read_text())
    dup = dict(doc["rules"][0])
    dup["id"] = len(doc["rules"]) + 1
    dup["rhs"] = ["zz1", "zz2"]
    doc["rules"].append(dup)  # a second seed rule: two forward rules with the same lhs
    rules.write_text(json.dumps(doc))
    code, out, _ = run(capsys, "verify", str(rules), "--modules", "9")
    assert "WARN    lint" in out or "FAIL" in out
    lint_only = "FAIL" not in out
    code_strict, out_strict, _ = run(capsys, "verify", str(rules), "--modules", "9", "--strict")
    assert "FAIL    lint" in out_strict
    assert code_strict == 1
    if lint_only:
        assert code == 0


def test_no_progress_output_when_stderr_is_not_a_terminal(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "verify", HEXAPOD, "--modules", "23..26")
    assert code == 0 and err == ""


def test_progress_always_reports_each_run_in_states_and_leaves_the_report_alone(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, quiet, err = run(capsys, "verify", HEXAPOD, "--modules", "23..24", "--progress", "never")
    assert code == 0 and err == ""
    code, out, err = run(capsys, "verify", HEXAPOD, "--modules", "23..24", "--progress", "always")
    assert code == 0 and out == quiet
    lines = err.splitlines()
    # Off a terminal: the last line of each run, in states expanded of those discovered.
    assert [ln.split(":")[1].strip() for ln in lines] == ["N = 23", "N = 24"], err
    assert all("state" in ln and "100%" in ln for ln in lines), err
    assert "2,445" not in err and "2445/2445" in lines[0], err


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_trace_dot_files_render_with_graphviz(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "verify", HEXAPOD, "--forward-only", "--trace-dot", str(tmp_path))[0] == 1
    for name in os.listdir(tmp_path):
        done = subprocess.run(["dot", "-Tsvg", str(tmp_path / name)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert "<svg" in done.stdout
