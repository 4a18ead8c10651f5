"""The same mistake ends every command with the same exit status (ggc.errorcodes decides it
from the diagnostics' codes): 1 for a mistake in the input, 2 for one in the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

SNAKE = str(GRAMMARS / "snake5.gg")
SNAKES = str(GRAMMARS / "snakes.gg")
HEXAPOD = str(GRAMMARS / "hexapod.gg")

#: Every command that reads a .gg or rules.json, with the options it needs besides the file.
READERS = {
    "compile": ["-o", "{tmp}/r.json"],
    "draw": ["-o", "{tmp}/d.dot"],
    "verify": [],
    "simulate": ["--trials", "1"],
    "sweep": ["--trials", "1", "-o", "{tmp}/s.csv"],
    "export": ["--bngl", "-o", "{tmp}/x.bngl"],
    "layout": ["-o", "{tmp}/l.json"],
    "firmware": ["-o", "{tmp}/fw"],
    "analyze": [],
}


def _run(command: str, file: str, tmp: Path, *extra: str) -> int:
    return main([command, file, *(a.format(tmp=tmp) for a in READERS[command]), *extra])


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, str]:
    files = {"self-loop": "target t { a -- a }", "cycle": "target t { a -- b; b -- c; c -- a }",
             "syntax": "target t { a -- }"}
    out = {}
    for name, text in files.items():
        (tmp_path / f"{name}.gg").write_text(text)
        out[name] = str(tmp_path / f"{name}.gg")
    (tmp_path / "bad.json").write_text('{"format": "ggc-rules/1"}')
    out["bad-rules"] = str(tmp_path / "bad.json")
    out["file-not-found"] = str(tmp_path / "missing.gg")
    return out


MISTAKES = ("self-loop", "cycle", "syntax", "bad-rules", "file-not-found")


@pytest.mark.parametrize("command, mistake", [
    (c, m) for c in READERS for m in MISTAKES
    if (c, m) != ("compile", "bad-rules")])  # compile refuses a rules.json before reading it
def test_a_mistake_in_the_input_exits_1_from_every_command(
        command: str, mistake: str, inputs: dict[str, str], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    code = _run(command, inputs[mistake], out)
    err = capsys.readouterr().err
    assert code == 1, err
    assert f"[{mistake}]" in err and "Traceback" not in err
    assert list(out.iterdir()) == [], "nothing is written on error"


@pytest.mark.parametrize("command", READERS)
@pytest.mark.parametrize("extra, code", [([], "target-ambiguous"), (["--target", "zz"], "unknown-target")])
def test_a_wrong_target_option_exits_2_from_every_command(
        command: str, extra: list[str], code: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(command, SNAKES, tmp_path, *extra) == 2
    assert f"[{code}]" in capsys.readouterr().err


@pytest.mark.parametrize("command", [c for c in READERS if c != "layout"])  # layout takes no --start
def test_a_start_that_is_not_a_leaf_exits_2_from_every_command(
        command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(command, SNAKE, tmp_path, "--start", "s2") == 2
    assert "--start s2: start module 's2' is not a leaf" in capsys.readouterr().err


def test_a_model_larger_than_its_limit_exits_2_from_export_and_analyze(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "--bngl", "--counters", HEXAPOD, "--max-species", "3", "-o", str(tmp_path / "x.bngl")]) == 2
    assert "[too-many-species]" in capsys.readouterr().err
    assert main(["analyze", HEXAPOD, "--max-states", "3"]) == 2
    assert "raise --max-states" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_plot_into_a_missing_directory_is_a_usage_error_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plot = str(tmp_path / "no" / "p.png")
    report = tmp_path / "a.txt"
    for argv in (["analyze", SNAKE, "-o", str(report)], ["sweep", SNAKE, "--trials", "1", "-o", str(report)]):
        assert main([*argv, "--plot", plot]) == 2, argv
        assert f"--plot {plot}: no such directory" in capsys.readouterr().err
    assert not report.exists()
