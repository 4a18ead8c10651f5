"""``ggc export``: a rule set as a model for another tool — BNGL, Kappa, PRISM (with its
properties file) or JANI."""

from __future__ import annotations

import argparse
import math
import os
from typing import TYPE_CHECKING

from ggc.commands.argtypes import positive_int, positive_number
from ggc.commands.common import Subparsers, add_input_options, check_directory, load_input, simulation_modules
from ggc.diagnostics import Diagnostic, GgcError, SourceFile, UsageError
from ggc.errorcodes import EXIT_OK, SOLVER_FAILED
from ggc.output import write_output, write_outputs
from ggc.rules.ir import RuleSet

if TYPE_CHECKING:  # (the chain loads numpy: not while building the parser)
    from ggc.model.chain import Chain

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc export`` to the subcommands."""
    x = sub.add_parser("export", help="export a rule set as a model for BioNetGen, KaSim, Storm or PRISM (BNGL, "
                                      "Kappa, PRISM, JANI)",
                       description="Write a rule set as a model for another tool: BNGL and Kappa as a site "
                                   "graph (the modules as molecules, their ports as sites) or, with "
                                   "--counters, as the counter abstraction (one species per reachable "
                                   "structure); PRISM and JANI as the counter abstraction of the "
                                   "reachable chain.")
    x.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(x)
    fmt = x.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--bngl", action="store_true",
                     help="BioNetGen language, run by BioNetGen's SSA or NFsim: the modules as "
                          "molecules with their ports as components (see docs/simulate.md)")
    fmt.add_argument("--kappa", action="store_true",
                     help="Kappa (KaSim 4): the modules as agents with their ports as sites (see "
                          "docs/simulate.md)")
    fmt.add_argument("--prism", action="store_true",
                     help="PRISM CTMC (counter abstraction with a completion label and a time "
                          "reward) and its properties file; see docs/analyze.md")
    fmt.add_argument("--jani", action="store_true",
                     help="the same CTMC as a JANI model (JSON), with the expected time to "
                          "completion as its property")
    x.add_argument("--counters", action="store_true",
                   help="with --bngl or --kappa: the counter abstraction (one species per reachable "
                        "structure) instead of the site graph")
    x.add_argument("--method", choices=("ssa", "nf"), default="ssa",
                   help="with --bngl: the simulate action's method, BioNetGen's SSA (stops at the "
                        "first complete target) or NFsim (default ssa)")
    x.add_argument("--t-end", type=positive_number, metavar="T",
                   help="with --bngl: where the simulate action ends (default: 10 times the exact "
                        "expected time under mass action, as ggc analyze --semantics ctmc computes it)")
    x.add_argument("--semantics", choices=("ctmc", "thesis"), default="ctmc",
                   help="with --prism or --jani: mass action (ctmc) or the thesis scheduler at N "
                        "attempts per frame")
    x.add_argument("--dialect", choices=("storm", "prism"), default="storm",
                   help="with --prism: Storm's Markovian commands '<>' (read by Storm as written) "
                        "or the PRISM tool's '[]' (Storm needs its flag -pc for them); default storm")
    x.add_argument("--props", metavar="FILE.props",
                   help="with --prism: where the properties go (default: OUT with the suffix "
                        ".props; none when OUT is stdout)")
    x.add_argument("--within", type=positive_number, metavar="T",
                   help="with --prism: the time bound of the properties' completion probability "
                        "(default: the exact expected time, as ggc analyze computes it)")
    x.add_argument("--modules", type=positive_int, metavar="N")
    x.add_argument("--max-species", type=positive_int, default=20000, metavar="S")
    x.add_argument("-o", "--output", default="-", metavar="OUT")
    x.set_defaults(func=run)


def props_path(output: str, props: str | None) -> str | None:
    """Where ``--prism``'s properties go: ``--props``, else OUT with the suffix ``.props``, else
    (OUT is stdout) nowhere."""
    if props is not None:
        return props
    if output == "-":
        return None
    return os.path.splitext(output)[0] + ".props"


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Write the model of ``args.file`` in the format asked for."""
    for option, given in (("--dialect", args.dialect != "storm"), ("--props", args.props is not None),
                          ("--within", args.within is not None)):
        if given and not args.prism:
            raise UsageError(f"{option} goes with --prism")
    for option, given in (("--method", args.method != "ssa"), ("--t-end", args.t_end is not None)):
        if given and not args.bngl:
            raise UsageError(f"{option} goes with --bngl")
    if args.counters and not (args.bngl or args.kappa):
        raise UsageError("--counters goes with --bngl or --kappa")
    props = props_path(args.output, args.props) if args.prism else None
    if props is not None:
        if os.path.abspath(props) == os.path.abspath(args.output):
            raise UsageError(f"--props {props}: the same file as the model")
        check_directory("--props", props)
    rs = load_input(args, sources).ruleset
    n = simulation_modules(args, rs)
    if args.jani:
        from ggc.emit import jani

        chain = _chain(rs, n, args.semantics, "use fewer --modules")  # the rule set's own weights
        write_output(args.output, jani.convert(chain, source=args.file))
        return EXIT_OK
    if args.prism:
        from ggc.emit import prism, prism_props

        chain = _chain(rs, n, args.semantics, "use fewer --modules")
        model = prism.convert(chain, source=args.file, dialect=args.dialect)
        if props is None:
            write_output(args.output, model)
            return EXIT_OK
        within = args.within
        if within is None:
            within = _expected(chain, "give the time bound with --within")
            if not math.isfinite(within):
                raise UsageError("--within: the expected time is infinite (completion is not certain); "
                                 "give the time bound")
            within = float(f"{within:.6g}")
        name = None if args.output == "-" else os.path.basename(args.output)
        text = prism_props.convert(float(within), model=name)
        if args.output == "-":
            write_output(args.output, model)
            write_output(props, text)
        else:
            write_outputs({args.output: model, props: text})
        return EXIT_OK
    if args.kappa and not args.counters:
        from ggc.emit import kappa

        write_output(args.output, kappa.convert(rs, modules=n, source=args.file))
        return EXIT_OK
    from ggc.model.species import counter_abstraction

    if args.kappa:
        from ggc.emit import kappa_counters

        net = counter_abstraction(rs, n, args.max_species)
        write_output(args.output, kappa_counters.convert(net, source=args.file))
        return EXIT_OK
    from ggc.emit import bngl, bngl_counters

    if args.counters:
        net = counter_abstraction(rs, n, args.max_species)  # refused past the limit before any analysis
        t_end = args.t_end if args.t_end is not None else _t_end(rs, n)
        text = bngl_counters.convert(net, t_end=t_end, method=args.method, source=args.file)
    else:
        t_end = args.t_end if args.t_end is not None else _t_end(rs, n)
        text = bngl.convert(rs, modules=n, t_end=t_end, method=args.method, source=args.file)
    write_output(args.output, text)
    return EXIT_OK


