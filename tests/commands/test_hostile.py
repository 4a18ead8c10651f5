"""Hostile and extreme inputs end in a clear error with its code, never an internal error: each
case here was once a crash (exit 70), an unbounded allocation or a silent wrong success."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.diagnostics import Diagnostic, GgcError
from ggc.layout.solver import LayoutError
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
BIG = "9" * 5000


@pytest.fixture(scope="module")
def rules(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    out = tmp_path_factory.mktemp("rules") / "r.json"
    assert main(["compile", HEX, "-o", str(out), "-q"]) == 0
    return dict(json.loads(out.read_text(encoding="utf-8")))


def _write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _edge(doc: dict[str, object], value: object) -> str:
    target = dict(doc["target"])  # type: ignore[call-overload]
    target["edges"] = [value, *target["edges"][1:]]
    return json.dumps({**doc, "target": target})


CASES = {
    "target edge is a list": (lambda d: _edge(d, [["b1"], "m1"]), "rules.json", "[bad-rules]", 1),
    "target edge is an object": (lambda d: _edge(d, [{"b1": 1}, "m1"]), "rules.json", "[bad-rules]", 1),
    "5,000-digit number in JSON": (lambda d: json.dumps(d).replace('"frr": 6', f'"frr": {BIG}', 1),
                                   "rules.json", "[bad-json]", 1),
    "JSON nested 100,000 deep": (lambda d: "[" * 100_000 + "]" * 100_000, "rules.json", "[bad-json]", 1),
    "target with a cycle": (lambda d: _edge(d, list(d["target"]["edges"][1])), "rules.json",  # type: ignore[index]
                            "[bad-rules]", 1),
    "target missing an edge": (lambda d: json.dumps({**d, "target": {**d["target"],  # type: ignore[dict-item]
                                                                   "edges": d["target"]["edges"][1:],  # type: ignore[index]
                                                                   "edge_ports": []}}),
                               "rules.json", "[bad-rules]", 1),
    "5,000-digit .gg setting": (lambda d: f"target t {{ frr = {BIG}\n a -- b }}\n", "t.gg",
                                "[number-too-large]", 1),
    "30-digit range bound": (lambda d: "target t { s[1..%s] }\n" % ("9" * 30), "t.gg", "[number-too-large]", 1),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("command", ["verify", "simulate", "analyze", "export", "firmware"])
def test_bad_input_files(case: str, command: str, rules: dict[str, object], tmp_path: Path,
                         capsys: pytest.CaptureFixture[str]) -> None:
    make, name, code, status = CASES[case]
    path = _write(tmp_path, name, make(rules))
    extra = {"simulate": ["--trials", "1", "-o", str(tmp_path / "s.json")], "export": ["--bngl"],
             "firmware": ["-o", str(tmp_path / "fw"), "--no-layout"]}.get(command, [])
    assert main([command, path, *extra]) == status
    err = capsys.readouterr().err
    assert code in err and "internal error" not in err and "Traceback" not in err


@pytest.mark.parametrize("argv,code", [
    (["layout", HEX, "--optimise-time", "inf"], "[usage]"),
    (["sweep", HEX, "--frr", "", "--trials", "1", "--out", "s.csv"], "[usage]"),
    (["simulate", HEX, "--seed", str(2**64)], "[usage]"),
    (["simulate", HEX, "--seed", BIG], "[usage]"),
    (["simulate", HEX, "--trials", BIG], "[usage]"),
    (["simulate", HEX, "--max-time", "1e300", "--trials", "1"], "[run-too-large]"),
    (["simulate", HEX, "--asa", "--msi", "1e-300", "--trials", "1"], "[run-too-large]"),
    (["simulate", HEX, "--asa", "--msi", "1e-300", "--trials", "1", "--engine", "ssa"], "[run-too-large]"),
    (["analyze", HEX, "--curve-points", "1000000000"], "[usage]"),
    (["analyze", HEX, "--frr", "1..1000000000"], "[usage]"),
    (["simulate", HEX, "--modules", "1000000000", "--trials", "1"], "[run-too-large]"),
    (["simulate", HEX, "--modules", "1000000000", "--trials", "1", "--engine", "ssa"], "[run-too-large]"),
    (["simulate", HEX, "--modules", "1000000000", "--trials", "1", "--engine", "kinematic"], "[run-too-large]"),
    (["simulate", HEX, "--modules", "1000000000", "--trials", "4", "--jobs", "2"], "[run-too-large]"),
    (["simulate", HEX, "--trials", "1000000000"], "[run-too-large]"),
    (["sweep", HEX, "--frr", "6", "--trials", "1000000000", "--out", "s.csv"], "[run-too-large]"),
    (["experiment", "fig5.2", "--trials", "1000000000", "--out-dir", "."], "[run-too-large]"),
    (["--memory-limit", "1K", "simulate", HEX, "--trials", "2"], "[run-too-large]"),
    (["--memory-limit", "lots", "simulate", HEX], "[usage]"),
    (["analyze", HEX, "--modules", "1000000000"], "[usage]"),
    (["verify", HEX, "--modules", "1000000000"], "[usage]"),
    (["export", HEX, "--bngl", "--modules", "1000000000"], "[usage]"),
    (["export", HEX, "--prism", "--modules", "1000000000"], "[usage]"),
    (["export", HEX, "--jani", "--modules", "1000000000"], "[usage]"),
    (["verify", HEX, "--modules", "23..1000000000"], "[usage]"),
])
def test_extreme_options_are_refused_before_anything_runs(argv: list[str], code: str, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert code in err and "internal error" not in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_errors_cross_process_boundaries_whole() -> None:
    """--jobs workers send their GgcError to the command pickled: every subclass survives."""
    plain = GgcError([Diagnostic("one", "usage"), Diagnostic("two", "cycle")])
    layout = LayoutError(Diagnostic("no room", "layout-impossible"), timed_out=True)
    for err in (plain, layout):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and back.diagnostics == err.diagnostics
        assert back.exit_code == err.exit_code and str(back) == str(err)
    assert pickle.loads(pickle.dumps(layout)).timed_out


@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_devices_and_pipes_are_not_read(special: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    if special == "fifo":
        special = str(tmp_path / "in.gg")
        os.mkfifo(special)  # nobody writes it: reading would wait forever
    elif not os.path.exists(special):
        pytest.skip(f"{special} does not exist here")
    assert main(["compile", special, "-o", str(tmp_path / "r.json")]) == 1
    err = capsys.readouterr().err
    assert "is not a regular file" in err and "[file-unreadable]" in err
    assert not (tmp_path / "r.json").exists()


def test_the_largest_seed_is_accepted(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    assert main(["simulate", str(GRAMMARS / "snake5.gg"), "--seed", str(2**64 - 1), "-q", "-o", str(out)]) == 0
    assert json.loads(out.read_text(encoding="utf-8"))["parameters"]["seed"] == 2**64 - 1


def test_rates_beyond_double_precision_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, "t.gg", "target t { frr = 1e308\n a -- b }\n")
    assert main(["analyze", path]) == 1
    err = capsys.readouterr().err
    assert "[solver-failed]" in err and "overflow" in err and "RuntimeWarning" not in err


def test_the_module_limit_counts_modules_not_mentions(monkeypatch: pytest.MonkeyPatch) -> None:
    # A chain written edge by edge mentions every inner module twice: it is as large as its
    # modules, not its mentions (1,050,000 modules written so were refused as over 2,000,000).
    from ggc.dsl import lower
    from ggc.pipeline import compile_text

    chain = "target t {\n" + "".join(f"  m{i} -- m{i + 1}\n" for i in range(5)) + "}\n"
    monkeypatch.setattr(lower, "MAX_MODULES", 6)
    assert len(compile_text(chain, "t.gg").tree.nodes) == 6
    monkeypatch.setattr(lower, "MAX_MODULES", 5)
    with pytest.raises(GgcError, match="more than 5 modules"):
        compile_text(chain, "t.gg")


@pytest.mark.parametrize("argv", [
    ["firmware", HEX, "-o", "", "--no-layout"],
    ["firmware", HEX, "-o", "9" * 5000, "--no-layout"],
    ["verify", HEX, "--trace-dot", ""],
    ["verify", HEX, "--trace-dot", "/proc/ggc-trace"],
])
def test_output_folders_that_cannot_be_made_are_named(argv: list[str], tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "[output-unwritable]" in err and "cannot create" in err and "internal error" not in err


def test_firmware_refuses_rule_ids_its_messages_cannot_carry(rules: dict[str, object], tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    # Rule ids need not be 1…n (a hand-edited rules.json), but the controller's messages carry
    # rule numbers in 16 bits: larger ids used to be truncated silently in the C tables.
    doc = json.loads(json.dumps(rules))
    old, new = doc["rules"][0]["id"], 70_000
    doc["rules"][0]["id"] = new
    for r in doc["rules"]:
        if r.get("reverse_of") == old:
            r["reverse_of"] = new
    path = _write(tmp_path, "r.json", json.dumps(doc))
    assert main(["firmware", path, "-o", str(tmp_path / "fw"), "--no-layout", "-q"]) == 1
    assert "[firmware-too-large]" in capsys.readouterr().err
    assert not (tmp_path / "fw").exists()


def test_rule_ids_beyond_32_bits_are_located_errors(rules: dict[str, object], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    doc = json.loads(json.dumps(rules))
    doc["rules"][0]["id"] = 2**40
    path = _write(tmp_path, "r.json", json.dumps(doc))
    assert main(["verify", path]) == 1
    assert "is above 2,147,483,647, the largest rule id [bad-rules]" in capsys.readouterr().err


def test_export_defaults_that_need_the_exact_time_report_its_failure(rules: dict[str, object], tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    doc = json.loads(json.dumps(rules))
    doc["rules"][0]["weight"] = 1e308
    path = _write(tmp_path, "r.json", json.dumps(doc))
    assert main(["export", path, "--bngl"]) == 1
    err = capsys.readouterr().err
    assert "[solver-failed]" in err and "--t-end" in err
