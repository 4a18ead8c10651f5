"""``ggc compile``: a .gg target in, its RSGP rule set out as ggc-rules/1 (a grammar block: its
hand-written rules, as written)."""

from __future__ import annotations

import argparse
import sys

from ggc.commands.common import Subparsers, add_input_options, layout_settings, load_input
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output
from ggc.pipeline import is_rules_file

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc compile`` to the subcommands."""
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
    add_progress_option(c)
    c.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Compile ``args.file`` and write its rules.json; a summary on stderr."""
    from ggc.emit import rules_json

    if is_rules_file(args.file):
        raise UsageError(f"{args.file}: compile reads a .gg target, not a rules file")
    with ProgressDisplay(args.progress, prefix="ggc compile: ") as display:
        # Only the layout search is long enough to follow.
        loaded = load_input(args, sources, layout_settings(), display("layout search")) if args.layout \
            else load_input(args, sources)
    rs = loaded.ruleset
    if loaded.layout is not None:
        rs = rs.with_edge_ports(loaded.layout.edge_ports())
    if args.forward_only:
        rs = rs.without_reversals()
    write_output(args.output, rules_json.chunks(rs, source=args.file))
    if not args.quiet and args.output != "-":
        counts: dict[str, int] = {}
        for r in rs.rules:
            counts[r.kind.value] = counts.get(r.kind.value, 0) + 1
        parts = ", ".join(f"{v} {k}" for k, v in counts.items())
        sys.stderr.write(f"ggc: wrote {args.output}: target {rs.target.name}, {rs.target.size} modules, "
                         f"{len(rs.rules)} rules ({parts}); "
                         + (f"start {rs.start}, " if rs.start is not None else "") + f"frr {rs.frr}\n")
    return EXIT_OK
