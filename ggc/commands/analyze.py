"""``ggc analyze``: the exact expected assembly time, its spread, the completion curve,
rule applications by kind, and the optimal FRR, as a text or ggc-analyze/1 report."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

from ggc.commands.argtypes import analysis_modules, frr_or_range, positive_number
from ggc.commands.common import Subparsers, add_input_options, check_directory, load_input
from ggc.diagnostics import Diagnostic, GgcError, SourceFile, UsageError
from ggc.errorcodes import EXIT_OK, SOLVER_FAILED
from ggc.output import write_output

if TYPE_CHECKING:
    from ggc.analyze.optimise import FrrOptimum
    from ggc.model.chain import Chain

__all__ = ["register", "run", "FORMAT"]

FORMAT = "ggc-analyze/1"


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
                   help="thesis: the scheduler of SEMANTICS.md §4, in frames; ctmc: mass action, "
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
    a.add_argument("--plot", metavar="FILE.png",
                   help="the completion curve (with --optimise: expected time against FRR)")
    a.add_argument("--timing", action="store_true", help="report seconds (reports are otherwise byte-stable)")
    a.add_argument("-o", "--output", default="-", metavar="OUT")
    a.set_defaults(func=run)


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _fmt(x: float, unit: str = "") -> str:
    if not math.isfinite(x):
        return "inf"
    return f"{x:,.6g}" + (f" {unit}" if unit else "")


def _quantile(times: tuple[float, ...], probs: tuple[float, ...], p: float) -> float | None:
    for i in range(1, len(times)):
        if probs[i] >= p:
            t0, t1, p0, p1 = times[i - 1], times[i], probs[i - 1], probs[i]
            return t1 if p1 == p0 else t0 + (p - p0) * (t1 - t0) / (p1 - p0)
    return None


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Build and solve the chain of ``args.file``; write the report and the plot asked for."""
    from ggc.analyze.solve import analyse
    from ggc.model.chain import ChainTooLarge, build_chain

    if args.curve_points < 0:
        raise UsageError("--curve-points: must be >= 0")
    if args.plot and not args.plot.endswith(".png"):
        raise UsageError(f"--plot {args.plot}: the plot is a PNG file (name it *.png)")
    if args.plot:
        check_directory("--plot", args.plot)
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
    unit = chain.time_unit
    doc: dict[str, Any] = {
        "format": FORMAT, "input": args.file,
        "target": {"name": rs.target.name, "size": rs.target.size},
        "rules": len(rs.rules), "modules": chain.modules, "semantics": args.semantics,
        "time_unit": unit, "states": chain.n_states,
    }
    lines = [f"ggc analyze {args.file}: target {rs.target.name} ({rs.target.size} modules), "
             f"{len(rs.rules)} rules, semantics {args.semantics}, N = {chain.modules}"]
    try:
        frr, optimum = _scan(args, chain, frr, frr_range, doc, lines, unit)
        res = analyse(chain, frr, args.curve_points, args.horizon, args.solver)
    except ArithmeticError as exc:
        raise GgcError(Diagnostic(f"N = {chain.modules}: {chain.n_states:,} states: the linear solver "
                                  f"failed ({exc})", SOLVER_FAILED, path=args.file,
                                  hint="use fewer modules, or try the other --solver")) from None
    if res.curve_skipped is not None:
        sys.stderr.write(f"ggc: warning: no completion curve: {res.curve_skipped}; "
                         "pass --horizon or --curve-points 0\n")
    shown_frr = frr if frr is not None else rs.frr
    doc.update({
        "frr": shown_frr, "transitions": res.transitions,
        "expected_time": _num(res.expected), "std": _num(res.std),
        "completion_probability": res.completion_probability,
        "applications": {k: _num(v) for k, v in res.applications.items()},
        "curve": {"time": list(res.curve_times), "probability": list(res.curve_probability)},
        "solver": res.solver,
    })
    if args.timing:
        doc["seconds"] = res.seconds
    lines.append(f"chain: {chain.n_states:,} states, {res.transitions:,} transitions (solver: {res.solver})")
    lines.append(f"FRR {shown_frr:.6g}: expected time {_fmt(res.expected, unit)}, std {_fmt(res.std)}"
                 + ("" if res.completion_probability == 1.0
                    else f"; completes with probability {res.completion_probability:.6g}"))
    if res.curve_times:
        qs = []
        for p in (0.5, 0.9, 0.99):
            q = _quantile(res.curve_times, res.curve_probability, p)
            qs.append(f"{int(p * 100)}% by {_fmt(q) if q is not None else '> ' + _fmt(res.curve_times[-1])}")
        lines.append("P(complete within t): " + ", ".join(qs))
    ap = res.applications
    lines.append("expected applications: " + ", ".join(f"{k} {_fmt(ap[k])}" for k in ap))
    if args.timing:
        lines.append("seconds: " + ", ".join(f"{k} {v:.3f}" for k, v in res.seconds.items()))
    if args.format == "json":
        write_output(args.output, json.dumps(doc, indent=1, sort_keys=False) + "\n")
    else:
        write_output(args.output, "\n".join(lines) + "\n")
    if args.plot:
        from ggc.analyze.plots import plot_curve, plot_frr

        title = f"{rs.target.name}: {args.semantics}, N = {chain.modules}"
        if optimum is not None:
            best = (optimum.real, optimum.real_time) if optimum.real is not None else None
            plot_frr(args.plot, list(optimum.scan), unit, title + " (exact)", best)
        elif res.curve_times:
            plot_curve(args.plot, res.curve_times, res.curve_probability, unit,
                       title + f", FRR {shown_frr:g}", _num(res.expected))
    return EXIT_OK


def _scan(args: argparse.Namespace, chain: Chain, frr: float | None, frr_range: tuple[int, int] | None,
          doc: dict[str, Any], lines: list[str], unit: str) -> tuple[float | None, FrrOptimum | None]:
    """--optimise frr or an --frr A..B table: report it; return the FRR the analysis then uses."""
    from ggc.analyze.optimise import frr_scan, optimise_frr

    optimum = None
    if args.optimise:
        lo_hi = frr_range or (1, 40)
        optimum = optimise_frr(chain, *lo_hi, solver=args.solver)
        doc["optimise"] = {
            "range": list(lo_hi), "integer_frr": optimum.integer, "integer_time": _num(optimum.integer_time),
            "real_frr": optimum.real, "real_time": _num(optimum.real_time),
            "scan": [[f, _num(t)] for f, t in optimum.scan]}
        if optimum.real is None:
            lines.append(f"optimal FRR: none in {lo_hi[0]}..{lo_hi[1]}: completion is not certain at any")
        else:
            lines.append(f"optimal FRR (integer, {lo_hi[0]}..{lo_hi[1]}): {optimum.integer}  "
                         f"expected time {_fmt(optimum.integer_time, unit)}")
            lines.append(f"optimal FRR (real):    {optimum.real:.4f}  expected time {_fmt(optimum.real_time, unit)}")
            frr = optimum.real
    elif frr_range is not None:
        scan = frr_scan(chain, list(range(frr_range[0], frr_range[1] + 1)), args.solver)
        doc["scan"] = [[f, _num(t)] for f, t in scan]
        lines.append("FRR   expected time (" + unit + ")")
        lines += [f"{f:>3g}   {_fmt(t)}" for f, t in scan]
        frr = None
    return frr, optimum
