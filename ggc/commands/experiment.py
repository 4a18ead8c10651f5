"""``ggc experiment``: run a shipped experiment file by name (a deprecated alias of ``ggc run``)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from ggc.commands.argtypes import positive_int, positive_number, seed_int
from ggc.commands.common import Subparsers, add_dpi_option
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.plotting import DEFAULT_DPI

__all__ = ["register", "run", "shipped_names"]


def shipped_names() -> list[str]:
    """The names of the shipped experiment files (``experiments/NAME.toml``), sorted."""
    from ggc.experiments.files import SHIPPED

    return sorted(n[:-5] for n in os.listdir(SHIPPED) if n.endswith(".toml"))


def register(sub: Subparsers) -> None:
    """Add ``ggc experiment`` to the subcommands."""
    e = sub.add_parser("experiment", help="run a shipped experiment file by name (deprecated: use ggc run)",
                       description="Deprecated alias of ggc run: run the shipped experiment file "
                                   "experiments/NAME.toml (installed with ggc) — the thesis's figures "
                                   "and every figure of the documentation — or all of them. "
                                   "--seed, --trials and --max-time override the file's for runs "
                                   "and sweeps; docs/experiments.md describes the files.")
    e.add_argument("name", metavar="NAME", help="an experiment file's name (fig5.2 … fig5.7, fig5.5-ssa, "
                                                "ps5.8, ps5.9, ps5.10, kin-hexapod23, …), or all")
    e.add_argument("--out-dir", default=".", metavar="DIR")
    e.add_argument("--seed", type=seed_int, metavar="S", help="first trial's seed (default: the file's)")
    e.add_argument("--trials", type=positive_int, metavar="K", help="trials per point (default: the file's)")
    e.add_argument("--jobs", type=positive_int, default=1, metavar="J")
    e.add_argument("--max-time", type=positive_number, metavar="T", help="time limit (default: the file's)")
    add_progress_option(e)
    add_dpi_option(e)
    e.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Run the experiment file(s) named; each prints its one-line summary on stdout."""
    from ggc.experiments.files import SHIPPED, execute, read_experiment

    names = shipped_names()
    if args.name != "all" and args.name not in names:
        raise UsageError(f"no experiment '{args.name}'; choose one of {', '.join(names)}, or all")
    if not os.path.isdir(args.out_dir):
        raise UsageError(f"--out-dir {args.out_dir}: no such directory")
    with ProgressDisplay(args.progress) as display:
        for name in names if args.name == "all" else [args.name]:
            exp = read_experiment(os.path.join(SHIPPED, f"{name}.toml"))
            if exp.kind in ("run", "sweep"):
                exp = dataclasses.replace(
                    exp, seed=exp.seed if args.seed is None else args.seed,
                    trials=exp.trials if args.trials is None else args.trials,
                    max_time=exp.max_time if args.max_time is None else float(args.max_time))
            if args.dpi != DEFAULT_DPI:
                exp = dataclasses.replace(exp, outputs=dataclasses.replace(exp.outputs, dpi=args.dpi))
            # Recorded as ggc run experiments/NAME.toml from a checkout records it.
            summary = execute(exp, args.out_dir, args.jobs, display, record_path=f"experiments/{name}.toml")
            sys.stdout.write(summary + "\n")
            sys.stdout.flush()
    return EXIT_OK
