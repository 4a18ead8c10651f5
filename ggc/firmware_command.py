"""``ggc firmware``: per-module tables in C99 and JSON, with ports from a grid layout."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ggc.cliutil import EXIT_OK, UsageError, add_input_options, compile_input, write_output
from ggc.diagnostics import Diagnostic, GgcError, SourceFile

__all__ = ["register"]


def register(sub: Any) -> None:
    from ggc.layout.command import add_layout_options

    p = sub.add_parser("firmware", help="write per-module firmware tables (C99 + JSON)",
                       description="Write ggc_rules.h / ggc_rules.c (C99 tables and a reference "
                                   "runtime), firmware.json, layout.json and size.txt into DIR. The "
                                   "docking ports come from a grid layout of the target (z3).")
    p.add_argument("file", metavar="FILE.gg|rules.json")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the directory to write into")
    add_input_options(p)
    p.add_argument("--no-layout", action="store_true",
                   help="do not lay the target out: only the annotated ports appear in the tables")
    add_layout_options(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no size report on stderr")
    p.set_defaults(func=_cmd_firmware)


def _cmd_firmware(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.dsl.parser import read_source
    from ggc.emit.firmware import build_tables, firmware_files
    from ggc.layout.command import layout_for_args
    from ggc.layout.model import layout_to_json, problem_from_target, problem_from_tree
    from ggc.pipeline import is_rules_file
    from ggc.rules.serial import from_json

    if args.orient and not args.rotate:
        raise UsageError("--orient needs --rotate: without it every module faces N")
    out = args.output
    if os.path.exists(out) and not os.path.isdir(out):
        raise GgcError(Diagnostic(f"cannot write into '{out}': it is a file, not a directory",
                                  "output-unwritable", path=out))
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise GgcError(Diagnostic(f"cannot create '{out}': no such directory '{parent}'",
                                  "output-unwritable", path=out))
    orient = dict(args.orient)
    if is_rules_file(args.file):
        source = read_source(args.file)
        sources[args.file] = source
        rs = from_json(source.text, args.file)
        if args.frr is not None:
            rs = rs.reweighed(args.frr)
        problem = None if args.no_layout else problem_from_target(rs.target, args.rotate, orient, args.file)
    else:
        compiled = compile_input(args, sources)
        rs = compiled.ruleset
        problem = None if args.no_layout else problem_from_tree(compiled.tree, args.rotate, orient)
    layout = layout_for_args(args, problem) if problem is not None else None
    tables = build_tables(rs, layout, args.file)
    os.makedirs(out, exist_ok=True)
    files = firmware_files(tables)
    if layout is not None:
        files["layout.json"] = layout_to_json(layout)
    for name, text in files.items():
        write_output(os.path.join(out, name), text)
    if not args.quiet:
        sys.stderr.write(files["size.txt"])
        sys.stderr.write(f"ggc: wrote {', '.join(sorted(files))} into {out}\n")
    return EXIT_OK
