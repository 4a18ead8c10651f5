"""``ggc export``: which model each format option writes, where the PRISM properties go, and the
options that belong to one format only."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def run(*argv: str) -> int:
    return main(list(argv))


def test_export_bngl_and_kappa_site_graphs_and_counters(tmp_path: Path) -> None:
    b, k = tmp_path / "m.bngl", tmp_path / "m.ka"
    assert run("export", "--bngl", SNAKE, "--t-end", "15", "-o", str(b)) == 0
    text = b.read_text()
    assert "  M(l~A,N,E,S,W,b1,b2) 5" in text and "Species Complete" in text
    assert text.endswith('simulate({method=>"ssa",t_end=>15,n_steps=>1000,stop_if=>"Complete>0.5",print_on_stop=>1})\n')
    assert run("export", "--bngl", SNAKE, "--counters", "--t-end", "15", "-o", str(b)) == 0
    assert "S0() 5" in b.read_text()
    assert run("export", "--kappa", HEX, "-o", str(k)) == 0
    assert "%init: 23 M(l{A})" in k.read_text()
    assert run("export", "--kappa", HEX, "--counters", "-o", str(k)) == 0
    assert "%init: 23 S0()" in k.read_text()


def test_the_bngl_end_is_ten_times_the_exact_expected_time(tmp_path: Path) -> None:
    # ggc analyze --semantics ctmc: snake5 at N = 5 expects 1.45027 time units
    b = tmp_path / "m.bngl"
    assert run("export", "--bngl", SNAKE, "--method", "nf", "--modules", "5", "-o", str(b)) == 0
    assert b.read_text().splitlines()[-1] == 'simulate({method=>"nf",t_end=>14.5027,n_steps=>1000,param=>"-bscb"})'


def test_prism_writes_its_properties_beside_the_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    m = tmp_path / "m.prism"
    assert run("export", "--prism", SNAKE, "--semantics", "ctmc", "-o", str(m)) == 0
    props = (tmp_path / "m.props").read_text()
    assert "const double t_within = 1.45027;" in props and "// properties of m.prism" in props
    assert run("export", "--prism", SNAKE, "--within", "3") == 0
    out = capsys.readouterr().out
    assert out.startswith("// ggc counter abstraction of target snake5") and "t_within" not in out
    assert run("export", "--prism", SNAKE, "--props", str(tmp_path / "p.props"), "--within", "3") == 0
    assert "const double t_within = 3.0;" in (tmp_path / "p.props").read_text()


@pytest.mark.parametrize(("argv", "message"), [
    (["--bngl", "--within", "3"], "--within goes with --prism"),
    (["--kappa", "--dialect", "prism"], "--dialect goes with --prism"),
    (["--prism", "--method", "nf"], "--method goes with --bngl"),
    (["--kappa", "--t-end", "3"], "--t-end goes with --bngl"),
    (["--prism", "--counters"], "--counters goes with --bngl or --kappa"),
])
def test_an_option_of_another_format_is_a_usage_error(argv: list[str], message: str,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert run("export", SNAKE, *argv) == 2
    assert message in capsys.readouterr().err


def test_the_properties_cannot_replace_the_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    m = str(tmp_path / "m.prism")
    assert run("export", "--prism", SNAKE, "-o", m, "--props", m) == 2
    assert "the same file as the model" in capsys.readouterr().err
