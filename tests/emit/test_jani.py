"""JANI: the same counter abstraction as PRISM, as a JSON model with its expected-time property
(Storm checks the numbers: tests/analyze/test_storm.py)."""

from __future__ import annotations

import json

from ggc.emit import jani, prism
from ggc.model.chain import build_chain
from tests.sim.helpers import grammar


def test_the_snake_as_a_jani_model() -> None:
    ch = build_chain(grammar("snake5"), 5, "ctmc")
    doc = json.loads(jani.convert(ch, source="s.gg"))
    assert (doc["jani-version"], doc["type"], doc["name"]) == (1, "ctmc", "ggc_snake5")
    assert doc["metadata"]["description"] == ("ggc counter abstraction of target snake5: 5 modules, "
                                              "semantics ctmc; source: s.gg")
    names = [v["name"] for v in doc["variables"]]
    assert names == ["f", "c1", "c2", "c3", "c4"]
    assert doc["variables"][0]["initial-value"] == 5 and doc["variables"][1]["type"]["upper-bound"] == 2
    prism_commands = [line for line in prism.convert(ch).splitlines() if line.startswith("  [] ")]
    assert len(doc["automata"][0]["edges"]) == len(prism_commands)
    prop = doc["properties"][0]
    assert prop["name"] == "time" and prop["expression"]["values"]["op"] == "Emin"
    assert prop["expression"]["values"]["reach"] == {"op": "≤", "left": 1, "right": "c4"}


def test_no_source_no_mention() -> None:
    ch = build_chain(grammar("snake5"), 5, "thesis")
    doc = json.loads(jani.convert(ch, frr=3))
    assert doc["metadata"]["description"].endswith("semantics thesis, FRR 3")
