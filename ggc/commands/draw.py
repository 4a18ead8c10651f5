"""``ggc draw``: a target and its rules as a Graphviz drawing (.dot, .svg, .png)."""

from __future__ import annotations

import argparse
import os

from ggc.commands.common import Subparsers, add_input_options, load_input
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc draw`` to the subcommands."""
    d = sub.add_parser("draw", help="draw a target and its rules with Graphviz",
                       description="Draw the target tree (final labels, ports) and the rule set "
                                   "(each rule as a two-module picture, forward and reversal "
                                   "grouped). .dot needs nothing else; .svg and .png use "
                                   "Graphviz's 'dot' program.")
    d.add_argument("file", metavar="FILE.gg|rules.json")
    d.add_argument("-o", "--output", required=True, metavar="OUT.dot|.svg|.png")
    d.add_argument("--what", choices=("all", "target", "rules"), default="all",
                   help="what to draw (default: all)")
    add_input_options(d)
    d.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Draw ``args.file`` in the format the output's ending names."""
    from ggc.emit import dot

    ext = os.path.splitext(args.output)[1].lstrip(".").lower()
    if ext not in dot.FORMATS:
        raise UsageError(f"-o {args.output}: the drawing format comes from the ending, one of "
                          + ", ".join("." + f for f in dot.FORMATS))
    rs = load_input(args, sources).ruleset
    write_output(args.output, dot.convert(rs, what=args.what, fmt=ext))
    return EXIT_OK