def _t_end(rs: RuleSet, modules: int) -> float:
    """Ten times the exact expected time to completion under mass action (6 significant
    digits): the simulate action's default end, by which a run has completed but for a
    chance of about e^-10 when the time is near exponential."""
    hint = "give the simulation's end with --t-end"
    expected = _expected(_chain(rs, modules, "ctmc", hint), hint)
    if not math.isfinite(expected):
        raise UsageError("--t-end: the expected time is infinite (completion is not certain); "
                         "give the simulation's end")
    return float(f"{10 * expected:.6g}")


#: The most states of a chain that an export builds explicitly (as ggc analyze's default).
MAX_CHAIN_STATES = 2_000_000


def _chain(rs: RuleSet, modules: int, semantics: str, hint: str) -> Chain:
    """The reachable chain, bounded: a usage error past :data:`MAX_CHAIN_STATES` states."""
    from ggc.model.chain import ChainTooLarge, build_chain

    try:
        return build_chain(rs, modules, semantics, MAX_CHAIN_STATES)
    except ChainTooLarge as exc:
        raise UsageError(f"N = {modules:,}: {exc}; {hint}") from None


def _expected(chain: Chain, hint: str) -> float:
    """The exact expected time of ``chain`` (the defaults of --t-end and --within); a failure
    of the solver (rates beyond double precision, a singular system) is a located error."""
    from ggc.analyze import analyse

    try:
        return float(analyse(chain).expected)
    except ArithmeticError as exc:
        raise GgcError(Diagnostic(f"N = {chain.modules:,}: the exact expected time failed ({exc})",
                                  SOLVER_FAILED, hint=hint)) from None
