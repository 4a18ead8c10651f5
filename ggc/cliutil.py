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
import tempfile
from collections.abc import Iterable, Iterator

from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.pipeline import Compiled
from ggc.rules.ir import RuleSet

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
    "compile_input",
    "load_input",
    "write_output",
]

EXIT_OK = 0
EXIT_INPUT = 1
EXIT_USAGE = 2
EXIT_INTERNAL = 70


class UsageError(Exception):
    """The command line is wrong (exit 2). The message says what to do instead."""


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


def _read(path: str) -> SourceFile:
    from ggc.dsl.parser import read_source

    return read_source(path)


def compile_input(args: argparse.Namespace, sources: dict[str, SourceFile]) -> Compiled:
    """Compile ``args.file`` (a .gg) with ``args.target``/``frr``/``start`` as overrides."""
    from ggc.pipeline import compile_text

    source = _read(args.file)
    sources[args.file] = source
    return compile_text(source.text, args.file, getattr(args, "target", None),
                        getattr(args, "frr", None), getattr(args, "start", None))


def load_input(args: argparse.Namespace, sources: dict[str, SourceFile]) -> RuleSet:
    """A rule set from ``args.file``: a .gg is compiled, a rules.json read as it is.

    For a rules.json, ``--frr`` (when the parser has it and it is given) re-weighs the forward
    rules to M and the reversals to 1, as the compiler would.
    """
    from ggc.pipeline import load_text

    source = _read(args.file)
    sources[args.file] = source
    return load_text(source.text, args.file, getattr(args, "target", None), getattr(args, "frr", None),
                     getattr(args, "start", None))


def _chunks(data: bytes | str | Iterable[str]) -> Iterator[bytes]:
    if isinstance(data, bytes):
        yield data
    elif isinstance(data, str):
        yield data.encode("utf-8")
    else:
        for piece in data:
            yield piece.encode("utf-8")


def write_output(path: str, data: bytes | str | Iterable[str]) -> None:
    """Write to ``path`` atomically (``-``: stdout): readers see the old file or the whole new
    one, and a failure (including one while ``data`` is still being produced) leaves no file."""
    if path == "-":
        buffer = getattr(sys.stdout, "buffer", None)  # absent when stdout is redirected to a StringIO
        for piece in _chunks(data):
            if buffer is not None:
                buffer.write(piece)
            else:
                sys.stdout.write(piece.decode("utf-8"))
        sys.stdout.flush()
        return
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise GgcError(Diagnostic(f"cannot write '{path}': no such directory '{directory}'",
                                  "output-unwritable", path=path))
    if os.path.isdir(path):
        raise GgcError(Diagnostic(f"cannot write '{path}': it is a directory", "output-unwritable",
                                  path=path))
    if os.path.exists(path) and not os.path.isfile(path):
        # A device or pipe (/dev/null, a FIFO): write through it; renaming over it would replace it.
        with open(path, "wb") as fh:
            for piece in _chunks(data):
                fh.write(piece)
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ggc-", suffix=".tmp", dir=directory)
    except PermissionError:
        raise GgcError(Diagnostic(f"cannot write '{path}': permission denied", "output-unwritable",
                                  path=path)) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            for piece in _chunks(data):
                fh.write(piece)
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
