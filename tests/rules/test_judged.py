"""Any well-formed ggc-rules/1 file is judged, never refused: the reader takes it, ``ggc verify``
reports what its rules get wrong as a FAIL of the property they break (or a lint finding), with
the rule named, and every other tool runs on it. Only a file that breaks the format itself is
refused, located."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from ggc.commands.main import main
from ggc.diagnostics import GgcError
from ggc.emit.rules_json import convert as to_json
from ggc.errorcodes import IRREVERSIBLE, REVERSE_OF
from ggc.pipeline import compile_source
from ggc.rules.check import check, reversal_findings, unproduced_labels, well_formed
from ggc.rules.serial import from_json
from tests.conftest import GRAMMARS

Doc = dict[str, Any]


def star_doc() -> Doc:
    """The star's RSGP rule set as a JSON document (23 rules)."""
    doc: Doc = json.loads(to_json(compile_source(str(GRAMMARS / "star.gg")).ruleset))
    return doc


def drop_rule(rule_id: int) -> Callable[[Doc], None]:
    def mutate(d: Doc) -> None:
        d["rules"] = [r for r in d["rules"] if r["id"] != rule_id]
    return mutate


def set_rule(index: int, **changes: Any) -> Callable[[Doc], None]:
    def mutate(d: Doc) -> None:
        d["rules"][index].update(changes)
    return mutate


def all_rules(**changes: Any) -> Callable[[Doc], None]:
    def mutate(d: Doc) -> None:
        for r in d["rules"]:
            r.update(changes)
    return mutate


def verify(path: Path, capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(["verify", str(path), *args])
    out, err = capsys.readouterr()
    return code, out, err


# (mutation, the property that fails, a phrase of its report naming the rule)
JUDGED = [
    pytest.param(drop_rule(9), "single-irreversible", "rule 21: reverse_of names rule 9, which does not exist",
                 id="ids 1..8, 10.."),
    pytest.param(drop_rule(1), "completion", "cannot reach a complete target", id="no seed rule"),
    pytest.param(all_rules(irreversible=False), "single-irreversible", "no rule is marked irreversible",
                 id="zero irreversible"),
    pytest.param(set_rule(0, irreversible=True), "single-irreversible",
                 "2 rules are marked irreversible (r1, r12)", id="two irreversible"),
    pytest.param(set_rule(12, reverse_of=None), "single-irreversible",
                 "rule 13: undoes rule 1 exactly but does not say so", id="missing reverse_of"),
    pytest.param(set_rule(12, reverse_of=99), "single-irreversible",
                 "rule 13: reverse_of names rule 99, which does not exist", id="dangling reverse_of"),
    pytest.param(set_rule(12, reverse_of=14), "single-irreversible",
                 "rule 13: reverses rule 14, which is itself a reversal", id="reverses a reversal"),
]


@pytest.mark.parametrize("mutate, prop, phrase", JUDGED)
def test_a_hand_edited_rule_set_gets_a_verdict_not_an_input_error(
        mutate: Callable[[Doc], None], prop: str, phrase: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    doc = star_doc()
    mutate(doc)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc, indent=1))
    from_json(path.read_text(), str(path))  # well formed: the reader takes it
    code, out, err = verify(path, capsys)
    assert (code, err) == (1, ""), err
    assert out.endswith("result: FAIL\n")
    line = next(x for x in out.splitlines() if x.split()[1:2] == [prop])
    assert line.split()[0] == "FAIL", line
    assert phrase in out, out


def test_ids_need_not_be_contiguous_or_in_order(tmp_path: Path) -> None:
    doc = star_doc()
    doc["rules"] = [dict(r, id=r["id"] * 10) for r in reversed(doc["rules"])]
    for r in doc["rules"]:
        if r["reverse_of"] is not None:
            r["reverse_of"] *= 10
    rs = from_json(json.dumps(doc), "scaled.json")
    assert [r.id for r in rs.rules] == sorted(r.id for r in rs.rules)  # kept in id order
    assert well_formed(rs) == [] and check(rs) == []
    assert rs.final_rule is not None and rs.final_rule.id == 120
    path = tmp_path / "scaled.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 0


