"""``ggc`` itself: the subcommand table, help and version, usage errors, the crash handler,
the console script."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ggc import __version__
from ggc.commands.main import SUBCOMMANDS, build_parser, main
from tests.conftest import GRAMMARS, ROOT

HEXAPOD = str(GRAMMARS / "hexapod.gg")


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("args, needle", [
    (["compile", HEXAPOD, "--frr", "0"], "must be a positive number"),
    (["compile", HEXAPOD, "--frr", "abc"], "is not a number"),
    (["compile", HEXAPOD, "--start", "b2"], "--start b2: start module 'b2' is not a leaf"),
    (["compile", HEXAPOD, "--start", "nobody"], "is not in the target"),
    (["compile", str(GRAMMARS / "snakes.gg")], "choose one with --target"),
    (["compile", str(GRAMMARS / "snakes.gg"), "--target", "snake7"], "no target named 'snake7'"),
    (["compile"], "required"),
    (["frobnicate"], "invalid choice"),
    (["draw", HEXAPOD, "-o", "x.pdf"], "the drawing format comes from the ending"),
    ([], "usage"),
])
def test_usage_errors_exit_2(args: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(args, capsys)
    assert code == 2
    assert needle in err
    assert "Traceback" not in err


def test_internal_error_is_reported_as_a_bug(monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import ggc.pipeline as pipeline

    def boom(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("simulated bug")

    monkeypatch.setattr(pipeline, "compile_tree", boom)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    code, _, err = run(["compile", HEXAPOD, "-o", str(tmp_path / "r.json")], capsys)
    assert code == 70
    assert "internal error: this is a bug in ggc" in err and "report it at" in err
    assert "Traceback" not in err
    crash = next(tmp_path.glob("ggc-crash-*.txt"))
    assert "ZeroDivisionError" in crash.read_text()
    assert not (tmp_path / "r.json").exists()


def test_version_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["--version"], capsys)
    assert code == 0 and out.strip() == f"ggc {__version__}"
    code, out, _ = run(["--help"], capsys)
    assert code == 0 and "compile" in out and "draw" in out
    code, out, _ = run(["compile", "--help"], capsys)
    assert code == 0 and "--frr" in out and "--start" in out and "--target" in out


def test_console_script_runs(tmp_path: Path) -> None:
    exe = shutil.which("ggc")
    cmd = [exe] if exe else [sys.executable, "-m", "ggc.commands"]
    out = tmp_path / "rules.json"
    proc = subprocess.run(cmd + ["compile", HEXAPOD, "-o", str(out)], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["target"]["name"] == "hexapod"
    proc = subprocess.run(cmd + ["compile", "missing.gg"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 1 and "[file-not-found]" in proc.stderr and "Traceback" not in proc.stderr


def test_every_subcommand_of_the_table_is_offered_in_its_order() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == [m.__name__.rsplit(".", 1)[1] for m in SUBCOMMANDS]
    for name, subparser in sub.choices.items():
        assert subparser.prog == f"ggc {name}"
        assert callable(subparser.get_default("func")), name


def test_python_dash_m_runs_the_command_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "ggc.commands", "--version"], capture_output=True,
                          text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0 and proc.stdout.strip() == f"ggc {__version__}"
