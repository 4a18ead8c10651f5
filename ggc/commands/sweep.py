"""``ggc sweep``: K trials at every point of a grid of FRR, N, MSI, MPP and Psplit, as a CSV."""

from __future__ import annotations

import argparse
import os
import sys

from ggc.commands.argtypes import comma_list, positive_int, positive_number, probability, seed_int
from ggc.commands.common import (
    Subparsers,
    add_input_options,
    add_plot_options,
    check_directory,
    check_engine,
    check_plot,
    load_input,
)
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc sweep`` to the subcommands."""
    w = sub.add_parser("sweep", help="simulate a grid of FRR / MSI / MPP / Psplit / N",
                       description="K trials per grid point, on local cores or a Dask cluster; writes a "
                                   "tidy CSV (one row per trial) and a plot of mean time against the "
                                   "first varied parameter.")
    w.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(w, frr=False)
    w.add_argument("--engine", default="thesis", metavar="NAME", help="as for simulate (default thesis)")
    # The FRR values are grid points, not an override of the file's: each point re-weighs.
    w.add_argument("--frr", dest="frr_values", type=comma_list(positive_number), metavar="M,...",
                   help="FRR values (default: the file's)")
    w.add_argument("--modules", type=comma_list(positive_int), metavar="N,...")
    w.add_argument("--msi", type=comma_list(positive_number), metavar="I,...", help="MSI values (turns ASA on)")
    w.add_argument("--mpp", type=comma_list(probability), metavar="P,...")
    w.add_argument("--psplit", type=comma_list(probability), metavar="Q,...")
    w.add_argument("--trials", type=positive_int, default=10, metavar="K")
    w.add_argument("--seed", type=seed_int, default=0, metavar="S")
    w.add_argument("--max-time", type=positive_number, metavar="T")
    w.add_argument("--jobs", type=positive_int, default=1, metavar="J")
    w.add_argument("--dask", metavar="ADDRESS", help="run on an existing Dask scheduler (tcp://host:port)")
    w.add_argument("--out", "-o", required=True, metavar="sweep.csv")
    add_plot_options(w, "the completion time against the first varied parameter, one line per value "
                        "of the second, with the yield below")
    add_progress_option(w)
    w.add_argument("--resume", action="store_true",
                   help="finish an interrupted sweep: its finished trials are in OUT.partial, and "
                        "only the others run (the CSV is the same as an uninterrupted run's)")
    w.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Run the grid; write the tidy CSV and the plot asked for."""
    from ggc.sim.engine import get_engine
    from ggc.sim.plots import plot_sweep
    from ggc.sim.sweep import Grid, journal_path, observations, run_sweep, tidy_csv

    check_engine(args.engine)
    if args.msi is None and (args.mpp is not None or args.psplit is not None):
        raise UsageError("--mpp and --psplit are ASA parameters: give --msi too")
    rs = load_input(args, sources).ruleset
    grid = Grid(
        frr=tuple(float(f) for f in (args.frr_values or [rs.frr])),
        modules=tuple(args.modules or [rs.modules or rs.target.size]),
        msi=tuple(float(m) for m in args.msi) if args.msi else (None,),
        mpp=tuple(args.mpp or [1.0]), psplit=tuple(args.psplit or [0.0]))
    if min(grid.modules) < 2:
        raise UsageError("--modules: a simulation needs at least 2 modules")
    if args.plot:
        check_plot(args.plot)
    check_directory("--out", args.out)
    # Written to stdout, the CSV has no folder for a journal: such a sweep cannot resume.
    journal = journal_path(args.out) if args.out != "-" else None
    if journal is None and args.resume:
        raise UsageError("--resume: a sweep written to stdout (--out -) keeps no journal to resume")
    if args.engine.startswith("kinematic"):
        from ggc.experiments.firmware import install

        install()
    try:
        with ProgressDisplay(args.progress) as display:
            each = (lambda label: display("ggc sweep: " + label)) if args.engine.startswith("kinematic") else None
            points = run_sweep(rs, args.engine, grid, args.trials, args.seed, args.max_time, args.jobs,
                               args.dask, display("ggc sweep"), journal=journal, resume=args.resume, each=each)
    except KeyboardInterrupt:
        if journal is not None and os.path.exists(journal):
            sys.stderr.write(f"\nggc: the finished trials are kept in {journal}; run the same "
                             "command with --resume to finish the sweep\n")
        raise
    write_output(args.out, tidy_csv(points, args.engine))
    if journal is not None:
        os.unlink(journal)
    if args.plot:
        varied = grid.varied() or ["frr"]
        plot_sweep(args.plot, observations(points), varied[0], varied[1] if len(varied) > 1 else None,
                   get_engine(args.engine).time_unit, f"{rs.target.name}: sweep over {', '.join(varied)}",
                   dpi=args.dpi)
    return EXIT_OK
