"""Loading the C kernel safely: the cache folder and library must be the user's own and writable by
no one else, a cached kernel serves without a compiler, ``CC`` must name a compiler, a corrupt
library is rebuilt in place, the cache key follows the compiler and the platform, and the fallback
to Python is one warning line."""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from ggc.errorcodes import BAD_COMPILER, EXIT_USAGE
from ggc.sim.kernel import native
from ggc.sim.kernel.native import CompilerError, Kernel


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A cache folder holding one kernel built here (a build takes a second or two: the tests copy
    it rather than build again)."""
    cache = tmp_path_factory.mktemp("built") / "cache"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GGC_CACHE_DIR", str(cache))
        mp.delenv("CC", raising=False)
        mp.delenv("GGC_SIM_PYTHON", raising=False)
        mp.setattr(native, "_LOADED", {})
        assert native.load() is not None
    return cache


@pytest.fixture
def cache(built: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A private copy of the built cache, used by :func:`native.load` (afresh: nothing memoised)."""
    copy = tmp_path / "cache"
    shutil.copytree(built, copy)
    monkeypatch.setenv("GGC_CACHE_DIR", str(copy))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.delenv("GGC_SIM_PYTHON", raising=False)
    monkeypatch.setattr(native, "_LOADED", {})
    yield copy
    for folder in (copy, *copy.iterdir()):
        if folder.is_dir():
            folder.chmod(0o700)  # so that tmp_path can be removed


@pytest.fixture
def no_compiler(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    empty = tmp_path / "empty-path"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))


def _library(cache: Path) -> Path:
    (lib,) = cache.glob("ggc_kernel_*.so")
    return lib


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line]


def test_a_cached_kernel_is_used_without_a_compiler_on_path(
        cache: Path, no_compiler: None, capsys: pytest.CaptureFixture[str]) -> None:
    kernel = native.load()
    assert kernel is not None and kernel.path == _library(cache)
    assert capsys.readouterr().err == ""


