"""Writing outputs (ggc/output.py): a full disk, a folder name, or an output that would replace an
input are clear errors that leave every file as it was, from every command."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.diagnostics import GgcError
from ggc.inputs import guarding_inputs, read_source
from ggc.output import write_output
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
FULL = "/dev/full"


@pytest.mark.skipif(not os.path.exists(FULL), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("argv", [
    ["compile", HEX, "-o", FULL],
    ["layout", HEX, "-o", FULL],
    ["simulate", HEX, "--trials", "2", "-o", FULL],
    ["export", HEX, "--bngl", "-o", FULL],
    ["compile", HEX, "-o", "-"],
])
def test_a_full_disk_is_an_output_error(argv: list[str], capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    if argv[-1] == "-":
        full = open(FULL, "w", encoding="utf-8")  # closed below
        monkeypatch.setattr("sys.stdout", full)
    try:
        assert main(argv) == 1
    finally:
        if argv[-1] == "-":
            monkeypatch.undo()
            try:
                full.close()
            except OSError:  # what the failed write left in its buffer cannot be flushed either
                pass
    err = capsys.readouterr().err
    assert "No space left on device [output-unwritable]" in err and "internal error" not in err


def test_a_folder_name_is_refused_and_nothing_is_made(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "newdir"
    assert main(["compile", HEX, "-o", f"{out}/"]) == 1
    assert "it names a folder; give a file name [output-unwritable]" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_an_output_that_would_replace_the_input_is_refused(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "hex.gg"
    shutil.copy(HEX, src)
    before = src.read_bytes()
    link = tmp_path / "link.gg"
    link.symlink_to(src)
    for target in (str(src), str(link), os.path.relpath(src)):
        assert main(["compile", str(src), "-o", target]) == 2
        assert "[output-is-input]" in capsys.readouterr().err
    assert src.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hex.gg", "link.gg"]  # no temporary left
    # Another file is fine, and the same file can be written again by a later command.
    assert main(["compile", str(src), "-o", str(tmp_path / "r.json")]) == 0
    assert main(["compile", str(src), "-o", str(tmp_path / "r.json")]) == 0


def test_the_guard_is_the_command_layers_only(tmp_path: Path) -> None:
    """Library callers may read a file and write it back; inside a command they may not."""
    path = tmp_path / "a.gg"
    path.write_text("target t { a -- b }\n", encoding="utf-8")
    read_source(str(path))
    write_output(str(path), "target t { a -- b -- c }\n")
    with guarding_inputs():
        read_source(str(path))
        with pytest.raises(GgcError, match="input of this command"):
            write_output(str(path), "x")
    assert path.read_text(encoding="utf-8") == "target t { a -- b -- c }\n"


def test_a_failure_while_writing_a_multi_file_output_leaves_every_old_file(tmp_path: Path) -> None:
    from ggc.output import write_outputs

    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a", encoding="utf-8")
    b.write_text("old b", encoding="utf-8")

    def failing() -> Iterator[str]:
        yield "new b, first half"
        raise OSError(28, "No space left on device")

    with pytest.raises(GgcError, match="No space left on device"):
        write_outputs({str(a): "new a", str(b): failing()})
    assert a.read_text(encoding="utf-8") == "old a" and b.read_text(encoding="utf-8") == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
    write_outputs({str(a): "new a", str(b): "new b"})
    assert a.read_text(encoding="utf-8") == "new a" and b.read_text(encoding="utf-8") == "new b"


def test_sigterm_ends_a_command_with_143_and_leaves_nothing(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    proc = subprocess.Popen([sys.executable, "-m", "ggc", "simulate", HEX, "--trials", "1000000",
                             "--seed", "1", "-q", "-o", str(out)], cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "ggc: terminated" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_sigterm_while_writing_removes_the_temporary(tmp_path: Path) -> None:
    from ggc.commands.main import Terminated, _terminate

    previous = signal.signal(signal.SIGTERM, _terminate)
    out = tmp_path / "r.json"
    out.write_text("old", encoding="utf-8")

    def chunks() -> Iterator[str]:
        yield "{"
        os.kill(os.getpid(), signal.SIGTERM)
        yield "}"

    try:
        with pytest.raises(Terminated):
            write_output(str(out), chunks())
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert out.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
