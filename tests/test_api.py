"""The Python API's front door: ``python -m ggc`` is the ggc command, and the examples in the
public modules' docstrings run."""

from __future__ import annotations

import doctest
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import ggc
from tests.conftest import GRAMMARS, ROOT


def _python_m_ggc(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ggc", *args], capture_output=True, text=True, cwd=cwd)


def test_python_dash_m_ggc_is_the_ggc_command(tmp_path: Path) -> None:
    proc = _python_m_ggc("--version")
    assert proc.returncode == 0 and proc.stdout == f"ggc {ggc.__version__}\n"
    proc = _python_m_ggc("compile", str(GRAMMARS / "snake5.gg"), "-o", "-")
    assert proc.returncode == 0 and '"format": "ggc-rules/1"' in proc.stdout
    # Exit statuses and diagnostics come through unchanged.
    proc = _python_m_ggc("compile", "missing.gg", cwd=tmp_path)
    assert proc.returncode == 1 and "[file-not-found]" in proc.stderr and "Traceback" not in proc.stderr
    proc = _python_m_ggc()
    assert proc.returncode == 2 and proc.stderr.startswith("usage: ggc ")


@pytest.mark.parametrize("module", ["ggc.nx"])
def test_the_docstring_examples_run(module: str) -> None:
    results = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert results.attempted > 0 and results.failed == 0
