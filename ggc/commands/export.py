"""``ggc export``: a rule set's counter abstraction as BNGL, Kappa, PRISM or JANI."""

from __future__ import annotations

import argparse

from ggc.commands.argtypes import positive_int
from ggc.commands.common import Subparsers, add_input_options, load_input, simulation_modules
from ggc.diagnostics import SourceFile
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc export`` to the subcommands."""
    x = sub.add_parser("export", help="export a rule set's counter abstraction (BNGL, Kappa, PRISM, JANI)",
                       description="Write the counter abstraction of a rule set: one species per "
                                   "reachable structure, one reaction per rule application.")
    x.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(x)
    fmt = x.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--bngl", action="store_true", help="BioNetGen language")
    fmt.add_argument("--kappa", action="store_true", help="Kappa (KaSim), as plain agents")
    fmt.add_argument("--prism", action="store_true",
                     help="PRISM CTMC (counter abstraction with a completion label and a time "
                          "reward; see docs/analyze.md)")
    fmt.add_argument("--jani", action="store_true",
                     help="the same CTMC as a JANI model (JSON), with the expected time to "
                          "completion as its property")
    x.add_argument("--semantics", choices=("ctmc", "thesis"), default="ctmc",
                   help="with --prism or --jani: mass action (ctmc) or the thesis scheduler at N "
                        "attempts per frame")
    x.add_argument("--modules", type=positive_int, metavar="N")
    x.add_argument("--max-species", type=positive_int, default=20000, metavar="S")
    x.add_argument("-o", "--output", default="-", metavar="OUT")
    x.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Write the model of ``args.file`` in the format asked for."""
    rs = load_input(args, sources).ruleset
    n = simulation_modules(args, rs)
    if args.prism or args.jani:
        from ggc.emit import jani, prism
        from ggc.model.chain import build_chain

        chain = build_chain(rs, n, args.semantics)  # the rule set's own weights; no state limit
        write_output(args.output, (jani if args.jani else prism).convert(chain, source=args.file))
        return EXIT_OK
    from ggc.emit import bngl, kappa
    from ggc.model.species import counter_abstraction

    net = counter_abstraction(rs, n, args.max_species)
    write_output(args.output, (bngl if args.bngl else kappa).convert(net, source=args.file))
    return EXIT_OK
