"""``ggc layout``: place a target's modules on the grid (z3) and write layout.json / a drawing."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ggc.cliutil import EXIT_OK, UsageError, write_output
from ggc.diagnostics import SourceFile
from ggc.dsl.parser import read_source
from ggc.layout.model import PORTS, layout_to_json
from ggc.layout.solver import DEFAULT_OPTIMISE_TIME, DEFAULT_TIMEOUT
from ggc.pipeline import LayoutSettings

__all__ = ["register", "add_layout_options", "layout_settings"]


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more seconds, not {text}")
    return value


def _orient(text: str) -> tuple[str, str]:
    mod, sep, value = text.partition("=")
    if not sep or not mod or value not in PORTS:
        raise argparse.ArgumentTypeError(f"'{text}': write MODULE=D with D one of {' '.join(PORTS)}")
    return mod, value


def add_layout_options(p: argparse.ArgumentParser) -> None:
    """The options that steer the layout search (shared by ``layout`` and ``firmware``)."""
    p.add_argument("--rotate", action="store_true",
                   help="let modules turn by quarter turns (port names are then the module's own); "
                        "by default every module faces north and port names are compass directions")
    p.add_argument("--orient", action="append", type=_orient, default=[], metavar="MODULE=D",
                   help="with --rotate: fix the direction module MODULE's N port faces (repeatable)")
    p.add_argument("--timeout", type=_seconds, default=DEFAULT_TIMEOUT, metavar="SECONDS",
                   help=f"time limit for finding a layout (default {DEFAULT_TIMEOUT:g}; 0: no limit)")
    p.add_argument("--optimise-time", type=_seconds, default=DEFAULT_OPTIMISE_TIME, metavar="SECONDS",
                   help="time for shrinking the bounding box after the first layout "
                        f"(default {DEFAULT_OPTIMISE_TIME:g}; 0: keep the first layout)")


def layout_settings(args: argparse.Namespace) -> LayoutSettings:
    """The layout options of the command line (``--timeout 0``: no limit)."""
    return LayoutSettings(args.timeout if args.timeout > 0 else None, args.optimise_time, args.rotate,
                          tuple(args.orient))


def register(sub: Any) -> None:
    p = sub.add_parser("layout", help="place the target's modules on the square grid (z3)",
                       description="Place every module of the target on a cell of the square grid and "
                                   "give every edge a pair of facing docking ports, honouring the port "
                                   "annotations, with a compact bounding box. Writes ggc-layout/1 JSON.")
    p.add_argument("file", metavar="FILE.gg|rules.json")
    p.add_argument("-o", "--output", default="-", metavar="layout.json",
                   help="where to write the layout ('-' for stdout, the default)")
    p.add_argument("--draw", metavar="OUT.svg", help="also draw the layout as SVG")
    p.add_argument("--target", metavar="NAME", help="which target of a .gg file (default: its only one)")
    add_layout_options(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    p.set_defaults(func=_cmd_layout)


def _cmd_layout(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.layout.draw import to_svg

    if args.draw is not None and not args.draw.lower().endswith(".svg"):
        raise UsageError(f"--draw {args.draw}: the drawing is SVG; name it OUT.svg")
    if args.orient and not args.rotate:
        raise UsageError("--orient needs --rotate: without it every module faces N")
    from ggc.pipeline import lay_out, layout_problem, read_input

    settings = layout_settings(args)
    source = read_source(args.file)
    sources[args.file] = source
    layout = lay_out(layout_problem(args.file, read_input(source, args.target), settings), settings)
    write_output(args.output, layout_to_json(layout))
    if args.draw is not None:
        write_output(args.draw, to_svg(layout))
    if not args.quiet and args.output != "-":
        sys.stderr.write(f"ggc: wrote {args.output}: target {layout.target}, {len(layout.modules)} modules "
                         f"in a {layout.width}×{layout.height} box"
                         f"{'' if layout.optimal else ' (not proved minimal)'}\n")
    return EXIT_OK
