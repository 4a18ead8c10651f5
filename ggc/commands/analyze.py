"""``ggc analyze``: the exact expected assembly time, its spread, the completion curve,
rule applications by kind, and the optimal FRR, as a text or ggc-analyze/1 report."""

from __future__ import annotations

import argparse
import math
import sys

from ggc.commands.argtypes import analysis_modules, frr_or_range, positive_number
from ggc.commands.common import Subparsers, add_input_options, add_plot_options, check_plot, load_input
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import Diagnostic, GgcError, SourceFile, UsageError
from ggc.errorcodes import EXIT_OK, SOLVER_FAILED
from ggc.output import write_output

__all__ = ["register", "run"]


#: The most points a completion curve is given (more are not visible and cost memory).
MAX_CURVE_POINTS = 100_000
#: The most FRR values an ``--frr A..B`` scan solves.
MAX_FRR_SCAN = 10_000

def register(sub: Subparsers) -> None:
    """Add ``ggc analyze`` to the subcommands."""
    a = sub.add_parser("analyze", help="exact expected assembly time, completion curve and optimal FRR",
                       description="Solve the reachable Markov chain of a rule set exactly: expected "
                                   "time to the first complete target, its standard deviation, "
                                   "P(complete within t), expected rule applications by kind, and "
                                   "with --optimise frr the FRR that minimises the expected time.")
    a.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(a, frr=False)
    a.add_argument("--frr", dest="frr_spec", type=frr_or_range, metavar="M|A..B",
                   help="Forward Reaction Rate M (forward rules weigh M, reversals 1), or an integer "
                        "range to tabulate / optimise over (default: the file's weights; range 1..40)")
    a.add_argument("--modules", type=analysis_modules, metavar="N",
                   help="modules (default: the file's `modules`, else the target's size)")
    a.add_argument("--semantics", choices=("thesis", "ctmc"), default="thesis",
                   help="thesis: the scheduler of docs/semantics.md §4, in frames; ctmc: mass action, "
                        "as the ssa engine (default thesis)")
    a.add_argument("--optimise", "--optimize", dest="optimise", choices=("frr",),
                   help="find the FRR minimising the expected time (integer and real)")
    a.add_argument("--curve-points", type=int, default=101, metavar="K",
                   help="points of the completion curve (0: none; default 101)")
    a.add_argument("--horizon", type=positive_number, metavar="T",
                   help="the curve spans [0, T] (default: mean + 5 standard deviations)")
    a.add_argument("--max-states", type=analysis_modules, default=2_000_000, metavar="K")
    a.add_argument("--solver", choices=("auto", "direct", "iterative"), default="auto",
                   help="linear solver: sparse LU (direct), or BiCGSTAB preconditioned by multigrid "
                        "on reversible chains (iterative); auto: direct up to 2,000 states (default)")
    a.add_argument("--format", choices=("text", "json"), default="text")
    add_plot_options(a, "the completion curve (with --optimise: expected time against FRR)")
    a.add_argument("--timing", action="store_true", help="report seconds (reports are otherwise byte-stable)")
    a.add_argument("-o", "--output", default="-", metavar="OUT")
    add_progress_option(a)
    a.set_defaults(func=run)


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Build and solve the chain of ``args.file``; write the report and the plot asked for."""
    from ggc.analyze.optimise import frr_scan, optimise_frr
    from ggc.analyze.report import AnalysisReport
    from ggc.analyze.solve import WeightsOverflow, analyse
    from ggc.emit import analyze_json, analyze_text
    from ggc.model.chain import ChainTooLarge, build_chain

    if not 0 <= args.curve_points <= MAX_CURVE_POINTS:
        raise UsageError(f"--curve-points: must be from 0 to {MAX_CURVE_POINTS:,}, not {args.curve_points}")
    if args.frr_spec is not None and args.frr_spec[1] is not None \
            and args.frr_spec[1] - args.frr_spec[0] + 1 > MAX_FRR_SCAN:
        raise UsageError(f"--frr {args.frr_spec[0]:g}..{args.frr_spec[1]:g}: a scan takes at most "
                         f"{MAX_FRR_SCAN:,} values (each is a full analysis)")
    if args.plot:
        check_plot(args.plot)
    rs = load_input(args, sources).ruleset
    n = args.modules if args.modules is not None else (rs.modules or rs.target.size)
    if n < 2:
        raise UsageError("--modules: the analysis needs at least 2 modules")
    frr: float | None = None
    frr_range: tuple[int, int] | None = None
    if args.frr_spec is not None:
        lo, hi = args.frr_spec
        if hi is None:
            frr = lo
        else:
            frr_range = (int(lo), int(hi))
    if args.optimise and frr is not None:
        raise UsageError("--optimise frr searches over --frr A..B, not a single --frr M")
    try:
        chain = build_chain(rs, int(n), args.semantics, args.max_states)
    except ChainTooLarge as exc:
        raise UsageError(f"{args.file}: N = {n}: {exc}; raise --max-states or use fewer modules") from None
    optimum = None
    optimise_range = scan = None
    display = ProgressDisplay(args.progress, prefix="ggc analyze: ")
    try:
        with display:
            if args.optimise:
                optimise_range = frr_range or (1, 40)
                optimum = optimise_frr(chain, *optimise_range, solver=args.solver, progress=display("FRR scan"))
                if optimum.real is not None:
                    frr = optimum.real
            elif frr_range is not None:
                scan = tuple(frr_scan(chain, list(range(frr_range[0], frr_range[1] + 1)), args.solver,
                                      display("FRR scan")))
            res = analyse(chain, frr, args.curve_points, args.horizon, args.solver, display)
    except WeightsOverflow as exc:
        raise GgcError(Diagnostic(f"N = {chain.modules}: {exc}", SOLVER_FAILED, path=args.file,
                                  hint="use a smaller frr or smaller rule weights")) from None
    except ArithmeticError as exc:
        raise GgcError(Diagnostic(f"N = {chain.modules}: {chain.n_states:,} states: the linear solver "
                                  f"failed ({exc})", SOLVER_FAILED, path=args.file,
                                  hint="use fewer modules, or try the other --solver")) from None
    if res.curve_skipped is not None:
        sys.stderr.write(f"ggc: warning: no completion curve: {res.curve_skipped}; "
                         "pass --horizon or --curve-points 0\n")
    shown_frr = frr if frr is not None else rs.frr
    report = AnalysisReport(args.file, rs, args.semantics, chain.modules, chain.n_states, chain.time_unit,
                            shown_frr, res, optimum, optimise_range, scan, args.timing)
    write_output(args.output, (analyze_json if args.format == "json" else analyze_text).convert(report))
    if args.plot:
        from ggc.analyze.plots import plot_curve, plot_frr

        title = f"{rs.target.name}: {args.semantics}, N = {chain.modules}"
        if optimum is not None:
            best = (optimum.real, optimum.real_time) if optimum.real is not None else None
            plot_frr(args.plot, list(optimum.scan), chain.time_unit, title + " (exact)", best, args.dpi)
        elif res.curve_times:
            plot_curve(args.plot, res.curve_times, res.curve_probability, chain.time_unit,
                       title + f", FRR {shown_frr:g}", _num(res.expected), args.dpi)
    return EXIT_OK

