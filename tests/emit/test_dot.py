"""ggc draw: DOT with pip alone, SVG/PNG through Graphviz, a clear error without it."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.emit import dot
from ggc.pipeline import compile_source
from tests.conftest import GRAMMARS

HEXAPOD = str(GRAMMARS / "hexapod.gg")


def test_dot_shows_target_and_grouped_rules(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "hex.dot"
    assert main(["draw", HEXAPOD, "-o", str(out)]) == 0
    text = out.read_text()
    rs = compile_source(HEXAPOD).ruleset
    assert "cluster_target" in text and "cluster_rules" in text
    for node, label in zip(rs.target.nodes, rs.target.final_labels or ()):
        assert f'"{node}\\n{label}"' in text or f"{node}\\n{label}" in text
    assert 'headlabel=W taillabel=E' in text  # the spine's ports
    # One box per forward rule, holding it and its reversal, chained in growth order.
    for f in rs.forward_rules:
        assert f"\trule{f.id} [label=<" in text or f"\t\trule{f.id} [label=<" in text
    assert text.count("(reverses r") == len(rs.reversal_rules)
    assert text.count("irreversible") == 1
    assert text.index(f"rule{rs.forward_rules[0].id} ") < text.index(f"rule{rs.forward_rules[-1].id} ")


def test_dot_is_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a.dot", tmp_path / "b.dot"
    assert main(["draw", HEXAPOD, "-o", str(a), "--what", "rules"]) == 0
    assert main(["draw", HEXAPOD, "-o", str(b), "--what", "rules"]) == 0
    assert a.read_bytes() == b.read_bytes()


def test_draw_reads_rules_json(tmp_path: Path) -> None:
    rules = tmp_path / "r.json"
    assert main(["compile", HEXAPOD, "-o", str(rules), "-q"]) == 0
    out = tmp_path / "t.dot"
    assert main(["draw", str(rules), "-o", str(out), "--what", "target"]) == 0
    assert out.read_bytes() == dot.convert(compile_source(HEXAPOD).ruleset, what="target")


@pytest.mark.skipif(shutil.which("dot") is None and not os.environ.get("CI"),
                    reason="Graphviz's dot is not installed (.ci/run installs it, and CI never skips)")
@pytest.mark.parametrize("ext, magic", [("svg", b"<?xml"), ("png", b"\x89PNG")])
def test_rendered_pictures(tmp_path: Path, ext: str, magic: bytes) -> None:
    out = tmp_path / f"hex.{ext}"
    assert main(["draw", HEXAPOD, "-o", str(out)]) == 0
    assert out.read_bytes().startswith(magic)


def test_missing_graphviz_says_how_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no dot here
    out = tmp_path / "hex.svg"
    assert main(["draw", HEXAPOD, "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "[graphviz-missing]" in err and "apt-get install graphviz" in err
    assert not out.exists()


def test_what_picks_the_target_the_rules_or_both() -> None:
    rs = compile_source(HEXAPOD).ruleset
    target = dot.convert(rs, what="target").decode()
    rules = dot.convert(rs, what="rules").decode()
    both = dot.convert(rs).decode()
    assert target.startswith("graph hexapod {") and "t_b1" in target and "rule1 " not in target
    assert rules.startswith("graph hexapod_rules {") and "rule1 " in rules and "t_b1" not in rules
    assert "cluster_target" in both and "cluster_rules" in both
    assert "cluster_" not in target + rules
