"""``ggc experiment``: quick runs of the thesis's figures, and the names the parser lists."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def run(*argv: str) -> int:
    return main(list(argv))


def test_experiment_fig52_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("experiment", "fig5.2", "--out-dir", str(tmp_path), "--max-time", "100000") == 0
    assert (tmp_path / "fig5.2.png").exists() and (tmp_path / "fig5.2.json").exists()
    assert "fig5.2" in capsys.readouterr().out


def test_experiment_sweep_quick(tmp_path: Path) -> None:
    assert run("experiment", "fig5.5", "--out-dir", str(tmp_path), "--trials", "1", "--max-time", "20000",
               "--jobs", "2") == 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "fig5.5.csv").read_text())))
    assert len(rows) == 6 * 4


def test_experiment_names_match_the_registry() -> None:
    from ggc.commands.experiment import EXPERIMENT_NAMES
    from ggc.experiments.thesis import EXPERIMENTS

    assert tuple(EXPERIMENTS) == EXPERIMENT_NAMES
