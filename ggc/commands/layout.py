"""``ggc layout``: place a target's modules on the grid (z3) and write layout.json / a drawing."""

from __future__ import annotations

import argparse
import sys

from ggc.commands.common import (
    Subparsers,
    add_input_options,
    add_layout_options,
    layout_settings,
    read_input_file,
)
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc layout`` to the subcommands."""
    p = sub.add_parser("layout", help="place the target's modules on the square grid (z3)",
                       description="Place every module of the target on a cell of the square grid and "
                                   "give every edge a pair of facing docking ports, honouring the port "
                                   "annotations, with a compact bounding box. Writes ggc-layout/1 JSON.")
    p.add_argument("file", metavar="FILE.gg|rules.json")
    p.add_argument("-o", "--output", default="-", metavar="layout.json",
                   help="where to write the layout ('-' for stdout, the default)")
    p.add_argument("--draw", metavar="OUT.svg", help="also draw the layout as SVG")
    add_input_options(p, frr=False, start=False)
    add_layout_options(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    add_progress_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Lay out the target of ``args.file`` (a .gg is not compiled for it); write the layout."""
    from ggc.emit import layout_json, layout_svg
    from ggc.pipeline import lay_out, layout_problem, read_input

    if args.draw is not None and not args.draw.lower().endswith(".svg"):
        raise UsageError(f"--draw {args.draw}: the drawing is SVG; name it OUT.svg")
    settings = layout_settings(args)
    read = read_input(read_input_file(args, sources), args.target)
    with ProgressDisplay(args.progress, prefix="ggc layout: ") as display:
        layout = lay_out(layout_problem(args.file, read, settings), settings, display("layout search"))
    write_output(args.output, layout_json.convert(layout))
    if args.draw is not None:
        write_output(args.draw, layout_svg.convert(layout))
    if not args.quiet and args.output != "-":
        sys.stderr.write(f"ggc: wrote {args.output}: target {layout.target}, {len(layout.modules)} modules "
                         f"in a {layout.width}×{layout.height} box"
                         f"{'' if layout.optimal else ' (not proved minimal)'}\n")
    return EXIT_OK
