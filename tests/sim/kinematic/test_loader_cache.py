"""The native world's library and a controller are looked up once per process: a world built
later neither hashes the world's source nor asks the compiler its version again (``cc
--version`` is a subprocess), and a changed ``CC`` or ``PATH`` looks again."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

import ggc.sim.kinematic.controller as controller
import ggc.sim.kinematic.native_world as nw
from ggc.pipeline import compile_source
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files


def _asked(calls: list[str], name: str, real: Callable[[], object]) -> Callable[[], object]:
    """``real``, noting each call in ``calls`` as ``name``."""
    def ask() -> object:
        calls.append(name)
        return real()
    return ask


def test_the_native_world_is_looked_up_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(nw, "_LOADED", {})
    calls: list[str] = []
    monkeypatch.setattr(nw, "_compiler", _asked(calls, "compiler", nw._compiler))
    monkeypatch.setattr(nw, "world_source", _asked(calls, "source", nw.world_source))
    first = nw.load()
    assert calls == ["source", "compiler"]
    assert nw.load() is first and calls == ["source", "compiler"]
    monkeypatch.setenv("CC", "cc")
    assert nw.load() is first and calls == ["source", "compiler"] * 2


def test_the_controller_asks_the_compiler_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    for name, text in firmware_files(rs, "snake5.gg").items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    monkeypatch.setattr(controller, "_COMPILERS", {})
    calls: list[str] = []
    monkeypatch.setattr(controller, "_compiler", _asked(calls, "compiler", controller._compiler))
    first = controller.load_controller(tmp_path)
    assert controller.load_controller(tmp_path) is first and calls == ["compiler"]
    monkeypatch.setenv("PATH", str(tmp_path))  # no compiler on it: that is looked up, and said
    with pytest.raises(controller.ControllerError, match="no C compiler"):
        controller.load_controller(tmp_path)
    assert calls == ["compiler"] * 2
