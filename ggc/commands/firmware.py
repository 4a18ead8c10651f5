"""``ggc firmware``: per-module tables in C99 and JSON, with ports from a grid layout."""

from __future__ import annotations

import argparse
import os
import sys

from ggc.commands.common import (
    Subparsers,
    add_input_options,
    add_layout_options,
    layout_settings,
    load_input,
)
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.errorcodes import EXIT_OK, OUTPUT_UNWRITABLE
from ggc.output import make_folder, write_outputs

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc firmware`` to the subcommands."""
    p = sub.add_parser("firmware", help="write per-module firmware tables (C99 + JSON)",
                       description="Write ggc_rules.h / ggc_rules.c (C99 tables and a reference "
                                   "runtime), the module controller (ggc_hal.h, ggc_controller.h, "
                                   "ggc_controller.c), firmware.json, layout.json and size.txt into "
                                   "DIR. The docking ports come from a grid layout of the target (z3).")
    p.add_argument("file", metavar="FILE.gg|rules.json")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the directory to write into")
    add_input_options(p)
    p.add_argument("--no-layout", action="store_true",
                   help="do not lay the target out: only the annotated ports appear in the tables")
    add_layout_options(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no size report on stderr")
    add_progress_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Write the firmware files of ``args.file`` into the directory ``args.output``."""
    from ggc.emit import firmware, layout_json

    settings = layout_settings(args)
    out = args.output
    if os.path.exists(out) and not os.path.isdir(out):
        raise GgcError(Diagnostic(f"cannot write into '{out}': it is a file, not a directory",
                                  OUTPUT_UNWRITABLE, path=out))
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise GgcError(Diagnostic(f"cannot create '{out}': no such directory '{parent}'",
                                  OUTPUT_UNWRITABLE, path=out))
    with ProgressDisplay(args.progress, prefix="ggc firmware: ") as display:
        # Only the layout search is long enough to follow.
        loaded = load_input(args, sources) if args.no_layout \
            else load_input(args, sources, settings, display("layout search"))
    tables = firmware.build_tables(loaded.ruleset, loaded.layout, args.file)
    make_folder(out)
    files = firmware.convert(tables)
    if loaded.layout is not None:
        files["layout.json"] = layout_json.convert(loaded.layout)
    write_outputs({os.path.join(out, name): text for name, text in files.items()})
    if not args.quiet:
        sys.stderr.write(files["size.txt"])
        sys.stderr.write(f"ggc: wrote {', '.join(sorted(files))} into {out}\n")
    return EXIT_OK
