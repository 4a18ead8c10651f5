"""``ggc run``: execute an experiment file (a run or a sweep described in TOML)."""

from __future__ import annotations

import argparse
import os
import sys

from ggc.commands.argtypes import positive_int
from ggc.commands.common import Subparsers
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK

__all__ = ["register", "run"]


def register(sub: Subparsers) -> None:
    """Add ``ggc run`` to the subcommands."""
    r = sub.add_parser("run", help="run an experiment file (TOML: a run, a sweep, an analysis or a layout)",
                       description="Run the experiment an EXPERIMENT.toml file describes (input, engine, "
                                   "seeds, trials, ASA, the kinematic world, the grid of a sweep, "
                                   "outputs; docs/experiments.md) and write its outputs, each with a "
                                   "record of what reproduces it. The thesis's figures ship as such "
                                   "files in experiments/.")
    r.add_argument("file", metavar="EXPERIMENT.toml")
    r.add_argument("--out-dir", default=".", metavar="DIR", help="where the outputs go (default: here)")
    r.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="worker processes (default 1)")
    r.add_argument("--resume", action="store_true",
                   help="finish an interrupted run or sweep from its journal (RESULTS.partial beside "
                        "its results)")
    add_progress_option(r)
    r.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Read the experiment file, run it, and print its one-line summary."""
    from ggc.experiments.files import execute, journals, read_experiment

    if not os.path.isdir(args.out_dir):
        raise UsageError(f"--out-dir {args.out_dir}: no such directory")
    exp = read_experiment(args.file)
    if args.resume and exp.kind not in ("run", "sweep"):
        raise UsageError(f"--resume: only a run or a sweep keeps a journal to resume, not a {exp.kind}")
    try:
        with ProgressDisplay(args.progress) as display:
            summary = execute(exp, args.out_dir, args.jobs, display, args.resume)
    except KeyboardInterrupt:
        kept = [j for j in journals(exp, args.out_dir) if os.path.exists(j)]
        if kept:
            sys.stderr.write(f"\nggc: the finished trials are kept in {', '.join(kept)}; run the same "
                             f"command with --resume to finish the {exp.kind}\n")
        raise
    sys.stdout.write(summary + "\n")
    return EXIT_OK
