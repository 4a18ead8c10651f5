"""Shared fixtures. ``pytest --update-golden`` (or GGC_UPDATE_GOLDEN=1) rewrites golden files
from the current output instead of comparing against them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GRAMMARS = ROOT / "grammars"
GOLDEN = Path(__file__).resolve().parent / "golden"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite golden files from the current output")


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    return bool(request.config.getoption("--update-golden")) or os.environ.get("GGC_UPDATE_GOLDEN") == "1"


def check_golden(path: Path, actual: str, update: bool) -> None:
    """Compare ``actual`` with the golden file (or rewrite it when updating)."""
    if update or not path.exists():
        if not update:
            pytest.fail(f"golden file {path} is missing; run pytest --update-golden to create it")
        path.write_text(actual, encoding="utf-8")
        return
    expected = path.read_text(encoding="utf-8")
    assert actual == expected, f"output differs from {path} (run pytest --update-golden if intended)"


def default_sigint() -> None:
    """A child's Ctrl-C as on a terminal (``Popen(preexec_fn=…)``): a shell starts background
    jobs with SIGINT ignored, and a test of ggc's interrupt handling must not inherit that."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
