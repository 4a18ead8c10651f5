"""The ``ggc`` command line. ``main()`` returns the exit status; this is the only place that
turns diagnostics into exit codes.

Exit status: 0 success; 1 the input has a mistake (located diagnostics on stderr); 2 usage
error; 70 an internal error (a bug in ggc).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
import traceback
from collections.abc import Callable, Sequence

from ggc import __version__
from ggc.cliutil import (
    EXIT_INTERNAL,
    EXIT_OK,
    EXIT_USAGE,
    ArgParser,
    UsageError,
    add_input_options,
    load_input,
    write_output,
)
from ggc.diagnostics import BUG_REPORT_URL, GgcError, SourceFile, render_error
from ggc.errorcodes import EXIT_INTERRUPTED

__all__ = ["main", "entry"]

#: Modules that add subcommands: each has ``register(subparsers)``, which adds its parser(s)
#: and sets ``func(args, sources) -> int`` as the parser default.
_COMMAND_MODULES: tuple[str, ...] = (
    "ggc.verify.command",
    "ggc.sim.command",
    "ggc.layout.command",
    "ggc.firmware_command",
    "ggc.analyze.command",
)


def _build_parser() -> argparse.ArgumentParser:
    p = ArgParser(prog="ggc", description=(
        "ggc compiles a target tree written in the .gg language into a reversible graph grammar "
        "(RSGP) that self-assembling modules run; it draws, verifies, simulates and analyses such "
        "rule sets, lays the target out on the grid and writes per-module firmware tables."),
        epilog="Documentation: docs/ in the ggc repository. Exit status: 0 ok, 1 input error, "
               "2 usage error, 70 internal error.")
    p.add_argument("--version", action="version", version=f"ggc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgParser)

    c = sub.add_parser("compile", help="compile a .gg target into rules.json (RSGP)",
                       description="Compile a .gg target into a ggc-rules/1 rule set with the "
                                   "Reversible Single Growth Point algorithm.")
    c.add_argument("file", metavar="FILE.gg", help="the target file")
    c.add_argument("-o", "--output", default="-", metavar="OUT",
                   help="where to write rules.json ('-' for stdout, the default)")
    add_input_options(c)
    c.add_argument("--forward-only", action="store_true",
                   help="drop the reversal rules (as in Klavins et al.'s grammars; for comparison: "
                        "such a rule set can deadlock when modules are scarce)")
    c.add_argument("--layout", action="store_true",
                   help="fill in the docking ports the target leaves open from a grid layout "
                        "(ggc layout, z3), so that every rule carries both modules' ports")
    c.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    c.set_defaults(func=_cmd_compile)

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
    d.set_defaults(func=_cmd_draw)
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


def _cmd_compile(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.pipeline import is_rules_file
    from ggc.rules.serial import iter_json

    if is_rules_file(args.file):
        raise UsageError(f"{args.file}: compile reads a .gg target, not a rules file")
    settings = None
    if args.layout:
        from ggc.layout.solver import DEFAULT_OPTIMISE_TIME, DEFAULT_TIMEOUT
        from ggc.pipeline import LayoutSettings

        settings = LayoutSettings(DEFAULT_TIMEOUT, DEFAULT_OPTIMISE_TIME)
    loaded = load_input(args, sources, settings)
    rs = loaded.ruleset
    if loaded.layout is not None:
        rs = rs.with_edge_ports(loaded.layout.edge_ports())
    if args.forward_only:
        rs = rs.without_reversals()
    write_output(args.output, iter_json(rs, args.file))
    if not args.quiet and args.output != "-":
        counts: dict[str, int] = {}
        for r in rs.rules:
            counts[r.kind.value] = counts.get(r.kind.value, 0) + 1
        parts = ", ".join(f"{v} {k}" for k, v in counts.items())
        sys.stderr.write(f"ggc: wrote {args.output}: target {rs.target.name}, {rs.target.size} modules, "
                         f"{len(rs.rules)} rules ({parts}); start {rs.start}, frr {rs.frr}\n")
    return EXIT_OK


def _cmd_draw(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.emit.dot import FORMATS, draw
    from ggc.emit.dot import render as render_graph

    ext = os.path.splitext(args.output)[1].lstrip(".").lower()
    if ext not in FORMATS:
        raise UsageError(f"-o {args.output}: the drawing format comes from the ending, one of "
                          + ", ".join("." + f for f in FORMATS))
    rs = load_input(args, sources).ruleset
    data = render_graph(draw(rs, args.what), ext)
    write_output(args.output, data)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run ggc with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    func: Callable[[argparse.Namespace, dict[str, SourceFile]], int] | None = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    sources: dict[str, SourceFile] = {}
    # ggc's values are acyclic (frozen dataclasses of tuples): reference counting frees them, and
    # the cycle collector's repeated scans of millions of young objects only cost time.
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        return func(args, sources)
    except GgcError as exc:
        sys.stderr.write(render_error(exc, sources) + "\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("ggc: interrupted\n")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        try:
            sys.stdout.close()
        except OSError:
            pass
        return EXIT_OK
    except Exception:  # a bug in ggc: say so, and keep what a maintainer needs out of the way
        import tempfile

        detail = ""
        try:
            fd, crash = tempfile.mkstemp(prefix="ggc-crash-", suffix=".txt")
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(f"ggc {__version__}\nargv: {list(argv) if argv is not None else sys.argv}\n\n")
                traceback.print_exc(file=fh)
            detail = f" The details are in {crash}."
        except OSError:
            pass
        sys.stderr.write(
            f"ggc: internal error: this is a bug in ggc {__version__}, not in your input.{detail}\n"
            f"Please report it at {BUG_REPORT_URL} with the command line, the input file and "
            f"that file.\n")
        return EXIT_INTERNAL
    finally:
        if gc_was_enabled:
            gc.enable()


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    entry()
