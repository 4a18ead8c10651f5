"""``ggc compile``: the rules.json written, the overrides, and how outputs are written
(atomically, to stdout, to a device, with the usual permissions)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEXAPOD = str(GRAMMARS / "hexapod.gg")


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_compile_writes_rules(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rules.json"
    code, stdout, err = run(["compile", HEXAPOD, "-o", str(out)], capsys)
    assert code == 0 and stdout == ""
    doc = json.loads(out.read_text())
    assert doc["format"] == "ggc-rules/1"
    assert sum(r["kind"] == "construct" for r in doc["rules"]) == 22
    assert "22 construct" in err and "67 rules" in err


def test_compile_to_stdout_is_byte_identical(capsys: pytest.CaptureFixture[str]) -> None:
    _, a, _ = run(["compile", HEXAPOD, "-o", "-"], capsys)
    _, b, _ = run(["compile", HEXAPOD], capsys)
    assert a == b and a.startswith("{")


def test_overrides(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    code, _, _ = run(["compile", HEXAPOD, "-o", str(out), "--frr", "2.5", "--start", "l6_foot", "-q"], capsys)
    assert code == 0
    doc = json.loads(out.read_text())
    assert doc["settings"]["frr"] == 2.5 and doc["settings"]["start"] == "l6_foot"
    assert doc["rules"][0]["rhs"][0] == "l6_foot:1"


def test_error_leaves_the_old_output_untouched(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rules.json"
    out.write_text("precious")
    bad = tmp_path / "bad.gg"
    bad.write_text("target t { a -- b -- a }")
    code, _, err = run(["compile", str(bad), "-o", str(out)], capsys)
    assert code == 1 and "[duplicate-edge]" in err
    assert out.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.gg", "rules.json"]


def test_unwritable_output_is_an_input_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["compile", HEXAPOD, "-o", str(tmp_path / "no" / "such" / "dir.json")], capsys)
    assert code == 1 and "[output-unwritable]" in err
    code, _, err = run(["compile", HEXAPOD, "-o", str(tmp_path)], capsys)
    assert code == 1 and "it is a directory" in err


def test_compile_refuses_rules_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["compile", "rules.json"], capsys)
    assert code == 2 and "not a rules file" in err


def test_forward_only(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f.json"
    assert run(["compile", HEXAPOD, "--forward-only", "-o", str(out)], capsys)[0] == 0
    doc = json.loads(out.read_text())
    assert all(r["reverse_of"] is None for r in doc["rules"]) and len(doc["rules"]) == 34
    assert doc["meta"] == {"variant": "forward-only"}


def test_writing_to_a_device_keeps_the_device(capsys: pytest.CaptureFixture[str]) -> None:
    import stat

    assert main(["compile", HEXAPOD, "-o", os.devnull, "-q"]) == 0
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode), "os.devnull must stay a character device"


def test_output_gets_the_usual_permissions(tmp_path: Path) -> None:
    import stat

    umask = os.umask(0o022)
    try:
        out = tmp_path / "r.json"
        assert main(["compile", HEXAPOD, "-o", str(out), "-q"]) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o644
    finally:
        os.umask(umask)


def test_stdout_redirected_to_a_string(capsys: pytest.CaptureFixture[str]) -> None:
    import contextlib
    import io

    sink = io.StringIO()
    with capsys.disabled(), contextlib.redirect_stdout(sink):
        assert main(["compile", HEXAPOD, "-o", "-"]) == 0
    assert json.loads(sink.getvalue())["target"]["name"] == "hexapod"


def test_compile_with_layout_fills_every_port(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    assert main(["compile", HEXAPOD, "--layout", "-o", str(out), "-q"]) == 0
    doc = json.loads(out.read_text())
    facing = {"N": "S", "S": "N", "E": "W", "W": "E"}
    ports = doc["target"]["edge_ports"]
    assert len(ports) == 22 and all(facing[a] == b for a, b in ports)
    # The annotations of the source are kept.
    spine = dict(zip(map(tuple, doc["target"]["edges"]), map(tuple, ports)))
    assert spine[("b1", "m1")] == ("E", "W")
    for r in doc["rules"]:
        assert None not in r["ports"] and facing[r["ports"][0]] == r["ports"][1]
