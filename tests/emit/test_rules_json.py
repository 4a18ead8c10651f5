"""rules.json (ggc-rules/1): the schema, round trips, determinism, located read errors."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from ggc.diagnostics import GgcError
from ggc.emit import rules_json
from ggc.pipeline import compile_source, compile_text
from ggc.rules.ir import Provenance, Rule, RuleKind, RuleSet, Step, Target
from ggc.rules.serial import FORMAT, from_json
from tests.conftest import GOLDEN, GRAMMARS, ROOT, check_golden

SCHEMA = json.loads((ROOT / "docs" / "rules.schema.json").read_text())


def validate(text: str) -> dict:  # type: ignore[type-arg]
    doc = json.loads(text)
    jsonschema.validate(doc, SCHEMA)
    return doc  # type: ignore[no-any-return]


def test_hexapod_golden(update_golden: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    c = compile_source("grammars/hexapod.gg")
    text = rules_json.convert(c.ruleset, source="grammars/hexapod.gg")
    validate(text)
    check_golden(GOLDEN / "hexapod.rules.json", text, update_golden)


def test_semantics_keys_and_values() -> None:
    c = compile_source(str(GRAMMARS / "hexapod.gg"))
    doc = validate(rules_json.convert(c.ruleset))
    assert doc["format"] == FORMAT and doc["free_label"] == "A"
    assert doc["target"]["name"] == "hexapod" and len(doc["target"]["nodes"]) == 23
    assert len(doc["target"]["edges"]) == 22
    assert sum(r["irreversible"] for r in doc["rules"]) == 1
    assert sum(r["kind"] == "construct" for r in doc["rules"]) == 22
    ids = {r["id"] for r in doc["rules"]}
    for r in doc["rules"]:
        assert r["kind"] == {(False, True): "construct", (True, False): "destroy",
                             (True, True): "communicate"}[(r["lhs_connected"], r["rhs_connected"])]
        assert r["reverse_of"] is None or r["reverse_of"] in ids
        assert r["weight"] == (6 if r["reverse_of"] is None else 1)
    finals = doc["target"]["final_labels"]
    assert set(finals) == set(doc["target"]["nodes"])
    ports = {frozenset(e): p for e, p in zip(doc["target"]["edges"], doc["target"]["edge_ports"])}
    constructs = [r for r in doc["rules"] if r["kind"] == "construct"]
    annotated = [r for r in constructs if ports[frozenset(r["provenance"]["edge"])] != [None, None]]
    assert len(annotated) == 10  # the spine's 4 edges and the 6 legs' hips
    for r in annotated:
        u, v = r["provenance"]["edge"]
        (a, b), pp = next((e, p) for e, p in zip(doc["target"]["edges"], doc["target"]["edge_ports"])
                          if set(e) == {u, v})
        assert r["ports"] == (pp if a == u else pp[::-1])


def test_round_trip_is_exact() -> None:
    for path in GRAMMARS.glob("*.gg"):
        for target in _targets(path):
            rs = compile_source(str(path), target=target).ruleset
            text = rules_json.convert(rs, source=str(path))
            back = from_json(text, "r.json")
            assert back == rs
            assert rules_json.convert(back, source=str(path)) == text


def _targets(path: Path) -> list[str]:
    from ggc.dsl.lower import target_names
    from ggc.dsl.parser import parse_text

    return target_names(parse_text(path.read_text(), str(path)))


def test_hand_written_rules_with_odd_labels_round_trip() -> None:
    target = Target("pair", ("a", "b"), (("a", "b"),))
    rules = (
        Rule(1, RuleKind.CONSTRUCT, ("A", "A"), ('x "quoted"', "ü\\n"), 2.5, None, True),
        Rule(2, RuleKind.COMMUNICATE, ('x "quoted"', "ü\\n"), ("p", "q"), 0.25),
    )
    rs = RuleSet(target, rules, frr=2.5)
    text = rules_json.convert(rs)
    validate(text)
    back = from_json(text)
    assert back.rules == rules
    assert back.rules[0].provenance == Provenance(Step.GIVEN)


def test_minimal_semantics_example_is_accepted() -> None:
    text = json.dumps({"format": "ggc-rules/1",
                       "target": {"name": "p", "nodes": ["a", "b"], "edges": [["a", "b"]]},
                       "free_label": "A",
                       "rules": [{"id": 1, "kind": "construct", "lhs": ["A", "A"], "lhs_connected": False,
                                  "rhs": ["a1", "a2"], "rhs_connected": True, "weight": 6,
                                  "reverse_of": None, "irreversible": True}]})
    validate(text)
    rs = from_json(text)
    assert rs.rules[0].ports == (None, None) and rs.frr == 1


@pytest.mark.parametrize("mutate, where", [
    (lambda d: d["rules"][1].update(kind="destroy"), "rules[1].kind"),
    (lambda d: d["rules"][2].update(weight=-1), "rules[2].weight"),
    (lambda d: d["rules"][0].update(lhs=["A"]), "rules[0].lhs"),
    (lambda d: d["target"].update(edges=[["b1", "nobody"]]), "target.edges[0]"),
    (lambda d: d["rules"][3].update(reverse_of=999), "rules[3].reverse_of"),
    (lambda d: d["rules"][0].update(irreversible=True), "rules"),
])
def test_read_errors_are_located(mutate, where) -> None:  # type: ignore[no-untyped-def]
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    doc = json.loads(rules_json.convert(rs))
    mutate(doc)
    text = json.dumps(doc, indent=1)
    with pytest.raises(GgcError) as exc:
        from_json(text, "bad.json")
    d = exc.value.diagnostics[0]
    assert d.message.startswith(where), d.message
    assert d.span is not None and d.span.file == "bad.json"
    # The location is the first character of the offending value, whose key is written on
    # that line or (for an element of a list) the line above.
    lines = text.splitlines()
    line = lines[d.span.line - 1]
    assert line[d.span.column - 1] in '[{"-0123456789tfn', (line, d.span.column)
    key = where.rsplit(".", 1)[-1].split("[")[0]
    assert f'"{key}"' in line or f'"{key}"' in lines[d.span.line - 2], (where, line)


def test_byte_identical_across_runs() -> None:
    a = rules_json.convert(compile_source(str(GRAMMARS / "hexapod.gg")).ruleset, source="x.gg")
    b = rules_json.convert(compile_source(str(GRAMMARS / "hexapod.gg")).ruleset, source="x.gg")
    assert a == b


def test_formatting_changes_nothing_but_provenance() -> None:
    """Separators, spacing, comments and chain splitting move the source spans and nothing else."""
    a = compile_text("target t { a -- b -- c; b -- d }").ruleset
    b = compile_text("# the same tree\ntarget t\n{\n    a--b   # first\n\n    b -- c ; b--d\n}\n").ruleset

    def strip(rs):  # type: ignore[no-untyped-def]
        return [(r.id, r.kind, r.lhs, r.rhs, r.weight, r.reverse_of, r.irreversible, r.ports,
                 r.provenance.step, r.provenance.edge) for r in rs.rules]

    assert strip(a) == strip(b)
    assert a.target == b.target
    assert [r.provenance.span for r in a.rules] != [r.provenance.span for r in b.rules]


def test_load_ruleset_reads_both_inputs(tmp_path: Path) -> None:
    from ggc.pipeline import load_ruleset

    gg = str(GRAMMARS / "hexapod.gg")
    rs = load_ruleset(gg)
    path = tmp_path / "r.json"
    path.write_text(rules_json.convert(rs, source=gg))
    assert load_ruleset(str(path)) == rs
    reweighed = load_ruleset(str(path), frr=2)
    assert [r.weight for r in reweighed.rules] == [2 if r.reverse_of is None else 1 for r in rs.rules]
    assert reweighed == load_ruleset(gg, frr=2)
