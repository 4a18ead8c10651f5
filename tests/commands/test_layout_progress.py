"""The layout search of ``ggc compile --layout`` and ``ggc firmware`` shows progress like
``ggc layout``'s, and the files written do not depend on it."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEXAPOD = str(GRAMMARS / "hexapod.gg")


def _written(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("command", ["compile", "firmware"])
def test_the_layout_search_reports_progress_and_nothing_else_changes(
        command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    outputs = {}
    for mode in ("always", "never"):
        out = tmp_path / mode
        words = ["--layout", "-o", str(out / "rules.json")] if command == "compile" else ["-o", str(out)]
        out.mkdir()
        assert main([command, HEXAPOD, *words, "-q", "--progress", mode]) == 0
        outputs[mode] = _written(out)
        lines = capsys.readouterr().err.splitlines()
        if mode == "never":
            assert lines == []
            continue
        assert lines and all(x.startswith(f"ggc {command}: layout search: ") for x in lines), lines
        assert "100%" in lines[-1] and "bound/s" in lines[-1]
    assert outputs["always"] == outputs["never"]


def test_compile_without_layout_shows_no_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compile", HEXAPOD, "-o", str(tmp_path / "rules.json"), "-q", "--progress", "always"]) == 0
    assert capsys.readouterr().err == ""
