"""``ggc plot``: draw the figure of a results file or a sweep's CSV again, without simulating."""

from __future__ import annotations

import argparse

from ggc.commands.common import Subparsers, add_plot_options, check_plot
from ggc.diagnostics import Diagnostic, GgcError, SourceFile, UsageError
from ggc.errorcodes import BAD_FORMAT, EXIT_OK

__all__ = ["register", "run"]

_PARAMETERS = ("frr", "modules", "msi", "mpp", "psplit")


def register(sub: Subparsers) -> None:
    """Add ``ggc plot`` to the subcommands."""
    p = sub.add_parser("plot", help="re-plot a ggc-sim/1 results file or a sweep CSV",
                       description="Draw the figure of ggc simulate --plot from its ggc-sim/1 results, "
                                   "or the figure of ggc sweep --plot from its tidy CSV, without "
                                   "running a trial. The exact completion curve is drawn by "
                                   "simulate --plot only (it needs the rule set).")
    p.add_argument("file", metavar="RESULTS.json|SWEEP.csv")
    add_plot_options(p, "the figure to write (required)", "--out", "-o")
    p.add_argument("--x", choices=_PARAMETERS, metavar="PARAM",
                   help="a sweep's horizontal axis (default: the first parameter the grid varies)")
    p.add_argument("--group", choices=_PARAMETERS, metavar="PARAM",
                   help="a sweep's one line per value (default: the second varied parameter)")
    p.add_argument("--logy", action="store_true", help="a sweep's time axis logarithmic")
    p.add_argument("--title", metavar="TEXT", help="the figure's title")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Read the file and draw its figure."""
    if args.plot is None:
        raise UsageError("ggc plot needs --out FIG.png|.pdf|.svg (or -o)")
    check_plot(args.plot)
    from ggc.inputs import read_source

    text = read_source(args.file).text
    if text.lstrip().startswith("{"):
        _plot_results(args)
    else:
        _plot_sweep(args)
    return EXIT_OK


def _unit(engine: str) -> str:
    from ggc.sim.engine import engine_names, get_engine

    return get_engine(engine).time_unit if engine in engine_names() else "time"


def _plot_results(args: argparse.Namespace) -> None:
    from ggc.sim.plots import plot_run
    from ggc.sim.results import load_results, trial_from_json

    doc = load_results(args.file)
    try:
        trials = [trial_from_json(t) for t in doc["trials"]]
        p, target = doc["parameters"], doc["target"]
        title = args.title or (f"{target['name']}: {p['engine']}, N = {p['modules']}, FRR {p['frr']:g}"
                               + (f", ASA MSI {p['asa']['msi']:g} MPP {p['asa']['mpp']:g}" if p["asa"] else ""))
        unit, size = str(p["time_unit"]), int(target["size"])
    except (KeyError, TypeError, ValueError) as exc:
        raise GgcError(Diagnostic(f"'{args.file}': a ggc-sim/1 file without its {exc} field", BAD_FORMAT,
                                  path=args.file)) from None
    plot_run(args.plot, trials, size, unit, title, None, args.dpi)


def _plot_sweep(args: argparse.Namespace) -> None:
    from ggc.sim.plots import plot_sweep
    from ggc.sim.sweep import read_tidy_csv

    engine, points = read_tidy_csv(args.file)
    varied = [k for k in _PARAMETERS if len({p[k] for p, _ in points}) > 1]
    x = args.x or (varied[0] if varied else "frr")
    group = args.group or next((k for k in varied if k != x), None)
    if group == x:
        raise UsageError(f"--group {group}: the same parameter as --x")
    title = args.title or f"{args.file}: sweep over {', '.join(varied) or x}"
    plot_sweep(args.plot, points, x, group, _unit(engine), title, args.logy, args.dpi)
