"""Every mistake a user can make gets its located diagnostic: golden files pair each bad input
in tests/golden/diagnostics/ with the exact stderr of ggc (``.err``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GOLDEN, check_golden

CASES = GOLDEN / "diagnostics"
INPUTS = sorted(p for p in CASES.iterdir() if p.suffix in (".gg", ".json"))
LOCATED = re.compile(r"^(\S+?)(:\d+:\d+)?: error: .+ \[[a-z0-9-]+\]$")


def run_ggc(args: list[str], cwd: Path, capsys: pytest.CaptureFixture[str],
            monkeypatch: pytest.MonkeyPatch) -> tuple[int, str, str]:
    monkeypatch.chdir(cwd)
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("path", INPUTS, ids=lambda p: p.name)
def test_diagnostic_golden(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                           monkeypatch: pytest.MonkeyPatch, update_golden: bool) -> None:
    out_file = tmp_path / "out.json"
    if path.suffix == ".gg":
        args = ["compile", path.name, "-o", str(out_file)]
    else:
        args = ["draw", path.name, "-o", str(tmp_path / "out.dot")]
    code, out, err = run_ggc(args, CASES, capsys, monkeypatch)
    assert code == 1, err
    assert out == ""
    assert not out_file.exists() and not (tmp_path / "out.dot").exists(), "no output on error"
    assert list(tmp_path.iterdir()) == [], "no temporary file left behind"
    first = err.splitlines()[0]
    assert LOCATED.match(first), first
    assert first.startswith(path.name)
    assert "Traceback" not in err
    check_golden(path.with_suffix(path.suffix + ".err"), err, update_golden)


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                      monkeypatch: pytest.MonkeyPatch) -> None:
    code, _, err = run_ggc(["compile", "nowhere.gg", "-o", "out.json"], tmp_path, capsys, monkeypatch)
    assert code == 1
    assert err.startswith("nowhere.gg: error: no such file: 'nowhere.gg' [file-not-found]")
    assert not (tmp_path / "out.json").exists()


def test_several_errors_are_all_reported_in_source_order(capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch,
                                                         tmp_path: Path) -> None:
    code, _, err = run_ggc(["compile", "several-errors.gg", "-o", str(tmp_path / "o.json")], CASES,
                           capsys, monkeypatch)
    assert code == 1
    heads = [line for line in err.splitlines() if ": error: " in line]
    codes = [h.rsplit("[", 1)[1].rstrip("]") for h in heads]
    assert codes == ["cycle", "self-loop"], heads  # disconnection is not claimed beside a cycle
    lines = [int(h.split(":")[1]) for h in heads]
    assert lines == sorted(lines)


def test_every_golden_has_its_input() -> None:
    for err in CASES.glob("*.err"):
        assert err.with_suffix("").exists(), f"{err} has no input"


def test_codes_cover_the_issue_list() -> None:
    """The issue names these mistakes; each has a golden case with its stable code."""
    wanted = {"syntax", "cycle", "disconnected", "duplicate-edge", "self-loop", "port-reused",
              "too-many-neighbours", "unknown-port", "one-module", "empty-file", "not-utf8",
              "duplicate-target", "unknown-setting", "bad-setting", "bad-json", "bad-rules"}
    found = set()
    for err in CASES.glob("*.err"):
        found |= set(re.findall(r"error: .* \[([a-z0-9-]+)\]$", err.read_text(), re.M))
    assert wanted <= found, wanted - found


def test_every_code_of_the_golden_cases_is_registered() -> None:
    from ggc.errorcodes import REGISTRY

    found = set()
    for err in CASES.glob("*.err"):
        found |= set(re.findall(r"(?:error|warning): .* \[([a-z0-9-]+)\]$", err.read_text(), re.M))
    assert found and found <= set(REGISTRY), found - set(REGISTRY)


def test_a_long_line_is_quoted_around_the_mistake_only(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A minified rules.json is one line: quoting it whole would print megabytes.
    path = tmp_path / "long.gg"
    path.write_text("target t { a -- " + "b -- " * 10_000 + "}\n", encoding="utf-8")
    assert main(["compile", str(path), "-o", str(tmp_path / "r.json")]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith(f"{path}:1:50017: error: unexpected '}}'") and lines[0].endswith("[syntax]")
    quote, caret = lines[1], lines[2]
    assert len(quote) < 220 and quote.lstrip().startswith("…")
    assert quote[caret.index("^")] == "}"
