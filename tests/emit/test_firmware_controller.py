"""The module controller ``ggc firmware`` writes: strict C99 (with -Wconversion) for every
grammar and for odd table types, freestanding (no heap, no globals, only <stdint.h>), and the
same files for every rule set."""

from __future__ import annotations

import re
import subprocess

import pytest

from ggc.commands.main import main
from ggc.emit import firmware
from ggc.emit._controller import SOURCES
from ggc.emit.firmware import build_tables
from ggc.pipeline import compile_source, compile_text
from ggc.randtree import random_tree, tree_to_gg
from tests.conftest import GRAMMARS, ROOT
from tests.emit.cbuild import compile_c, write_tables

STRICT = ["-Wconversion", "-c"]

#: A program that steps one module once: the headers are usable from C as documented.
STEP_ONE = """#include "ggc_controller.h"
int main(void)
{
    ggc_config_t cfg;
    ggc_module_t m;
    ggc_hal_in_t in = {0};
    ggc_hal_out_t out;
    ggc_default_config(&cfg);
    ggc_init(&m, 7u, 12345u, &cfg);
    ggc_step(&m, &in, &out);
    return out.drive_new == 1u ? 0 : 1;
}
"""


def _compile_all(directory, tmp_path):
    compile_c(tmp_path / "c.o", [directory / "ggc_controller.c"], STRICT)
    compile_c(tmp_path / "r.o", [directory / "ggc_rules.c"], STRICT)
    (directory / "step.c").write_text(STEP_ONE)
    exe = compile_c(tmp_path / "step", [directory / "step.c", directory / "ggc_controller.c",
                                        directory / "ggc_rules.c"], ["-Wconversion"])
    assert subprocess.run([str(exe)]).returncode == 0


def test_hexapod_controller_compiles_strictly(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "fw"
    assert main(["firmware", "grammars/hexapod.gg", "-o", str(out), "-q"]) == 0
    _compile_all(out, tmp_path)
    header = (out / "ggc_rules.h").read_text()
    # The hexapod's seed claims the room its layout needs round the seed module.
    assert re.search(r"#define GGC_SEED0_EAST [1-9][0-9]*500u", header)


#: Every target of every grammar in grammars/.
TARGETS = [("comb", None), ("deeptree", None), ("hexapod", None), ("klavins", None), ("snake5", None),
           ("snakes", "snake10"),
           ("snakes", "snake20"), ("snakes", "snake100"), ("star", None)]


def test_targets_cover_grammars():
    assert sorted({g for g, _ in TARGETS}) == sorted(p.stem for p in GRAMMARS.glob("*.gg"))


@pytest.mark.parametrize(("name", "target"), TARGETS)
def test_every_grammar_controller_compiles_strictly(name, target, tmp_path):
    rs = compile_source(str(GRAMMARS / f"{name}.gg"), target).ruleset
    write_tables(tmp_path, firmware.convert(build_tables(rs, None)))
    _compile_all(tmp_path, tmp_path)


@pytest.mark.parametrize("case", ["frr-2.5", "snake300", "random30"])
def test_odd_table_types_compile_strictly(case, tmp_path):
    if case == "frr-2.5":
        rs = compile_source(str(GRAMMARS / "star.gg"), frr=2.5).ruleset
    elif case == "snake300":
        rs = compile_text("target s { s[1..300] }").ruleset
    else:
        _, edges = random_tree(30, 7)
        rs = compile_text(tree_to_gg("r30", edges)).ruleset
    write_tables(tmp_path, firmware.convert(build_tables(rs, None)))
    _compile_all(tmp_path, tmp_path)


def test_controller_is_freestanding_and_the_same_for_every_rule_set():
    a = firmware.convert(build_tables(compile_text("target s { s[1..3] }").ruleset, None))
    b = firmware.convert(build_tables(compile_source(str(GRAMMARS / "hexapod.gg")).ruleset, None))
    for name in SOURCES:
        assert a[name] == b[name]
    c = SOURCES["ggc_controller.c"]
    assert re.findall(r"#include [<\"]([^>\"]+)", c) == ["ggc_controller.h", "ggc_rules.h"]
    assert re.findall(r"#include [<\"]([^>\"]+)", SOURCES["ggc_hal.h"]) == ["stdint.h"]
    for call in ("malloc", "calloc", "realloc", "free", "printf", "memcpy", "memset"):
        assert not re.search(rf"\b{call}\s*\(", c), call
    # No globals: every file-scope declaration is a function, a type or a constant.
    for line in c.splitlines():
        if re.match(r"(static |unsigned |int |uint|double )", line) and "(" not in line:
            assert line.startswith("typedef") or "const" in line, line
    # Only fixed-width integer types in the interface: no bare int, short, long or char fields.
    for name in ("ggc_hal.h", "ggc_controller.h"):
        for line in SOURCES[name].splitlines():
            if line.startswith("    ") and line.rstrip().endswith(";") and "(" not in line:
                assert re.match(r"\s+(u?int(8|16|32)_t|ggc_\w+_t) ", line), line
