"""The README's tour runs as written, top to bottom, in a fresh directory.

The tour is the ``sh`` block under "A short tour": one command line per line, with a comment
after ``#``. The fast tests read it: every output is named once, every ``--out-dir`` folder is
made before it is used, counts in the comments are counts of the rules' kinds. The slow test
runs it, line by line, in a new directory holding only a copy of grammars/: each line exits
as its comment says, writes what it names, writes no file another line wrote, and prints the
counts its comment states.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from ggc.rules.ir import RuleKind
from tests.conftest import GRAMMARS, ROOT

#: Options whose value is a file or folder the command writes ("-" is stdout).
OUTPUT_OPTIONS = frozenset({"-o", "--out", "--plot", "--animate", "--draw", "--out-dir"})
#: "22 construct": a count and what it counts, as a comment states it.
COUNT = re.compile(r"\b(\d+) ([a-z][a-z-]*)")


@dataclass(frozen=True, slots=True)
class Step:
    """One line of the tour: its line number in README.md, the command line and its comment."""

    line: int
    command: str
    comment: str

    def commands(self) -> list[list[str]]:
        """The simple commands of the line (split at ``;`` and ``&&``), as argument lists."""
        return [shlex.split(part) for part in re.split(r";|&&", self.command) if part.strip()]

    def outputs(self) -> list[str]:
        """The files and folders the line's options name as outputs (stdout left out)."""
        out = []
        for argv in self.commands():
            for option, value in zip(argv, argv[1:]):
                if option in OUTPUT_OPTIONS and value != "-":
                    out.append(value.rstrip("/"))
        return out


def tour() -> list[Step]:
    """The tour's lines, in order."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    start = lines.index("## A short tour")
    fence = next(i for i in range(start, len(lines)) if lines[i].startswith("```"))
    assert lines[fence] == "```sh", "the tour is an sh block"
    steps = []
    for i in range(fence + 1, len(lines)):
        if lines[i].startswith("```"):
            break
        command, _, comment = lines[i].partition(" #")
        if command.strip():
            steps.append(Step(i + 1, command.strip(), comment.strip()))
    return steps


def test_the_tour_is_there() -> None:
    steps = tour()
    assert len(steps) >= 20 and steps[0].command.startswith("ggc compile ")


def test_every_output_of_the_tour_is_named_once() -> None:
    first: dict[str, Step] = {}
    for step in tour():
        for name in step.outputs():
            assert name not in first, (f"README.md:{step.line} writes {name}, which README.md:"
                                       f"{first[name].line} already wrote: give it its own name")
            first[name] = step


def test_every_out_dir_folder_is_made_before_it_is_used() -> None:
    made: set[str] = set()
    for step in tour():
        for argv in step.commands():
            if argv[0] == "mkdir":
                made.update(a.rstrip("/") for a in argv[1:] if not a.startswith("-"))
            for option, value in zip(argv, argv[1:]):
                if option == "--out-dir":
                    assert value.rstrip("/") in made, (f"README.md:{step.line}: --out-dir {value} "
                                                       "is not made first (mkdir -p)")


def test_counts_in_the_comments_are_counts_of_the_rules_kinds() -> None:
    kinds = {k.value for k in RuleKind}
    for step in tour():
        if step.commands()[0][:2] != ["ggc", "compile"]:
            continue
        for _, word in COUNT.findall(step.comment):
            assert word in kinds | {"rules", "modules"}, (
                f"README.md:{step.line}: '{word}' is not a kind of rule ({', '.join(sorted(kinds))})")


def _files(root: Path) -> dict[str, str]:
    """Every file under root but grammars/, by relative path, with a hash of its bytes."""
    out = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and not rel.startswith("grammars/"):
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.mark.slow
def test_the_tour_runs_top_to_bottom_in_a_fresh_directory(tmp_path: Path) -> None:
    if shutil.which("dot") is None:
        pytest.skip("the tour draws .svg files, which need Graphviz's dot")
    shutil.copytree(GRAMMARS, tmp_path / "grammars")
    # The ggc of this interpreter first on PATH: the console script sits beside it.
    env = {**os.environ, "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")}
    written_by: dict[str, Step] = {}
    before = _files(tmp_path)
    for step in tour():
        proc = subprocess.run(["bash", "-c", step.command], cwd=tmp_path, env=env, capture_output=True,
                              text=True, timeout=900)
        where = f"README.md:{step.line}: {step.command}"
        expected = 1 if "FAIL" in step.comment else 0
        assert proc.returncode == expected, f"{where}: exit {proc.returncode}\n{proc.stderr[-2000:]}"
        assert "Traceback" not in proc.stderr, where
        for name in step.outputs():
            assert (tmp_path / name).exists(), f"{where}: {name} was not written"
        after = _files(tmp_path)
        for rel in (r for r, digest in after.items() if before.get(r) != digest):
            assert rel not in written_by, f"{where} overwrites {rel}, written by README.md:{written_by[rel].line}"
            written_by[rel] = step
        before = after
        for number, word in COUNT.findall(step.comment):
            if step.commands()[0][:2] == ["ggc", "compile"]:
                assert f"{number} {word}" in proc.stdout + proc.stderr, f"{where}: the comment says {number} {word}"
