"""The pre-commit hook's file arguments: a file whose name starts with ``-`` is passed after
``--``, and its report is the one ``ggc verify -- FILE`` prints."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.commands import hook
from ggc.commands.main import main as ggc
from tests.conftest import GRAMMARS


def test_a_file_named_like_an_option_is_verified_after_a_double_dash(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("-snake.gg").write_text((GRAMMARS / "snake5.gg").read_text())
    assert hook.main(["-snake.gg"]) == 2  # without "--" it is an unknown option
    assert "unrecognized arguments: -snake.gg" in capsys.readouterr().err
    assert hook.main(["--strict", "--", "-snake.gg"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.startswith("ggc verify -snake.gg:") and out.endswith("result: PASS (for every N ≥ 5)\n")
    assert ggc(["verify", "--strict", "--format", "text", "--", "-snake.gg"]) == 0
    assert capsys.readouterr().out == out


def test_every_word_after_the_double_dash_is_a_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("-a.gg").write_text((GRAMMARS / "snake5.gg").read_text())
    # "--strict" after "--" is a file that does not exist: an input error (1), not an option.
    assert hook.main(["--", "-a.gg", "--strict"]) == 1
    out, err = capsys.readouterr()
    assert out.count("result: PASS") == 1 and "--strict" in err and "no such file" in err
    assert hook.main(["--"]) == 0
