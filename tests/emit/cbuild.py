"""Compiling generated C in tests: gcc with the strictest flags the issue asks for."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
HERE = Path(__file__).resolve().parent


def gcc() -> str:
    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("gcc is not installed: the C tables cannot be compiled here")
    return cc


def compile_c(out: Path, sources: list[Path], extra: list[str] | None = None) -> Path:
    """Compile and link ``sources`` into ``out`` (fails the test with gcc's messages)."""
    proc = subprocess.run([gcc(), *CFLAGS, "-O1", *(extra or []), "-o", str(out), *map(str, sources)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, f"gcc failed:\n{proc.stderr}"
    assert proc.stderr == "", f"gcc warned:\n{proc.stderr}"
    return out


def write_tables(directory: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (directory / name).write_text(text, encoding="utf-8")


def harness(directory: Path) -> Path:
    shutil.copy(HERE / "harness.c", directory / "harness.c")
    return compile_c(directory / "harness", [directory / "harness.c", directory / "ggc_rules.c"])


def xoshiro_uniforms(seed: int):
    """The random stream of ggc/sim, written out again here: xoshiro256** seeded by
    splitmix64, doubles with 53 random bits."""
    mask = (1 << 64) - 1
    x = seed & mask
    s = []
    for _ in range(4):
        x = (x + 0x9E3779B97F4A7C15) & mask
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        s.append(z ^ (z >> 31))
    if not any(s):
        s[0] = 1

    def rotl(v: int, k: int) -> int:
        return ((v << k) | (v >> (64 - k))) & mask

    while True:
        result = (rotl((s[1] * 5) & mask, 7) * 9) & mask
        t = (s[1] << 17) & mask
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        yield float(result >> 11) * 2.0 ** -53
