"""The argparse ``type=`` functions of ggc's options: each turns an option's text into its value
or raises ``argparse.ArgumentTypeError`` with a message that says what is expected (argparse
reports it as ``ggc COMMAND: error: argument --OPTION: MESSAGE [usage]``, exit 2)."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from typing import TypeVar

from ggc.ports import PORTS

__all__ = [
    "positive_number",
    "positive_int",
    "seed_int",
    "probability",
    "seconds",
    "orientation",
    "comma_list",
    "frr_or_range",
    "analysis_modules",
]

T = TypeVar("T")


def positive_number(text: str) -> float | int:
    """A positive finite number, kept an int when written as one."""
    try:
        value: float | int = int(text)
    except ValueError:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not value > 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a positive number, not {text}")
    return value


def _whole(text: str) -> int:
    # Far above any count or seed (2^64 has 20 digits) and far below Python's 4,300-digit limit.
    if len(text.strip().lstrip("+-")) > 30:
        raise argparse.ArgumentTypeError(f"a whole number of {len(text.strip()):,} digits is more "
                                         "than ggc can use")
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None


def positive_int(text: str) -> int:
    """A whole number ≥ 1 (counts: trials, modules, states)."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {text}")
    return value


def seed_int(text: str) -> int:
    """A random seed, a whole number ≥ 0."""
    value = _whole(text)
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"a seed is a whole number from 0 to 2^64 - 1, not {text}")
    return value


def probability(text: str) -> float:
    """A probability in [0, 1]."""
    try:
        p = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not 0.0 <= p <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability is in [0, 1], not {text}")
    return p


def seconds(text: str) -> float:
    """A time limit in seconds, 0 or more."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not value >= 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds, 0 or more, not {text}")
    return value


def orientation(text: str) -> tuple[str, str]:
    """``MODULE=D``: the direction D (a port name) that module MODULE's N port faces."""
    mod, sep, value = text.partition("=")
    if not sep or not mod or value not in PORTS:
        raise argparse.ArgumentTypeError(f"'{text}': write MODULE=D with D one of {' '.join(PORTS)}")
    return mod, value


def comma_list(kind: Callable[[str], T]) -> Callable[[str], list[T]]:
    """A comma-separated list of at least one ``kind`` value (empty items are skipped)."""
    def parse(text: str) -> list[T]:
        values = [kind(part) for part in text.split(",") if part.strip()]
        if not values:
            raise argparse.ArgumentTypeError("give at least one value (comma-separated)")
        return values
    return parse


def frr_or_range(text: str) -> tuple[float, float | None]:
    """``M`` (a positive number) or ``A..B`` (integers, 1 <= A <= B) as (M, None) or (A, B)."""
    m = re.fullmatch(r"\s*(\d+)\s*\.\.\s*(\d+)\s*", text)
    if m:
        a, b = int(m.group(1)), int(m.group(2))
        if a < 1 or b < a:
            raise argparse.ArgumentTypeError(f"an FRR range A..B needs 1 <= A <= B, not {text}")
        return float(a), float(b)
    value = positive_number(text)
    return float(value), None


def analysis_modules(text: str) -> int:
    """A whole number ≥ 2: the exact analysis needs two modules to join."""
    k = _whole(text)
    if k < 2:
        raise argparse.ArgumentTypeError(f"the analysis needs at least 2 modules, not {text}")
    return k
