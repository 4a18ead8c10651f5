"""Hand-written grammars (.gg grammar blocks): they compile to the rule IR with located
diagnostics for every mistake, verify with the expected verdicts, and every command runs on
them as on RSGP's rule sets."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.diagnostics import GgcError, SourceFile
from ggc.errorcodes import (
    BAD_REVERSAL,
    BAD_SETTING,
    DUPLICATE_RULE,
    DUPLICATE_TARGET,
    EMPTY_GRAMMAR,
    GRAMMAR_TARGET,
    RULE_KIND,
    RULE_OPTION,
    RULE_PORT,
    TARGET_AMBIGUOUS,
    UNKNOWN_LABEL,
    UNKNOWN_RULE,
    UNKNOWN_SETTING,
    USAGE,
)
from ggc.pipeline import load, rule_set_names
from ggc.rules.check import check, reversal_findings
from ggc.rules.ir import RuleKind, Step
from ggc.rules.serial import from_json
from tests.conftest import GRAMMARS

KLAVINS = str(GRAMMARS / "klavins.gg")
DEADLOCK = str(GRAMMARS / "failing" / "deadlock.gg")
MALFORMED = str(GRAMMARS / "failing" / "malformed.gg")


def verdicts(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict[str, str]]:
    """The exit status and each property's verdict (the worst over the runs)."""
    code = main(["verify", *argv])
    out, err = capsys.readouterr()
    assert err == ""
    found: dict[str, str] = {}
    for line in out.splitlines():
        words = line.split()
        if line.startswith("  ") and len(words) > 1 and words[0] in ("PASS", "FAIL", "WARN", "UNKNOWN"):
            if found.get(words[1]) != "FAIL":
                found[words[1]] = words[0]
    return code, found


def test_the_klavins_grammar_passes(capsys: pytest.CaptureFixture[str]) -> None:
    code, found = verdicts(capsys, KLAVINS, "--modules", "4..8")
    assert code == 0 and set(found.values()) == {"PASS"} and len(found) == 6


def test_the_forward_only_grammar_deadlocks(capsys: pytest.CaptureFixture[str]) -> None:
    assert verdicts(capsys, DEADLOCK, "--modules", "3")[0] == 1  # no reversal: single-irreversible
    code, found = verdicts(capsys, DEADLOCK, "--modules", "4")
    assert code == 1 and found["completion"] == "FAIL" and found["safety"] == "PASS"
    main(["verify", DEADLOCK, "--modules", "4"])
    assert "the nearest is a deadlock" in capsys.readouterr().out


def test_the_runaway_grammar_builds_a_malformed_structure(capsys: pytest.CaptureFixture[str]) -> None:
    code, found = verdicts(capsys, MALFORMED, "--modules", "4")
    assert code == 0, found  # four modules: one chain of four, nothing more to join
    code, found = verdicts(capsys, MALFORMED, "--modules", "6")
    assert code == 1 and found["safety"] == "FAIL"
    main(["verify", MALFORMED, "--modules", "6"])
    assert "malformed: " in capsys.readouterr().out


def test_the_klavins_rules_are_what_is_written() -> None:
    rs = load(SourceFile(KLAVINS, Path(KLAVINS).read_text())).ruleset
    assert [(r.id, r.kind, r.lhs, r.rhs, r.weight, r.reverse_of, r.irreversible) for r in rs.rules] == [
        (1, RuleKind.CONSTRUCT, ("A", "A"), ("p", "q"), 2, None, False),
        (2, RuleKind.DESTROY, ("p", "q"), ("A", "A"), 1, 1, False),
        (3, RuleKind.CONSTRUCT, ("q", "q"), ("r", "r"), 1, None, True)]
    assert rs.modules == 4 and rs.target.name == "line4" and check(rs) == []
    assert all(r.provenance.step is Step.HAND_WRITTEN and r.provenance.span is not None for r in rs.rules)
    assert rs.rules[0].provenance.span.line == 8  # type: ignore[union-attr]


def test_compile_writes_the_rules_and_they_read_back(tmp_path: Path) -> None:
    out = tmp_path / "pairs.json"
    assert main(["compile", KLAVINS, "-o", str(out), "-q"]) == 0
    read = from_json(out.read_text(), str(out))
    written = load(SourceFile(KLAVINS, Path(KLAVINS).read_text())).ruleset
    assert [(r.kind, r.lhs, r.rhs, r.reverse_of, r.irreversible, r.provenance.step) for r in read.rules] == [
        (r.kind, r.lhs, r.rhs, r.reverse_of, r.irreversible, r.provenance.step) for r in written.rules]
    assert json.loads(out.read_text())["rules"][0]["provenance"]["step"] == "hand-written"
    assert main(["verify", str(out), "--modules", "4..5"]) == 0


@pytest.mark.parametrize("path", [KLAVINS, DEADLOCK, MALFORMED])
def test_every_command_runs_on_a_grammar(path: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["compile", path, "-o", str(tmp_path / "r.json")],
                 ["draw", path, "-o", str(tmp_path / "d.dot")],
                 ["simulate", path, "--trials", "2", "--seed", "1", "--max-time", "500",
                  "--out", str(tmp_path / "s.json")],
                 ["analyze", path, "--format", "json"],
                 ["export", "--bngl", "--counters", "--t-end", "100", path, "-o", str(tmp_path / "x.bngl")],
                 ["firmware", path, "-o", str(tmp_path / "fw"), "--no-layout"],
                 ["layout", path, "-o", str(tmp_path / "l.json")]):
        assert main(argv) == 0, (argv, capsys.readouterr())
    capsys.readouterr()


