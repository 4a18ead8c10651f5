"""``ggc experiment NAME``: the shipped experiment file of that name, with the file's trials or
the ones given."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from ggc.commands.main import main


def run(*argv: str) -> int:
    return main(list(argv))


def test_experiment_fig52_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("experiment", "fig5.2", "--out-dir", str(tmp_path), "--max-time", "100000") == 0
    assert (tmp_path / "fig5.2.png").exists() and (tmp_path / "fig5.2.json").exists()
    assert "fig5.2: 1/1 trials completed" in capsys.readouterr().out
    doc = json.loads((tmp_path / "fig5.2.json").read_text())
    assert doc["reproduce"]["experiment"]["path"] == "experiments/fig5.2.toml"
    assert doc["parameters"]["max_time"] == 100000


def test_experiment_sweep_quick(tmp_path: Path) -> None:
    assert run("experiment", "fig5.5", "--out-dir", str(tmp_path), "--trials", "1", "--max-time", "20000",
               "--jobs", "2", "--seed", "3") == 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "fig5.5.csv").read_text())))
    assert len(rows) == 6 * 4 and {r["seed"] for r in rows} == {"3"}


def test_an_unknown_name_lists_the_shipped_ones(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("experiment", "fig9.9", "--out-dir", str(tmp_path)) == 2
    err = capsys.readouterr().err
    assert "no experiment 'fig9.9'" in err and "ps5.10" in err and "hexapod-layout" in err
