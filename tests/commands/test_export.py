"""``ggc export``: BNGL and Kappa models of the counter abstraction."""

from __future__ import annotations

from pathlib import Path

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def run(*argv: str) -> int:
    return main(list(argv))


def test_export_bngl_and_kappa(tmp_path: Path) -> None:
    b, k = tmp_path / "m.bngl", tmp_path / "m.ka"
    assert run("export", "--bngl", HEX, "-o", str(b)) == 0
    text = b.read_text()
    assert "begin reaction rules" in text and "S0() 23" in text and "Molecules Complete" in text
    assert run("export", "--kappa", HEX, "-o", str(k)) == 0
    assert "%init: 23 S0()" in k.read_text()