def test_a_cached_kernel_of_another_platform_is_not_used(
        cache: Path, no_compiler: None, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(native.platform, "machine", lambda: "pdp11")
    assert native.load() is None
    (line,) = _warnings(capsys.readouterr().err)
    assert line.startswith("ggc: warning: the C simulation kernel is unavailable: no C compiler")
    assert "GGC_SIM_PYTHON=1" in line


def test_a_library_in_a_group_writable_folder_is_not_loaded(
        cache: Path, no_compiler: None, capsys: pytest.CaptureFixture[str]) -> None:
    cache.chmod(0o770)
    assert native.load() is None
    refusal, fallback = _warnings(capsys.readouterr().err)
    assert refusal.startswith(f"ggc: warning: not using the kernel cache {cache}: it is writable by "
                              "other users")
    assert "Python kernel" in fallback


def test_a_library_in_a_folder_of_another_user_is_not_loaded(
        cache: Path, no_compiler: None, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    owner = os.stat(cache).st_uid
    monkeypatch.setattr(native.os, "getuid", lambda: owner + 4242)  # we are someone else
    assert native.load() is None
    refusal, _ = _warnings(capsys.readouterr().err)
    assert f"{cache}: it is owned by uid {owner}, not by this user" in refusal


def test_a_symlink_to_an_unsafe_folder_is_not_followed(
        cache: Path, tmp_path: Path, no_compiler: None, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    cache.chmod(0o777)
    link = tmp_path / "link"
    link.symlink_to(cache)
    monkeypatch.setenv("GGC_CACHE_DIR", str(link))
    assert native.load() is None
    assert f"not using the kernel cache {link}: it is writable by other users" in capsys.readouterr().err


def test_a_library_writable_by_others_is_not_loaded(
        cache: Path, no_compiler: None, capsys: pytest.CaptureFixture[str]) -> None:
    lib = _library(cache)
    lib.chmod(0o777)
    assert native.load() is None
    refusal, _ = _warnings(capsys.readouterr().err)
    assert refusal.startswith(f"ggc: warning: not loading the cached kernel {lib}: it is writable by "
                              "other users")


def test_a_refused_cache_builds_in_a_private_folder(
        cache: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cache.chmod(0o777)
    kernel = native.load()
    assert kernel is not None and kernel.path.parent != cache
    (line,) = _warnings(capsys.readouterr().err)
    assert "building the C kernel in a private temporary folder" in line
    assert not kernel.path.parent.exists()  # nothing left behind for anyone to replace


def test_cc_that_is_not_a_compiler_is_an_error(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for cc in ("/nonexistent/cc", "false", "'unbalanced"):
        monkeypatch.setenv("CC", cc)
        with pytest.raises(CompilerError) as info:
            native.load()
        assert info.value.diagnostics[0].code == BAD_COMPILER and info.value.exit_code == EXIT_USAGE
        assert f"CC={cc!r} is not an executable C compiler" in str(info.value)
    # It crosses from a worker process to the command intact.
    again = pickle.loads(pickle.dumps(info.value))
    assert isinstance(again, CompilerError) and again.diagnostics == info.value.diagnostics


def test_cc_that_cannot_build_the_kernel_is_an_error(
        cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GGC_CACHE_DIR", str(tmp_path / "other-cache"))  # nothing cached to use
    monkeypatch.setenv("CC", "echo")  # answers --version, builds nothing
    with pytest.raises(CompilerError, match=r"^CC='echo' cannot build the C kernel \(the library "):
        native.load()


def test_cc_is_not_checked_for_the_python_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setenv("GGC_SIM_PYTHON", "1")
    assert native.load() is None


@pytest.mark.parametrize("damage", ["garbage", "truncated", "no-kernel"])
def test_a_corrupt_library_is_rebuilt_in_place(cache: Path, tmp_path: Path, damage: str) -> None:
    lib = _library(cache)
    if damage == "garbage":
        lib.write_bytes(b"not a shared library")
    elif damage == "truncated":
        os.truncate(lib, 64)  # an ELF header and nothing else
    else:  # a library that loads but has not the kernel's functions
        src = tmp_path / "other.c"
        src.write_text("int ggc_other;\n")
        subprocess.run(["cc", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    kernel = native.load()
    assert isinstance(kernel, Kernel) and kernel.path == lib
    assert lib.read_bytes()[:4] == b"\x7fELF" and lib.stat().st_size > 1000
    assert [p.name for p in cache.iterdir() if p.name.startswith(".")] == []  # no temporary left


def test_a_corrupt_library_without_a_compiler_falls_back_to_python(
        cache: Path, no_compiler: None, capsys: pytest.CaptureFixture[str]) -> None:
    _library(cache).write_bytes(b"not a shared library")
    assert native.load() is None
    assert len(_warnings(capsys.readouterr().err)) == 1


def test_the_cache_key_follows_the_compiler_and_the_platform(monkeypatch: pytest.MonkeyPatch) -> None:
    gcc = native._Compiler(("/usr/bin/cc",), "/usr/bin/gcc-12", "cc (Debian 12.2.0-14) 12.2.0")
    names = {native._entry_name(native._key(c)) for c in (
        gcc,
        native._Compiler(("/usr/bin/cc",), "/usr/bin/gcc-13", "cc (Debian 12.2.0-14) 12.2.0"),
        native._Compiler(("/usr/bin/cc",), "/usr/bin/gcc-12", "cc (Debian 12.3.0-1) 12.3.0"),
        native._Compiler(("/usr/bin/cc", "-m32"), "/usr/bin/gcc-12", "cc (Debian 12.2.0-14) 12.2.0"))}
    assert len(names) == 4
    before = native._entry_name(native._key(gcc))
    monkeypatch.setattr(native.platform, "machine", lambda: "aarch64")
    assert native._entry_name(native._key(gcc)) != before
    monkeypatch.setattr(native.sys, "platform", "darwin")
    assert len({before, native._entry_name(native._key(gcc))}) == 2


def test_the_compiler_is_identified_by_its_real_path_and_version() -> None:
    found = native._compiler()
    assert found is not None  # gcc is on every machine of this project's kind
    assert os.path.isabs(found.path) and not os.path.islink(found.path) and found.version


@pytest.mark.parametrize("command", [["simulate", "--trials", "4", "--jobs", "2"],
                                     ["sweep", "--frr", "2,4", "--trials", "2", "--jobs", "2"]])
def test_workers_share_one_fallback_warning(tmp_path: Path, command: list[str]) -> None:
    """Without a compiler, ``--jobs 2`` warns once (the parent loads the kernel before forking)."""
    import sys

    from tests.conftest import GRAMMARS

    env = {k: v for k, v in os.environ.items() if k not in ("CC", "GGC_SIM_PYTHON")}
    env.update(PATH=str(tmp_path), GGC_CACHE_DIR=str(tmp_path / "cache"))
    out = tmp_path / ("r.json" if command[0] == "simulate" else "r.csv")
    proc = subprocess.run([sys.executable, "-m", "ggc", command[0], str(GRAMMARS / "snake5.gg"), *command[1:],
                           "--out", str(out)], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    warnings = [ln for ln in proc.stderr.splitlines() if ln.startswith("ggc: warning:")]
    assert len(warnings) == 1 and "Python kernel" in warnings[0], proc.stderr
