"""Every target of every file in grammars/ compiles to a rule set that keeps RSGP's promises."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from ggc.dsl.lower import target_names
from ggc.dsl.parser import parse_text
from ggc.emit import rules_json
from ggc.pipeline import compile_source
from ggc.rules.check import check_rsgp
from tests.conftest import GRAMMARS, ROOT

SCHEMA = json.loads((ROOT / "docs" / "rules.schema.json").read_text())

CASES = [(p, t) for p in sorted(GRAMMARS.glob("*.gg")) for t in target_names(parse_text(p.read_text(), str(p)))]


def test_the_bundled_grammars_are_there() -> None:
    names = {p.name for p in GRAMMARS.glob("*.gg")}
    assert {"hexapod.gg", "snake5.gg", "star.gg", "deeptree.gg", "comb.gg"} <= names
    assert len(CASES) >= 7


@pytest.mark.parametrize("path, target", CASES, ids=lambda x: x.name if isinstance(x, Path) else x)
def test_compiles_and_checks(path: Path, target: str) -> None:
    rs = compile_source(str(path), target=target).ruleset
    assert check_rsgp(rs) == []
    assert sum(r.kind.value == "construct" for r in rs.rules) == rs.target.size - 1
    jsonschema.validate(json.loads(rules_json.convert(rs, source=str(path))), SCHEMA)
    jsonschema.validate(json.loads(rules_json.convert(rs.without_reversals(), source=str(path))), SCHEMA)


def test_hexapod_shape() -> None:
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    adj = rs.target.adjacency()
    degrees = sorted(len(v) for v in adj.values())
    assert rs.target.size == 23
    assert degrees.count(1) == 6  # six feet
    assert [d for d in degrees if d >= 3] == [3, 3, 4]  # b1, b3 and b2


def test_snake5_is_the_contract_form() -> None:
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    assert rs.target.nodes == ("h", "s1", "s2", "s3", "t") and len(rs.rules) == 7
