"""The Python examples of the documentation run as written, and print what the pages show:
docs/api.md and docs/index.md are run with doctest, top to bottom, in a fresh directory that
holds a copy of grammars/ (the examples write rules.json, results and layouts there)."""

from __future__ import annotations

import doctest
import shutil
from pathlib import Path

import pytest

from tests.conftest import GRAMMARS, ROOT

PAGES = ["api.md", "index.md"]


@pytest.mark.parametrize("page", PAGES)
def test_the_pages_examples_run_and_print_what_they_show(page: str, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    shutil.copytree(GRAMMARS, tmp_path / "grammars")
    monkeypatch.chdir(tmp_path)
    results = doctest.testfile(str(ROOT / "docs" / page), module_relative=False,
                               optionflags=doctest.ELLIPSIS)
    report = capsys.readouterr().out
    assert results.attempted > 0, f"docs/{page} has no examples"
    assert results.failed == 0, f"docs/{page}:\n{report}"


def test_every_python_example_of_the_pages_is_a_doctest() -> None:
    """A ```python block would be read but never run: examples are ```pycon, with >>> prompts."""
    for page in PAGES:
        text = (ROOT / "docs" / page).read_text(encoding="utf-8")
        assert "```python" not in text, f"docs/{page} has a ```python block; write it as ```pycon"
        blocks = text.split("```pycon")[1:]
        assert all(b.lstrip("\n").startswith(">>> ") for b in blocks), page
