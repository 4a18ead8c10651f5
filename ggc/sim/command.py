"""The ``simulate``, ``sweep``, ``experiment`` and ``export`` subcommands."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ggc.cliutil import (
    EXIT_OK,
    UsageError,
    add_input_options,
    check_directory,
    load_input,
    positive_int,
    positive_number,
    probability,
    seed_int,
    write_output,
)
from ggc.diagnostics import SourceFile

__all__ = ["register", "EXPERIMENT_NAMES"]

#: The experiments of ggc.sim.experiments and ggc.sim.kinematic.experiments, named here so that
#: building the parser imports neither (a test keeps the two in step).
EXPERIMENT_NAMES = ("fig5.2", "fig5.3", "fig5.4", "fig5.5", "fig5.5-ssa", "fig5.6", "fig5.7",
                    "ps5.8", "ps5.9", "ps5.10", "kin-hexapod23", "kin-hexapod115")


def _list(kind: Any) -> Any:
    def parse(text: str) -> list[Any]:
        return [kind(part) for part in text.split(",") if part.strip()]
    return parse


def _check_engine(name: str) -> None:
    import ggc.sim.kinematic  # noqa: F401  (registers the kinematic engine, issue 5)
    from ggc.sim.engine import engine_names

    if name not in engine_names():
        raise UsageError(f"--engine {name}: no such engine; choose one of {', '.join(engine_names())}")


def register(sub: Any) -> None:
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
    _asa_options(s)
    s.add_argument("--max-time", type=positive_number, metavar="T",
                   help="give up a trial at T frames (thesis, default 200000), time units (ssa, "
                        "default 20000) or seconds (kinematic, default 3600)")
    s.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="worker processes (default 1)")
    s.add_argument("--out", "-o", metavar="results.json",
                   help="ggc-sim/1 results ('-': stdout); without it only the summary is printed")
    s.add_argument("--plot", metavar="out.png", help="draw progress, seeds and the completion-time histogram")
    s.add_argument("--no-series", action="store_true", help="leave the time series out of the results")
    s.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    # Issue 5 (kinematic engine).
    s.add_argument("--animate", metavar="out.html|out.gif",
                   help="kinematic engine: animate the first trial (self-contained HTML page or GIF)")
    s.set_defaults(func=_cmd_simulate)

    w = sub.add_parser("sweep", help="simulate a grid of FRR / MSI / MPP / Psplit / N",
                       description="K trials per grid point, on local cores or a Dask cluster; writes a "
                                   "tidy CSV (one row per trial) and a plot of mean time against the "
                                   "first varied parameter.")
    w.add_argument("file", metavar="FILE.gg|rules.json")
    add_input_options(w, frr=False)
    w.add_argument("--engine", default="thesis", metavar="NAME", help="as for simulate (default thesis)")
    w.add_argument("--frr", type=_list(positive_number), metavar="M,...", help="FRR values (default: the file's)")
    w.add_argument("--modules", type=_list(positive_int), metavar="N,...")
    w.add_argument("--msi", type=_list(positive_number), metavar="I,...", help="MSI values (turns ASA on)")
    w.add_argument("--mpp", type=_list(probability), metavar="P,...")
    w.add_argument("--psplit", type=_list(probability), metavar="Q,...")
    w.add_argument("--trials", type=positive_int, default=10, metavar="K")
    w.add_argument("--seed", type=seed_int, default=0, metavar="S")
    w.add_argument("--max-time", type=positive_number, metavar="T")
    w.add_argument("--jobs", type=positive_int, default=1, metavar="J")
    w.add_argument("--dask", metavar="ADDRESS", help="run on an existing Dask scheduler (tcp://host:port)")
    w.add_argument("--out", "-o", required=True, metavar="sweep.csv")
    w.add_argument("--plot", metavar="out.png")
    w.set_defaults(func=_cmd_sweep)

    # The experiments (and the engines they import) load only when one is run: every ggc
    # command builds this parser, and most of them never simulate.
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
    e.set_defaults(func=_cmd_experiment)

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
    x.set_defaults(func=_cmd_export)


def _asa_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("ASA (Accelerated Self-Assembly, broadcast)")
    g.add_argument("--asa", action="store_true", help="turn ASA on")
    g.add_argument("--msi", type=positive_number, metavar="I",
                   help="message sending interval, frames or time units (default 50)")
    g.add_argument("--mpp", type=probability, metavar="P", help="message propagation probability (default 1)")
    g.add_argument("--psplit", type=probability, metavar="Q",
                   help="probability that a seed of equal size decomposes (default 0)")


def _modules(args: argparse.Namespace, rs: Any) -> int:
    n = args.modules if args.modules is not None else (rs.modules or rs.target.size)
    if n < 2:
        raise UsageError("--modules: a simulation needs at least 2 modules")
    return int(n)


def _cmd_simulate(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.sim.engine import ASAParams, SimParams, get_engine
    from ggc.sim.plots import plot_run
    from ggc.sim.results import ProgressBar, RunSpec, dump_results, results_document, run_trials

    _check_engine(args.engine)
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
    n = _modules(args, rs)
    spec = RunSpec(rs, args.engine, n, SimParams(max_time=args.max_time, asa=asa), args.seed, args.trials)
    if args.animate:  # checked before the trials run, so that a bad path costs nothing
        from ggc.sim.kinematic.animation import check_animation_path

        check_animation_path(args.animate)
    results = run_trials(spec, args.jobs, ProgressBar("simulate"))
    doc = results_document(spec, results, args.file, with_series=not args.no_series)
    if args.out is not None:
        write_output(args.out, dump_results(doc))
    if args.animate:
        from ggc.sim.kinematic.animation import write_animation

        write_animation(args.animate, rs, n, spec.params, args.seed,
                        getattr(get_engine(args.engine), "kparams", None))
    if args.plot:
        _check_png(args.plot)
        unit = get_engine(args.engine).time_unit
        title = f"{rs.target.name}: {args.engine}, N = {n}, FRR {rs.frr:g}" + (
            f", ASA MSI {asa.msi:g} MPP {asa.mpp:g}" if asa else "")
        plot_run(args.plot, results, rs.target.size, unit, title)
    if not args.quiet:
        s = doc["summary"]
        mean = "-" if s["mean"] is None else f"{s['mean']:.6g}"
        sys.stderr.write(f"ggc: {s['completed']}/{s['trials']} trials completed; mean time {mean} "
                         f"{get_engine(args.engine).time_unit}\n")
    return EXIT_OK


def _check_png(path: str) -> None:
    if not path.lower().endswith(".png"):
        raise UsageError(f"--plot {path}: plots are written as .png")
    check_directory("--plot", path)


def _cmd_sweep(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.sim.engine import get_engine
    from ggc.sim.plots import plot_sweep
    from ggc.sim.results import ProgressBar
    from ggc.sim.sweep import Grid, run_sweep, summary_rows, tidy_csv

    _check_engine(args.engine)
    if args.msi is None and (args.mpp is not None or args.psplit is not None):
        raise UsageError("--mpp and --psplit are ASA parameters: give --msi too")
    rs = load_input(args, sources).ruleset
    grid = Grid(
        frr=tuple(float(f) for f in (args.frr or [rs.frr])),
        modules=tuple(args.modules or [rs.modules or rs.target.size]),
        msi=tuple(float(m) for m in args.msi) if args.msi else (None,),
        mpp=tuple(args.mpp or [1.0]), psplit=tuple(args.psplit or [0.0]))
    if min(grid.modules) < 2:
        raise UsageError("--modules: a simulation needs at least 2 modules")
    if args.plot:
        _check_png(args.plot)
    points = run_sweep(rs, args.engine, grid, args.trials, args.seed, args.max_time, args.jobs,
                       args.dask, ProgressBar("sweep"))
    write_output(args.out, tidy_csv(points, args.engine))
    if args.plot:
        varied = grid.varied() or ["frr"]
        plot_sweep(args.plot, summary_rows(points), varied[0], varied[1] if len(varied) > 1 else None,
                   get_engine(args.engine).time_unit, f"{rs.target.name}: sweep over {', '.join(varied)}")
    return EXIT_OK


def _cmd_experiment(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    import ggc.sim.kinematic.experiments  # noqa: F401  (adds the Player/Stage experiments, issue 5)
    from ggc.sim.experiments import EXPERIMENTS, ExperimentOptions, hexapod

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


def _cmd_export(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.emit.bngl import counter_abstraction, to_bngl, to_kappa

    rs = load_input(args, sources).ruleset
    n = _modules(args, rs)
    if args.prism or args.jani:  # issue 7: the writers live in ggc/emit/prism.py
        from ggc.emit.prism import export_jani, export_prism

        export = export_jani if args.jani else export_prism
        write_output(args.output, export(rs, n, args.semantics, None, args.file))
        return EXIT_OK
    net = counter_abstraction(rs, n, args.max_species)
    text = to_bngl(net, rs, n, args.file) if args.bngl else to_kappa(net, rs, n, args.file)
    write_output(args.output, text)
    return EXIT_OK
