"""Every writer of ggc.emit offers the one entry shape of ggc/emit/__init__.py, and the table of
that docstring lists every writer."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import ggc.emit

WRITERS = sorted(m.name for m in pkgutil.iter_modules(ggc.emit.__path__) if not m.name.startswith("_"))
OUTPUTS = {"str", "bytes", "dict[str, str]"}


def test_every_writer_offers_convert_with_keyword_only_options() -> None:
    assert len(WRITERS) >= 16
    for name in WRITERS:
        module = importlib.import_module(f"ggc.emit.{name}")
        assert "convert" in module.__all__, name
        params = list(inspect.signature(module.convert).parameters.values())
        values = [p for p in params if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD]
        assert values and all(p.default is inspect.Parameter.empty for p in values), name
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[len(values):]), name
        assert module.convert.__annotations__["return"] in OUTPUTS, name
        assert module.convert.__doc__, name


def test_the_package_docstring_lists_every_writer() -> None:
    rows = re.findall(r"^\S.*?\s{2,}``(\w+)``\s{2,}", ggc.emit.__doc__ or "", re.MULTILINE)
    assert sorted(rows) == WRITERS
