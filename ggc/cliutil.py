"""What every ggc subcommand shares: exit codes, argument types, reading a .gg or rules.json
input with the CLI's overrides, and writing an output file atomically.

A subcommand module exposes ``register(subparsers)``; its ``func(args, sources) -> int`` raises
:class:`~ggc.diagnostics.GgcError` for bad input and :class:`UsageError` for bad usage. ``sources``
collects every file read, so that ``ggc.cli`` can quote the offending line of a diagnostic.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

from ggc.diagnostics import SourceFile, UsageError
from ggc.dsl.parser import read_source
from ggc.errorcodes import EXIT_INPUT, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE
from ggc.output import write_output
from ggc.pipeline import LayoutSettings, Loaded, load

__all__ = [
    "EXIT_OK",
    "EXIT_INPUT",
    "EXIT_USAGE",
    "EXIT_INTERNAL",
    "UsageError",
    "ArgParser",
    "positive_number",
    "positive_int",
    "seed_int",
    "probability",
    "add_input_options",
    "check_directory",
    "load_input",
    "write_output",
]


class ArgParser(argparse.ArgumentParser):
    """argparse with ggc's usage-error format (``… [usage]``, exit 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message} [usage]\n")
        raise SystemExit(EXIT_USAGE)


def positive_number(text: str) -> float | int:
    """argparse type: a positive finite number, kept an int when written as one."""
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
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None


def positive_int(text: str) -> int:
    """argparse type: a whole number ≥ 1 (counts: trials, modules, states)."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {text}")
    return value


def seed_int(text: str) -> int:
    """argparse type: a random seed, a whole number ≥ 0."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is a whole number >= 0, not {text}")
    return value


def probability(text: str) -> float:
    """argparse type: a probability in [0, 1]."""
    try:
        p = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not 0.0 <= p <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability is in [0, 1], not {text}")
    return p


def add_input_options(p: argparse.ArgumentParser, frr: bool = True) -> None:
    """The options that pick and adjust a .gg target: --target, --frr, --start."""
    p.add_argument("--target", metavar="NAME", help="which target of a .gg file (default: its only one)")
    if frr:
        p.add_argument("--frr", type=positive_number, metavar="M",
                       help="Forward Reaction Rate: weight of forward rules (overrides the file; default 6)")
    p.add_argument("--start", metavar="NODE",
                   help="the leaf growth starts from (overrides the file; default: an end of a "
                        "longest path, which needs the fewest communication rules)")


def check_directory(option: str, path: str) -> None:
    """UsageError unless the directory that ``path`` (the value of ``option``) is in exists:
    checked before the work whose result it will hold."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UsageError(f"{option} {path}: no such directory '{d}'")


def load_input(args: argparse.Namespace, sources: dict[str, SourceFile],
               layout: LayoutSettings | None = None) -> Loaded:
    """``args.file`` loaded with the parser's --target, --frr and --start (those it has), and
    laid out with ``layout`` (see :func:`ggc.pipeline.load`); the file is kept in ``sources``."""
    source = read_source(args.file)
    sources[args.file] = source
    return load(source, getattr(args, "target", None), getattr(args, "frr", None),
                getattr(args, "start", None), layout)
