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
    ["no/such/file.gg"],
])
def test_each_report_is_the_one_ggc_verify_prints(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code = hook.main(argv)
    out, err = capsys.readouterr()
    want = ggc(["verify", *argv, "--format", "text"])
    assert (code, out, err) == (want, *capsys.readouterr())


def test_the_worst_status_wins(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    limited = ["--max-states", "100"]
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
