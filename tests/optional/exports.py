"""The cases of the tests that run an exported model in its tool: every target of every file in
grammars/ (so new grammars join by being added), up to the size whose reachable chain ggc and
the tools can still explore in a test (the 100-module snake has far too many states: its
components are the partitions of 100 into parts of at least 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.dsl.lower import target_names
from ggc.dsl.parser import parse_text
from ggc.pipeline import compile_source
from tests.conftest import GRAMMARS

#: The largest target (in modules) whose exported model the tool tests run.
MAX_MODULES = 30

ALL = [(p, t) for p in sorted(GRAMMARS.glob("*.gg")) for t in target_names(parse_text(p.read_text(), str(p)))]
#: Cases larger than this (in modules) run in the slow tier: their chains are stiff (Storm's and
#: ggc's completion curves take tens of seconds on the hexapod).
SLOW_MODULES = 15


def _case(path: Path, target: str) -> object | None:
    size = compile_source(str(path), target=target).ruleset.target.size
    if size > MAX_MODULES:
        return None
    return pytest.param(path, target, marks=[pytest.mark.slow] if size > SLOW_MODULES else [])


CASES = [c for c in (_case(p, t) for p, t in ALL) if c is not None]


def case_id(x: object) -> str:
    """A case's name in the test ids: the file's stem or the target."""
    return x.stem if isinstance(x, Path) else str(x)
