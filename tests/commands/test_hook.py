"""The pre-commit hook (ggc.commands.hook): one ggc verify per file, the worst status wins, and
each report is the one ggc verify prints."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.commands import hook
from ggc.commands.main import main as ggc
from tests.conftest import GRAMMARS

SNAKE = str(GRAMMARS / "snake5.gg")
STAR = str(GRAMMARS / "star.gg")
HEXAPOD = str(GRAMMARS / "hexapod.gg")


@pytest.mark.parametrize("argv", [
    [SNAKE, "--forward-only"],
    [STAR, "--strict", "--modules", "9..10", "--all-n"],
    [HEXAPOD, "--max-states", "100"],
    [HEXAPOD, "--modules", "23", "--max-states", "100"],
    ["no/such/file.gg"],
])
def test_each_report_is_the_one_ggc_verify_prints(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code = hook.main(argv)
    out, err = capsys.readouterr()
    want = ggc(["verify", *argv, "--format", "text"])
    assert (code, out, err) == (want, *capsys.readouterr())


def test_the_worst_status_wins(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    limited = ["--modules", "23", "--max-states", "100"]
    assert hook.main([SNAKE, STAR]) == 0
    assert hook.main([HEXAPOD, SNAKE, *limited]) == 3  # snake5 passes within the limit
    assert hook.main([SNAKE, "--forward-only", HEXAPOD, *limited]) == 1
    assert hook.main([SNAKE, str(tmp_path / "missing.gg")]) == 1
    assert hook.main([]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("argv", [[SNAKE, "--max-states", "0"], [SNAKE, "--modules", "x"], [SNAKE, "--format", "json"]])
def test_a_bad_option_is_a_usage_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert hook.main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and "error:" in err and "Traceback" not in err


def test_a_file_with_several_targets_is_verified_target_by_target(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    two = tmp_path / "two.gg"
    two.write_text("target a { x -- y -- z }\ntarget b { p -- q }\n")
    assert hook.main([str(two)]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("result: PASS") == 2
    assert out.endswith(f"all targets of {two} (2): a PASS, b PASS\n")
    assert ggc(["verify", str(two), "--all-targets"]) == 0
    assert capsys.readouterr().out == out  # exactly ggc verify --all-targets's report
    assert hook.main([str(two), "--target", "b"]) == 0
    assert capsys.readouterr().out.count("result: PASS") == 1


def test_options_are_parsed_not_guessed_from_file_endings(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    """An option's value (``--start h``, ``--target snake5``) is never taken for a file, and a
    file is one whatever its name ends with."""
    monkeypatch.chdir(tmp_path)
    Path("snake.txt").write_text(Path(SNAKE).read_text())
    assert hook.main(["--start", "h", "--target", "snake5", "snake.txt"]) == 0
    assert hook.main([SNAKE, "--frr", "2", "--modules", "5..6"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("frr 2") == 1 and out.count("result: PASS") == 2
