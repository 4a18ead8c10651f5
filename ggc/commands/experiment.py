"""``ggc experiment``: reproduce a figure of the thesis's Chapter 5."""

from __future__ import annotations

import argparse
import os
import sys

from ggc.commands.argtypes import positive_int, positive_number, seed_int
from ggc.commands.common import Subparsers
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK

__all__ = ["register", "run", "EXPERIMENT_NAMES"]

#: The experiments of ggc.experiments.thesis' table, named here so that
#: building the parser imports no simulator (a test keeps the two in step): every ggc command builds
#: this parser, and most of them never simulate.
EXPERIMENT_NAMES = ("fig5.2", "fig5.3", "fig5.4", "fig5.5", "fig5.5-ssa", "fig5.6", "fig5.7",
                    "ps5.8", "ps5.9", "ps5.10", "kin-hexapod23", "kin-hexapod115")


def register(sub: Subparsers) -> None:
    """Add ``ggc experiment`` to the subcommands."""
    e = sub.add_parser("experiment", help="reproduce a figure of the thesis (Chapter 5)",
                       description="Reproduce one of the thesis's figures: the Matlab experiments "
                                   "on the hexapod and the Player/Stage ones with the kinematic "
                                   "engine. Each prints the thesis's claim beside ours; "
                                   "docs/simulate.md and docs/kinematic.md compare them.")
    e.add_argument("name", metavar="NAME", help="one of " + ", ".join(EXPERIMENT_NAMES) + ", or all")
    e.add_argument("--out-dir", default=".", metavar="DIR")
    e.add_argument("--seed", type=seed_int, default=1, metavar="S")
    e.add_argument("--trials", type=positive_int, metavar="K", help="trials per point (default: the thesis's)")
    e.add_argument("--jobs", type=positive_int, default=1, metavar="J")
    e.add_argument("--max-time", type=positive_number, metavar="T", help="frames (default 200000)")
    e.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Run the experiment(s) named; each prints its comparison with the thesis on stdout."""
    from ggc.experiments.thesis import EXPERIMENTS, ExperimentOptions, hexapod

    if args.name != "all" and args.name not in EXPERIMENTS:
        raise UsageError(f"no experiment '{args.name}'; choose one of {', '.join(EXPERIMENTS)}, or all")

    if not os.path.isdir(args.out_dir):
        raise UsageError(f"--out-dir {args.out_dir}: no such directory")
    opts = ExperimentOptions(args.out_dir, args.seed, args.trials, args.jobs, args.max_time,
                             progress=sys.stderr.isatty())
    rs = hexapod()
    names = list(EXPERIMENTS) if args.name == "all" else [args.name]
    for name in names:
        sys.stdout.write(EXPERIMENTS[name].run(rs, opts) + "\n")
        sys.stdout.flush()
    return EXIT_OK
