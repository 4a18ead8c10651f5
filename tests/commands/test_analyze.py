"""``ggc analyze`` from the command line: reports, JSON, plots, usage errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def test_text_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", HEX, "--frr", "6", "--curve-points", "0"]) == 0
    out = capsys.readouterr().out
    assert "2,445 states" in out
    assert "expected time 9,986.94 frames" in out
    assert "expected applications: construct" in out


def test_json_is_deterministic_and_complete(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    args = ["analyze", SNAKE, "--modules", "6", "--semantics", "ctmc", "--frr", "3", "--format", "json"]
    assert main(args + ["-o", str(a)]) == 0
    assert main(args + ["-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    doc = json.loads(a.read_text())
    assert doc["format"] == "ggc-analyze/1" and doc["modules"] == 6 and doc["semantics"] == "ctmc"
    assert doc["expected_time"] > 0 and doc["std"] > 0
    assert len(doc["curve"]["time"]) == 101 and doc["curve"]["probability"][0] == 0.0
    assert set(doc["applications"]) == {"construct", "destroy", "communicate", "forward", "reversal"}


def test_optimise_prints_optimum_and_draws_the_curve(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "frr.png"
    assert main(["analyze", HEX, "--optimise", "frr", "--frr", "5..25", "--curve-points", "0",
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "optimal FRR (integer, 5..25): 15" in out
    assert "optimal FRR (real):    15.4" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_frr_range_tabulates(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", SNAKE, "--frr", "1..3", "--curve-points", "0"]) == 0
    out = capsys.readouterr().out
    assert "FRR   expected time (frames)" in out
    assert out.count("\n  1   ") + out.count("\n  2   ") + out.count("\n  3   ") == 3


@pytest.mark.parametrize("argv", [
    ["--frr", "0"], ["--frr", "5..2"], ["--frr", "x"], ["--modules", "1"], ["--semantics", "markov"],
    ["--optimise", "frr", "--frr", "6"], ["--plot", "x.jpg"], ["--dpi", "0"], ["--curve-points", "-1"],
    ["--max-states", "10"],
])
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", HEX] + argv) == 2
    assert "error" in capsys.readouterr().err


def test_missing_file_is_a_located_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "no-such.gg"]) != 0
    err = capsys.readouterr().err
    assert "no-such.gg" in err and "Traceback" not in err
