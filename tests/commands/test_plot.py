"""Figures: PNG, PDF and SVG with --dpi, byte-stable; ``ggc plot`` re-draws a results file or a
sweep CSV without simulating."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

SNAKE = str(GRAMMARS / "snake5.gg")
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<?xml"}


def png_size(path: Path) -> tuple[int, int]:
    w, h = struct.unpack(">II", path.read_bytes()[16:24])
    return w, h


@pytest.mark.parametrize("ext", ["png", "pdf", "svg"])
def test_every_format_is_written_the_same_twice(ext: str, tmp_path: Path) -> None:
    a, b = tmp_path / f"a.{ext}", tmp_path / f"b.{ext}"
    for f in (a, b):
        assert main(["simulate", SNAKE, "--trials", "4", "--seed", "3", "-q", "--plot", str(f)]) == 0
    assert a.read_bytes().startswith(MAGIC[ext]) and a.read_bytes() == b.read_bytes()


def test_dpi_sets_the_resolution_of_a_png(tmp_path: Path) -> None:
    lo, hi = tmp_path / "lo.png", tmp_path / "hi.png"
    for f, dpi in ((lo, "60"), (hi, "120")):
        assert main(["sweep", SNAKE, "--frr", "2,4", "--trials", "2", "--out", str(tmp_path / "s.csv"),
                     "--plot", str(f), "--dpi", dpi]) == 0
    assert png_size(hi)[0] == pytest.approx(2 * png_size(lo)[0], abs=2)


def test_plot_redraws_a_sweep_from_its_csv_byte_for_byte(tmp_path: Path) -> None:
    csv, first = tmp_path / "s.csv", tmp_path / "first.svg"
    assert main(["sweep", SNAKE, "--frr", "2,6", "--msi", "5,20", "--trials", "3", "--max-time", "40",
                 "--out", str(csv), "--plot", str(first)]) == 0
    again = tmp_path / "again.svg"
    assert main(["plot", str(csv), "-o", str(again), "--title", "snake5: sweep over frr, msi"]) == 0
    assert again.read_bytes() == first.read_bytes()


def test_plot_redraws_a_results_file(tmp_path: Path) -> None:
    res, first, again = tmp_path / "r.json", tmp_path / "first.png", tmp_path / "again.png"
    # With ASA there is no exact curve, so both figures hold the same.
    assert main(["simulate", SNAKE, "--trials", "5", "--asa", "--msi", "10", "-q", "--out", str(res),
                 "--plot", str(first)]) == 0
    assert main(["plot", str(res), "--out", str(again)]) == 0
    assert again.read_bytes() == first.read_bytes()


@pytest.mark.parametrize("argv", [[], ["-o", "x.jpg"], ["-o", "no/such/dir/x.png"]])
def test_plot_usage_errors(argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = tmp_path / "r.json"
    assert main(["simulate", SNAKE, "-q", "--out", str(res)]) == 0
    assert main(["plot", str(res), *argv]) == 2
    assert "[usage]" in capsys.readouterr().err


def test_plot_refuses_a_file_that_is_neither(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n", encoding="utf-8")
    assert main(["plot", str(bad), "-o", str(tmp_path / "x.png")]) == 1
    assert "not a ggc sweep CSV" in capsys.readouterr().err
