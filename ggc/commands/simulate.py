"""``ggc simulate``: K seeded trials of a rule set on one engine, written as ggc-sim/1."""

from __future__ import annotations

import argparse
import sys

from ggc.commands.argtypes import positive_int, positive_number, probability, seed_int
from ggc.commands.common import (
    Subparsers,
    add_input_options,
    check_engine,
    check_png,
    load_input,
    simulation_modules,
)
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc simulate`` to the subcommands."""
    s = sub.add_parser("simulate", help="simulate a rule set (thesis scheduler or CTMC), with ASA",
                       description="Run K seeded trials of a rule set and write ggc-sim/1 results. "
                                   "Trial i has seed S+i: --seed S+i --trials 1 re-runs it alone.")
    s.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(s)
    s.add_argument("--engine", default="thesis", metavar="NAME",
                   help="thesis: the Chapter 3 scheduler, time in frames (default); "
                        "ssa: continuous-time Markov chain (Gillespie), time in rate units; "
                        "kinematic: 2D robots in an arena, time in seconds; kinematic-ps: the same "
                        "with the thesis's Player/Stage protocol; "
                        "or any engine registered with ggc.sim.register_engine")
    s.add_argument("--trials", type=positive_int, default=1, metavar="K")
    s.add_argument("--seed", type=seed_int, default=0, metavar="S")
    s.add_argument("--modules", type=positive_int, metavar="N", help="modules in the environment "
                   "(default: the file's 'modules', else the target's size)")
    g = s.add_argument_group("ASA (Accelerated Self-Assembly, broadcast)")
    g.add_argument("--asa", action="store_true", help="turn ASA on")
    g.add_argument("--msi", type=positive_number, metavar="I",
                   help="message sending interval, frames or time units (default 50)")
    g.add_argument("--mpp", type=probability, metavar="P", help="message propagation probability (default 1)")
    g.add_argument("--psplit", type=probability, metavar="Q",
                   help="probability that a seed of equal size decomposes (default 0)")
    s.add_argument("--max-time", type=positive_number, metavar="T",
                   help="give up a trial at T frames (thesis, default 200000), time units (ssa, "
                        "default 20000) or seconds (kinematic, default 3600)")
    s.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="worker processes (default 1)")
    s.add_argument("--out", "-o", metavar="results.json",
                   help="ggc-sim/1 results ('-': stdout); without it only the summary is printed")
    s.add_argument("--plot", metavar="out.png", help="draw progress, seeds and the completion-time histogram")
    s.add_argument("--no-series", action="store_true", help="leave the time series out of the results")
    s.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    s.add_argument("--animate", metavar="out.html|out.gif",
                   help="kinematic engine: animate the first trial (self-contained HTML page or GIF)")
    s.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Run the trials; write the results, the animation and the plot asked for; a summary."""
    from ggc.emit import sim_results
    from ggc.sim.engine import ASAParams, SimParams, get_engine
    from ggc.sim.metrics import summarize
    from ggc.sim.plots import plot_run
    from ggc.sim.results import ProgressBar, RunSpec, run_trials

    check_engine(args.engine)
    asa = None
    if not args.asa and any(v is not None for v in (args.msi, args.mpp, args.psplit)):
        raise UsageError("--msi, --mpp and --psplit need --asa")
    if args.asa:
        asa = ASAParams(msi=float(args.msi if args.msi is not None else 50),
                        mpp=args.mpp if args.mpp is not None else 1.0,
                        psplit=args.psplit if args.psplit is not None else 0.0)
    if args.animate and not args.engine.startswith("kinematic"):
        raise UsageError("--animate needs --engine kinematic (or kinematic-ps)")
    rs = load_input(args, sources).ruleset
    n = simulation_modules(args, rs)
    spec = RunSpec(rs, args.engine, n, SimParams(max_time=args.max_time, asa=asa), args.seed, args.trials)
    if args.animate:  # checked before the trials run, so that a bad path costs nothing
        from ggc.sim.kinematic.animation import check_animation_path

        check_animation_path(args.animate)
    results = run_trials(spec, args.jobs, ProgressBar("simulate"))
    if args.out is not None:
        write_output(args.out, sim_results.convert(spec, results, source=args.file, series=not args.no_series))
    if args.animate:
        from ggc.sim.kinematic.animation import write_animation

        write_animation(args.animate, rs, n, spec.params, args.seed,
                        getattr(get_engine(args.engine), "kparams", None))
    if args.plot:
        check_png(args.plot)
        unit = get_engine(args.engine).time_unit
        title = f"{rs.target.name}: {args.engine}, N = {n}, FRR {rs.frr:g}" + (
            f", ASA MSI {asa.msi:g} MPP {asa.mpp:g}" if asa else "")
        plot_run(args.plot, results, rs.target.size, unit, title)
    if not args.quiet:
        s = summarize(results)
        mean = "-" if s.mean is None else f"{s.mean:.6g}"
        sys.stderr.write(f"ggc: {s.completed}/{s.trials} trials completed; mean time {mean} "
                         f"{get_engine(args.engine).time_unit}\n")
    return EXIT_OK
