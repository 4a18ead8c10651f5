"""The trials' random generator: xoshiro256** seeded by splitmix64, as in ``_kernel.c``.

The state is four 64-bit words in a list. The C kernel and the Python twin draw from the same
state, and ASA's broadcasts draw from it between kernel runs, so a trial is one stream.
"""

from __future__ import annotations

__all__ = ["MASK64", "seed_rng", "next_u64", "next_double"]

MASK64 = (1 << 64) - 1
_TWO53 = 2.0 ** -53


def seed_rng(seed: int) -> list[int]:
    """xoshiro256** state from a seed, filled by splitmix64 (as its authors recommend)."""
    x = seed & MASK64
    out = []
    for _ in range(4):
        x = (x + 0x9E3779B97F4A7C15) & MASK64
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        out.append(z ^ (z >> 31))
    if not any(out):  # the all-zero state is the one xoshiro must avoid
        out[0] = 1
    return out


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & MASK64


def next_u64(r: list[int]) -> int:
    """xoshiro256** on the 4-word state ``r`` (updated in place)."""
    result = (_rotl((r[1] * 5) & MASK64, 7) * 9) & MASK64
    t = (r[1] << 17) & MASK64
    r[2] ^= r[0]
    r[3] ^= r[1]
    r[1] ^= r[2]
    r[0] ^= r[3]
    r[2] ^= t
    r[3] = _rotl(r[3], 45)
    return result


def next_double(r: list[int]) -> float:
    """A uniform double in [0, 1) with 53 random bits."""
    return float(next_u64(r) >> 11) * _TWO53
