"""Firmware tables: structure, ports from the layout, size, strict C, runtime functions,
golden files, determinism and the CLI."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from ggc import __version__
from ggc.commands.main import main
from ggc.emit import firmware
from ggc.emit.firmware import PORT_NONE, build_tables
from ggc.layout import problem_from_target, solve
from ggc.pipeline import compile_source, compile_text
from ggc.ports import PORTS
from ggc.randtree import random_tree, tree_to_gg
from ggc.sim.model import build_model
from tests.conftest import GOLDEN, GRAMMARS, ROOT, check_golden
from tests.emit.cbuild import compile_c, write_tables

HEXAPOD = GRAMMARS / "hexapod.gg"


@pytest.fixture(scope="module")
def hexapod():
    c = compile_source(str(HEXAPOD))
    layout = solve(problem_from_target(c.ruleset.target))
    return c.ruleset, layout, build_tables(c.ruleset, layout, "grammars/hexapod.gg")


def test_entries_follow_the_scheduler_order(hexapod):
    rs, _, t = hexapod
    code = {lab: i for i, lab in enumerate(rs.labels)}
    assert t.labels[t.free] == "A" and t.free == 0
    # Every (rule, side) exactly once, under the state it needs, in rule order then side.
    seen = []
    for s in range(len(t.labels)):
        block = t.entries[t.first[s]:t.first[s + 1]]
        assert all(e.own == s for e in block)
        keys = [(e.rule, e.role) for e in block]
        assert keys == sorted(keys)
        seen += keys
    assert sorted(seen) == sorted((r.id, side) for r in rs.rules for side in (0, 1))
    for e in t.entries:
        r = rs.rule(e.rule)
        assert code[r.lhs[e.role]] == e.own and code[r.lhs[1 - e.role]] == e.partner
        assert code[r.rhs[e.role]] == e.new_own and code[r.rhs[1 - e.role]] == e.new_partner
        assert e.connected == r.lhs_connected and e.weight == r.weight
        assert e.final == r.irreversible and e.reversal == (r.reverse_of is not None)
    assert t.first[-1] == len(t.entries) == 2 * len(rs.rules)


def test_entries_are_the_sim_model_candidates(hexapod):
    rs, _, t = hexapod
    m = build_model(rs)
    assert tuple(m.labels) == t.labels
    for s in range(len(t.labels)):
        a, k = int(m.cand_start[s]), int(m.cand_count[s])
        sim = [(m.rule_ids[int(m.cand_rule[i])], int(m.cand_side[i])) for i in range(a, a + k)]
        ours = [(e.rule, e.role) for e in t.entries[t.first[s]:t.first[s + 1]]]
        assert ours == sim


def test_led_colours_are_distinct(hexapod):
    _, _, t = hexapod
    assert len(set(t.led)) == len(t.led)
    assert t.led[t.free] == (255, 255, 255)


def test_ports_come_from_the_layout(hexapod):
    rs, layout, t = hexapod
    ports = layout.edge_ports()
    for e in t.entries:
        r = rs.rule(e.rule)
        edge = r.provenance.edge
        assert edge is not None
        pu, pv = ports[edge]
        own, partner = (pu, pv) if e.role == 0 else (pv, pu)
        assert (PORTS[e.own_port], PORTS[e.partner_port]) == (own, partner)
    # The annotated spine: b1.E -- m1.W.
    connect = [e for e in t.entries if e.action == 1 and {rs.rule(e.rule).provenance.edge} == {("b1", "m1")}]
    for e in connect:
        assert (PORTS[e.own_port], PORTS[e.partner_port]) == (("E", "W") if e.role == 0 else ("W", "E"))
    # Without a layout only the annotated edges have ports.
    bare = build_tables(rs, None)
    assert any(e.own_port == PORT_NONE for e in bare.entries)
    assert all((e.own_port == PORT_NONE) == (rs.rule(e.rule).ports[e.role] is None) for e in bare.entries)


def test_hexapod_tables_fit_4k_and_c_agrees(hexapod, tmp_path):
    _, _, t = hexapod
    assert t.table_bytes <= 4096
    write_tables(tmp_path, firmware.convert(t))
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "ggc_rules.h"\n'
        'int main(void) { printf("%lu %u\\n", ggc_table_bytes(), GGC_TABLE_BYTES); return 0; }\n')
    exe = compile_c(tmp_path / "size", [tmp_path / "main.c", tmp_path / "ggc_rules.c"])
    got = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert got == [str(t.table_bytes)] * 2


RUNTIME_TEST = r"""
#include <stdio.h>
#include "ggc_rules.h"
int main(void)
{
    int dx, dy, fails = 0;
    unsigned o, s, e;
    /* Facing north, docking a partner at my E port through its W port: it sits east, facing north. */
    fails += ggc_dock_pose(0u, GGC_PORT_E, GGC_PORT_W, &dx, &dy, &o) != 0 || dx != 1 || dy != 0 || o != 0u;
    /* Facing east (turned clockwise), my N port points east; partner docks with its S port. */
    fails += ggc_dock_pose(1u, GGC_PORT_N, GGC_PORT_S, &dx, &dy, &o) != 0 || dx != 1 || dy != 0 || o != 1u;
    /* Facing south, my E port points west; the partner's N port must point east: it faces west... */
    fails += ggc_dock_pose(2u, GGC_PORT_E, GGC_PORT_N, &dx, &dy, &o) != 0 || dx != -1 || dy != 0 || o != 1u;
    fails += ggc_dock_pose(0u, GGC_PORT_NONE, GGC_PORT_N, &dx, &dy, &o) != -1;
    for (s = 0; s < GGC_NUM_STATES; s++) {
        fails += ggc_state_of_rgb(ggc_led_rgb((ggc_state_t)s)) != (int)s;
        for (e = ggc_first_entry((ggc_state_t)s); e < ggc_end_entry((ggc_state_t)s); e++) {
            ggc_entry_t x = ggc_entry(e);
            int back = ggc_accept(x.partner, x.rule, x.role, (ggc_state_t)s);
            ggc_state_t a = 0, b = 0;
            fails += x.own != s;
            fails += back < 0;
            if (back >= 0) {
                ggc_entry_t y = ggc_entry((unsigned)back);
                fails += y.new_own != x.new_partner || y.new_partner != x.new_own || y.role == x.role;
                fails += y.action != x.action || y.own_port != x.partner_port;
            }
            fails += ggc_apply(e, &a, &b) != x.action || a != x.new_own || b != x.new_partner;
        }
        /* u just below 1 picks the last candidate, u = 0 the first. */
        if (ggc_first_entry((ggc_state_t)s) < ggc_end_entry((ggc_state_t)s)) {
            fails += ggc_choose((ggc_state_t)s, 0.0, 0) != (int)ggc_first_entry((ggc_state_t)s);
            fails += ggc_choose((ggc_state_t)s, 0.9999999999, 0) != (int)ggc_end_entry((ggc_state_t)s) - 1;
        } else {
            fails += ggc_choose((ggc_state_t)s, 0.5, 0) != -1;
        }
    }
    fails += ggc_accept(GGC_FREE_STATE, 9999u, 0u, GGC_FREE_STATE) != -1;
    printf("%d\n", fails);
    return fails != 0;
}
"""


def test_runtime_functions(hexapod, tmp_path):
    _, _, t = hexapod
    write_tables(tmp_path, firmware.convert(t))
    (tmp_path / "rt.c").write_text(RUNTIME_TEST)
    exe = compile_c(tmp_path / "rt", [tmp_path / "rt.c", tmp_path / "ggc_rules.c"], ["-DGGC_STATE_NAMES"])
    proc = subprocess.run([str(exe)], capture_output=True, text=True)
    assert proc.stdout.strip() == "0" and proc.returncode == 0


def test_choose_reversals_only(tmp_path):
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    t = build_tables(rs, None)
    write_tables(tmp_path, firmware.convert(t))
    (tmp_path / "rv.c").write_text(
        '#include <stdio.h>\n#include "ggc_rules.h"\nint main(void) {\n'
        '  unsigned s; int bad = 0;\n'
        '  for (s = 0; s < GGC_NUM_STATES; s++) { int e = ggc_choose((ggc_state_t)s, 0.5, 1);\n'
        '    if (e >= 0 && !ggc_entry((unsigned)e).reversal) bad++; }\n'
        '  printf("%d\\n", bad); return bad; }\n')
    exe = compile_c(tmp_path / "rv", [tmp_path / "rv.c", tmp_path / "ggc_rules.c"])
    assert subprocess.run([str(exe)], capture_output=True, text=True).stdout.strip() == "0"


@pytest.mark.parametrize("case", ["frr-2.5", "snake300", "random30"])
def test_other_rule_sets_compile_strictly(case, tmp_path):
    if case == "frr-2.5":
        rs = compile_source(str(GRAMMARS / "star.gg"), frr=2.5).ruleset
    elif case == "snake300":
        rs = compile_text("target s { s[1..300] }").ruleset
    else:
        _, edges = random_tree(30, 7)
        rs = compile_text(tree_to_gg("r30", edges)).ruleset
    t = build_tables(rs, None)
    write_tables(tmp_path, firmware.convert(t))
    (tmp_path / "m.c").write_text('#include "ggc_rules.h"\nint main(void) { return ggc_choose(0, 0.5, 0) < 0; }\n')
    compile_c(tmp_path / "m", [tmp_path / "m.c", tmp_path / "ggc_rules.c"])
    header = firmware.convert(t)["ggc_rules.h"]
    if case == "frr-2.5":
        assert "typedef double ggc_weight_t;" in header
    if case == "snake300":
        assert "typedef uint16_t ggc_state_t;" in header and "typedef uint16_t ggc_rule_t;" in header


def test_golden_hexapod(tmp_path, update_golden, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "fw"
    assert main(["firmware", "grammars/hexapod.gg", "-o", str(out), "-q"]) == 0
    for name in ("ggc_rules.h", "firmware.json"):
        check_golden(GOLDEN / f"hexapod.{name}",
                     (out / name).read_text(encoding="utf-8"), update_golden)


def test_header_names_source_and_version(hexapod):
    _, _, t = hexapod
    files = firmware.convert(t)
    assert sorted(files) == ["firmware.json", "ggc_controller.c", "ggc_controller.h", "ggc_hal.h",
                             "ggc_rules.c", "ggc_rules.h", "size.txt"]
    assert files["size.txt"].startswith(f"ggc {__version__} firmware tables for target 'hexapod' "
                                        "(from grammars/hexapod.gg)\n")
    for name in ("ggc_rules.h", "ggc_rules.c"):
        assert f"Generated by ggc {__version__} from grammars/hexapod.gg" in files[name]
    doc = json.loads(files["firmware.json"])
    assert doc["generator"] == f"ggc {__version__}" and doc["source"] == "grammars/hexapod.gg"
    assert doc["table_bytes"] == t.table_bytes and len(doc["entries"]) == len(t.entries)


def test_cli_firmware_deterministic_and_complete(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["firmware", "grammars/hexapod.gg", "-o", str(a)]) == 0
    err = capsys.readouterr().err
    assert "bytes per module" in err
    assert main(["firmware", "grammars/hexapod.gg", "-o", str(b), "-q"]) == 0
    names = sorted(os.listdir(a))
    assert names == ["firmware.json", "ggc_controller.c", "ggc_controller.h", "ggc_hal.h", "ggc_rules.c",
                     "ggc_rules.h", "layout.json", "size.txt"]
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    compile_c(tmp_path / "obj.o", [a / "ggc_rules.c"], ["-c"])


def test_cli_firmware_from_rules_json(tmp_path):
    rules = tmp_path / "rules.json"
    assert main(["compile", str(HEXAPOD), "-o", str(rules), "-q"]) == 0
    out = tmp_path / "fw"
    assert main(["firmware", str(rules), "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "firmware.json").read_text())
    assert doc["ports_from_layout"] is True
    assert all(e["own_port"] is not None for e in doc["entries"])
    assert main(["firmware", str(rules), "-o", str(tmp_path / "nl"), "-q", "--no-layout"]) == 0
    assert not (tmp_path / "nl" / "layout.json").exists()


def test_cli_firmware_reports_impossible_layout(tmp_path, capsys):
    src = "target bad {\n  r -- a -- a1\n  r -- b -- b1\n  r -- c -- c1\n  r -- d -- d1\n" \
          "  a -- a2\n  a -- a3\n  b -- b2\n  b -- b3\n  c -- c2\n  c -- c3\n  d -- d2\n  d -- d3\n}\n"
    path = tmp_path / "bad.gg"
    path.write_text(src)
    assert main(["firmware", str(path), "-o", str(tmp_path / "fw")]) == 1
    err = capsys.readouterr().err
    assert "[layout-impossible]" in err and f"{path}:2:" in err
    assert main(["firmware", str(path), "-o", str(tmp_path / "fw"), "--no-layout", "-q"]) == 0


def test_json_matches_tables(hexapod):
    _, _, t = hexapod
    doc = json.loads(firmware.convert(t)["firmware.json"])
    for e, d in zip(t.entries, doc["entries"]):
        assert (d["own"], d["rule"], d["role"], d["partner"], d["new_own"], d["new_partner"]) == \
               (e.own, e.rule, e.role, e.partner, e.new_own, e.new_partner)
    for i, s in enumerate(doc["states"]):
        assert s["first"] == t.first[i] and s["count"] == t.first[i + 1] - t.first[i]