def test_ports_are_the_connected_sides(tmp_path: Path) -> None:
    path = tmp_path / "ports.gg"
    path.write_text("target t { a.E -- b.W }\ngrammar g builds t {\n"
                    "  A A <=> x.E - y.W\n  x.E - y.W => z - z irreversible\n}\n")
    rs = load(SourceFile(str(path), path.read_text())).ruleset
    assert [r.ports for r in rs.rules] == [("E", "W"), ("E", "W"), ("E", "W")]


BASE = "target t { a -- b -- c }\n"


@pytest.mark.parametrize("body, code, where", [
    ("A A => a b", RULE_KIND, (3, 3)),
    ("A A => a - b\na - b => a.E b", RULE_PORT, (4, 13)),
    ("A A => a.Q - b", RULE_PORT, (3, 11)),
    ("A A => a - b\na.E - b => a.W - c", RULE_PORT, (4, 15)),
    ("A A => a - b\nq A => c - d", UNKNOWN_LABEL, (4, 3)),
    ("A A => a - b weight 0", RULE_OPTION, (3, 16)),
    ("A A => a - b weight 2 weight 3", RULE_OPTION, (3, 25)),
    ("A A <=> a - b irreversible", RULE_OPTION, (3, 17)),
    ("s: A A <=> a - b\na - b => A A reverses s", BAD_REVERSAL, (4, 25)),
    ("s: A A => a - b\na - b => A c reverses s", BAD_REVERSAL, (4, 3)),
    ("s: A A => a - b\na - b => A A reverses nosuch", UNKNOWN_RULE, (4, 25)),
    ("s: A A => a - b\ns: a - b => A A", DUPLICATE_RULE, (4, 3)),
    ("flavour = 2\nA A => a - b", UNKNOWN_SETTING, (3, 3)),
    ("modules = 2\nA A => a - b", BAD_SETTING, (3, 13)),
    ("", EMPTY_GRAMMAR, (2, 9)),
])
def test_every_mistake_is_located(body: str, code: str, where: tuple[int, int]) -> None:
    text = BASE + "grammar g builds t {\n  " + body.replace("\n", "\n  ") + "\n}\n"
    with pytest.raises(GgcError) as exc:
        load(SourceFile("g.gg", text))
    d = exc.value.diagnostics[0]
    assert d.code == code and d.span is not None, d
    assert (d.span.file, d.span.line, d.span.column) == ("g.gg", *where), d


def test_a_grammar_must_build_a_target_of_the_file() -> None:
    with pytest.raises(GgcError) as exc:
        load(SourceFile("g.gg", BASE + "grammar g builds nosuch { A A => a - b }\n"), "g")
    d = exc.value.diagnostics[0]
    assert d.code == GRAMMAR_TARGET and d.span is not None and (d.span.line, d.span.column) == (2, 18)
    with pytest.raises(GgcError) as exc:
        load(SourceFile("g.gg", BASE + "grammar t builds t { A A => a - b }\n"))
    assert exc.value.diagnostics[0].code == DUPLICATE_TARGET


def test_what_a_file_offers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A file's rule sets are its grammars and the targets no grammar builds; --target picks
    any target (compiled with RSGP) or grammar."""
    text = BASE + "target u { x -- y }\ngrammar g builds t { A A => a - b irreversible }\n"
    source = SourceFile("g.gg", text)
    assert rule_set_names(source) == ["u", "g"]
    with pytest.raises(GgcError) as exc:
        load(source)
    assert exc.value.diagnostics[0].code == TARGET_AMBIGUOUS
    assert load(source, "g").ruleset.meta == (("grammar", "g"),)
    assert load(source, "t").ruleset.start == "a"  # compiled with RSGP
    with pytest.raises(GgcError) as exc:
        load(source, "g", start="a")
    assert exc.value.diagnostics[0].code == USAGE
    one = SourceFile("k.gg", Path(KLAVINS).read_text())
    assert rule_set_names(one) == ["pairs"] and load(one).ruleset.meta == (("grammar", "pairs"),)


def test_all_targets_verifies_the_grammars(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "two.gg"
    path.write_text(Path(KLAVINS).read_text() + "target other { u -- v }\n")
    assert main(["verify", str(path), "--all-targets"]) == 0
    assert capsys.readouterr().out.endswith("(2): line4 PASS, other PASS\n")


def test_a_dangling_irreversible_grammar_is_judged_not_refused(capsys: pytest.CaptureFixture[str],
                                                               tmp_path: Path) -> None:
    """No rule marked irreversible is for verify to judge: the grammar compiles."""
    path = tmp_path / "none.gg"
    path.write_text(BASE + "grammar g builds t {\n  A A <=> a - b\n  b A <=> c - d\n}\n")
    rs = load(SourceFile(str(path), path.read_text())).ruleset
    assert [v.message for v in reversal_findings(rs)][0].startswith("no rule is marked irreversible")
    code, found = verdicts(capsys, str(path))
    assert code == 1 and found["single-irreversible"] == "FAIL"
