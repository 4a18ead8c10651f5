"""``ggc verify``: the command line of the model checker.

Exit status: 0 every property holds; 1 a property fails or the input has a mistake (located);
2 usage error; 3 the state limit stopped exploration before a verdict.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from ggc.commands.argtypes import positive_int
from ggc.commands.common import Subparsers, add_input_options, read_input_file
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_UNDECIDED
from ggc.output import write_output
from ggc.verify.run import DEFAULT_MAX_STATES, parse_modules, verify_input

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc verify`` to the subcommands."""
    p = sub.add_parser(
        "verify", help="prove that a rule set assembles its target (exhaustive model checking)",
        description="Explore every state reachable from N free modules (up to isomorphism) and "
                    "decide safety, completion, stability, the single irreversible rule, "
                    "reversibility and lint. Each FAIL shows the shortest trace.",
        epilog="Exit status: 0 every property holds; 1 a property fails or the input has a mistake; "
               "2 usage error; 3 the state limit stopped exploration before a verdict.")
    p.add_argument("file", metavar="FILE.gg|rules.json", help="a .gg target (compiled first) or a ggc-rules/1 file")
    p.add_argument("--modules", type=parse_modules, metavar="N|A..B",
                   help="number(s) of modules in the environment (default: the file's 'modules' setting, "
                        "else the target's size)")
    add_input_options(p)
    p.add_argument("--forward-only", action="store_true",
                   help="drop the reversal rules first (as ggc compile --forward-only does)")
    p.add_argument("--max-states", type=positive_int, default=DEFAULT_MAX_STATES, metavar="K",
                   help=f"stop exploring after K states (default {DEFAULT_MAX_STATES:,}); exit 3 if that "
                        f"leaves a property undecided")
    p.add_argument("--format", choices=("text", "json", "junit"), default="text",
                   help="report format (default: text)")
    p.add_argument("-o", "--output", default="-", metavar="OUT", help="where to write the report (default: stdout)")
    p.add_argument("--trace-dot", metavar="DIR", help="also write each offending state and its trace as Graphviz files")
    p.add_argument("--strict", action="store_true", help="lint findings fail (exit 1) instead of warning")
    p.add_argument("--all-n", action="store_true",
                   help="also prove what holds for every N >= |V| (counter abstraction with z3)")
    p.add_argument("--timing", action="store_true", help="add seconds and states/s to the text report")
    p.add_argument("--progress", choices=("auto", "always", "never"), default="auto",
                   help="progress on stderr: auto (a terminal, after 1 s), always (after 1 s), never")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Verify ``args.file`` and write the report (and the trace drawings); the report's status."""
    from ggc.emit import verify_dot, verify_json, verify_junit, verify_text

    if args.trace_dot is not None and os.path.exists(args.trace_dot) and not os.path.isdir(args.trace_dot):
        raise UsageError(f"--trace-dot {args.trace_dot}: not a directory")
    source = read_input_file(args, sources)
    t0 = time.perf_counter()
    rep = verify_input(source, args.target, args.frr, args.start, args.forward_only, args.modules,
                       args.max_states, args.strict, args.all_n, args.progress)
    if args.format == "json":
        text = verify_json.convert(rep)
    elif args.format == "junit":
        text = verify_junit.convert(rep)
    else:
        text = verify_text.convert(rep, timing=args.timing)
    write_output(args.output, text)
    if args.trace_dot is not None:
        os.makedirs(args.trace_dot, exist_ok=True)
        for name, data in verify_dot.convert(rep).items():
            write_output(os.path.join(args.trace_dot, name), data)
    if args.format != "text" and args.output == "-" and rep.exit_code == EXIT_UNDECIDED:
        sys.stderr.write("ggc verify: the state limit stopped exploration before a verdict; rerun with a "
                         "larger --max-states\n")
    if args.progress != "never" and time.perf_counter() - t0 > 1.0 and sys.stderr.isatty():
        sys.stderr.write(f"ggc verify: {time.perf_counter() - t0:.1f} s\n")
    return rep.exit_code