def test_a_label_no_rule_produces_is_a_lint_finding_naming_the_rule(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    doc = star_doc()
    doc["rules"][3]["lhs"][0] = "nobody"
    rs = from_json(json.dumps(doc), "x.json")
    found = unproduced_labels(rs)
    assert [(v.rule, v.message) for v in found] == [
        (4, "label nobody is on the left-hand side of r4 but no rule produces it, so that rule can never apply")]
    path = tmp_path / "x.json"
    path.write_text(json.dumps(doc))
    code, out, _ = verify(path, capsys, "--strict")
    assert code == 1 and "label nobody is on the left-hand side of r4" in out


def test_a_rule_that_joins_two_structures_is_verified(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Two pairs form on their own and join into a chain of four (Klavins-style)."""
    doc = {"format": "ggc-rules/1", "free_label": "A",
           "target": {"name": "line4", "nodes": ["a", "b", "c", "d"],
                      "edges": [["a", "b"], ["b", "c"], ["c", "d"]]},
           "rules": [
               {"id": 1, "kind": "construct", "lhs": ["A", "A"], "lhs_connected": False, "rhs": ["p", "q"],
                "rhs_connected": True, "weight": 2, "reverse_of": None, "irreversible": False},
               {"id": 2, "kind": "construct", "lhs": ["q", "q"], "lhs_connected": False, "rhs": ["r", "r"],
                "rhs_connected": True, "weight": 2, "reverse_of": None, "irreversible": True},
               {"id": 3, "kind": "destroy", "lhs": ["p", "q"], "lhs_connected": True, "rhs": ["A", "A"],
                "rhs_connected": False, "weight": 1, "reverse_of": 1, "irreversible": False}]}
    path = tmp_path / "pairs.json"
    path.write_text(json.dumps(doc))
    code, out, err = verify(path, capsys, "--modules", "4..6")
    assert (code, err) == (0, ""), out
    assert "result: PASS" in out


@pytest.mark.parametrize("mutate", [m.values[0] for m in JUDGED])
def test_every_other_tool_runs_on_a_judged_rule_set(mutate: Callable[[Doc], None], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    doc = star_doc()
    mutate(doc)
    path = str(tmp_path / "edited.json")
    Path(path).write_text(json.dumps(doc))
    for argv in (["draw", path, "-o", str(tmp_path / "d.dot")],
                 ["simulate", path, "--trials", "2", "--seed", "1", "--max-time", "2000",
                  "--out", str(tmp_path / "s.json")],
                 ["analyze", path, "--format", "json"],
                 ["export", "--bngl", path, "--t-end", "100", "-o", str(tmp_path / "x.bngl")],
                 ["firmware", path, "-o", str(tmp_path / "fw"), "--no-layout"]):
        assert main(argv) == 0, (argv, capsys.readouterr())
    capsys.readouterr()


@pytest.mark.parametrize("mutate, where", [
    (set_rule(1, id=1), "rules[1].id: rule id 1 is used twice"),
    (set_rule(1, id=0), "rules[1].id: id must be a positive whole number"),
    (lambda d: d["target"]["edges"].append(["hub", "north_a2"]), "target.edges: the target must be a tree: a tree on 9 modules has 8 edges, not 9"),
    (lambda d: d["target"].update(edges=d["target"]["edges"][:-1]),
     "target.edges: the target must be a tree: a tree on 9 modules has 8 edges, not 7"),
    (set_rule(2, kind="destroy"), "rules[2].kind: kind 'destroy' disagrees with the connection flags"),
    (set_rule(2, weight=0), "rules[2].weight: weight must be a positive number"),
])
def test_only_a_file_that_breaks_the_format_is_refused_located(mutate: Callable[[Doc], None],
                                                               where: str) -> None:
    doc = star_doc()
    mutate(doc)
    with pytest.raises(GgcError) as exc:
        from_json(json.dumps(doc, indent=1), "bad.json")
    d = exc.value.diagnostics[0]
    assert d.message.startswith(where), d.message
    assert d.code == "bad-rules" and d.span is not None and d.span.file == "bad.json"


def test_findings_name_the_rule_they_concern() -> None:
    rs = compile_source(str(GRAMMARS / "star.gg")).ruleset
    assert reversal_findings(rs) == [] and unproduced_labels(rs) == []
    doc = star_doc()
    set_rule(0, irreversible=True)(doc)
    set_rule(14, reverse_of=99)(doc)
    found = reversal_findings(from_json(json.dumps(doc)))
    assert [(v.code, v.rule) for v in found] == [(REVERSE_OF, 15), (IRREVERSIBLE, None),
                                                  (IRREVERSIBLE, 1)]
