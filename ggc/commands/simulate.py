"""``ggc simulate``: K seeded trials of a rule set on one engine, written as ggc-sim/1."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ggc.commands.argtypes import positive_int, positive_number, probability, seconds, seed_int
from ggc.commands.common import (
    Subparsers,
    add_input_options,
    add_plot_options,
    check_engine,
    check_plot,
    command_arguments,
    load_input,
    simulation_modules,
)
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_OK
from ggc.output import write_output

if TYPE_CHECKING:  # the simulator loads on use (see docs/architecture.md, rule 4)
    from ggc.sim.metrics import TrialResult
    from ggc.sim.plots import ExactCurve
    from ggc.sim.results import RunSpec

__all__ = ["register", "run", "exact_curve", "EXACT_SEMANTICS", "EXACT_MAX_STATES"]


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
                        "kinematic: 2D robots in an arena running the module controller ggc firmware "
                        "generates (needs a C compiler), time in seconds; kinematic-reference: the same "
                        "world with the decisions taken in Python; kinematic-ps: the Python world with "
                        "the thesis's Player/Stage protocol; "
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
    w = s.add_argument_group("the firmware world's radio and camera (--engine kinematic)")
    w.add_argument("--loss", type=probability, metavar="P",
                   help="probability that a radio message is lost (default 0; docked ports never lose one)")
    w.add_argument("--latency", type=seconds, metavar="S", help="radio delivery delay in seconds (default 0)")
    w.add_argument("--radio-range", type=positive_number, metavar="R",
                   help="how far a radio message reaches, in module sides (default: the whole arena)")
    w.add_argument("--occlusion", action="store_true",
                   help="the camera does not see a module hidden behind a nearer one")
    w.add_argument("--firmware", metavar="DIR",
                   help="run the controller of DIR, a ggc firmware folder for this input whose C sources "
                        "may be edited (default: the files ggc firmware writes, built in the cache)")
    s.add_argument("--max-time", type=positive_number, metavar="T",
                   help="give up a trial at T frames (thesis, default 200000), time units (ssa, "
                        "default 20000) or seconds (kinematic, default 3600)")
    s.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="worker processes (default 1)")
    s.add_argument("--out", "-o", metavar="results.json",
                   help="ggc-sim/1 results ('-': stdout); without it only the summary is printed")
    add_plot_options(s, "draw progress, seeds, the completion curve (with the exact one of ggc analyze "
                        "overlaid when the chain is small) and the completion-time histogram")
    s.add_argument("--no-series", action="store_true", help="leave the time series out of the results")
    add_progress_option(s)
    s.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    s.add_argument("--animate", metavar="out.html|out.gif",
                   help="kinematic engine: animate the first trial (self-contained HTML page or GIF)")
    s.set_defaults(func=run)


#: The engines whose trials ``ggc analyze`` solves exactly, with its semantics for each.
EXACT_SEMANTICS = {"thesis": "thesis", "ssa": "ctmc"}
#: The largest chain solved for the exact curve of a plot (a few seconds at most).
EXACT_MAX_STATES = 20_000


def exact_curve(spec: RunSpec, results: Sequence[TrialResult]) -> ExactCurve | None:
    """The exact completion curve of the chain ``spec``'s trials sample, over the span they
    ran, when ``ggc analyze`` gives it: an engine it models (thesis, ssa), no ASA, and a chain of
    at most :data:`EXACT_MAX_STATES` states. None otherwise."""
    from ggc.analyze.solve import analyse
    from ggc.model.chain import ChainTooLarge, build_chain
    from ggc.sim.engine import get_engine

    semantics = EXACT_SEMANTICS.get(spec.engine)
    if semantics is None or spec.params.asa is not None or not results:
        return None
    try:
        chain = build_chain(spec.ruleset, spec.n_modules, semantics, EXACT_MAX_STATES)
    except ChainTooLarge:
        return None
    if chain.time_unit != get_engine(spec.engine).time_unit:
        return None
    try:
        res = analyse(chain, None, 201, max(r.end_time for r in results))
    except ArithmeticError:
        return None
    return (res.curve_times, res.curve_probability) if res.curve_times else None


def world_params(args: argparse.Namespace) -> Any:
    """The KinematicParams of ``--loss``, ``--latency``, ``--radio-range`` and ``--occlusion``
    over the engine's own, or None when none is given; UsageError unless the engine is the
    firmware world (whose modules' controllers talk by radio and whose camera is native)."""
    given = {"loss": args.loss, "latency": args.latency, "radio_range": args.radio_range,
             "occlusion": True if args.occlusion else None}
    given = {k: v for k, v in given.items() if v is not None}
    if not given:
        return None
    from ggc.sim.engine import get_engine
    from ggc.sim.kinematic.params import FIRMWARE_ENGINES

    if args.engine not in FIRMWARE_ENGINES:
        flag = "--" + next(iter(given)).replace("_", "-")
        raise UsageError(f"{flag} is the firmware world's: it needs --engine kinematic, not {args.engine}")
    engine: Any = get_engine(args.engine)
    try:
        return dataclasses.replace(engine.kparams, **given)
    except ValueError as exc:
        raise UsageError(f"the firmware world's radio: {exc}") from None


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Run the trials; write the results, the animation and the plot asked for; a summary."""
    from ggc.emit import sim_results
    from ggc.sim.engine import ASAParams, SimParams, get_engine
    from ggc.sim.kinematic.params import FIRMWARE_ENGINES
    from ggc.sim.metrics import summarize
    from ggc.sim.plots import plot_run
    from ggc.sim.results import RunSpec, controller_record, reproducibility, run_trials

    check_engine(args.engine)
    asa = None
    if not args.asa and any(v is not None for v in (args.msi, args.mpp, args.psplit)):
        raise UsageError("--msi, --mpp and --psplit need --asa")
    if args.asa:
        asa = ASAParams(msi=float(args.msi if args.msi is not None else 50),
                        mpp=args.mpp if args.mpp is not None else 1.0,
                        psplit=args.psplit if args.psplit is not None else 0.0)
    if args.animate and not args.engine.startswith("kinematic"):
        raise UsageError("--animate needs --engine kinematic (or kinematic-reference, kinematic-ps)")
    kparams = world_params(args)
    # The world the trials run in: the one the options give, else the engine's own.
    world = kparams if kparams is not None else getattr(get_engine(args.engine), "kparams", None)
    rs = load_input(args, sources).ruleset
    n = simulation_modules(args, rs)
    spec = RunSpec(rs, args.engine, n, SimParams(max_time=args.max_time, asa=asa), args.seed, args.trials,
                   kparams)
    if args.plot:  # checked before the trials run, so that a bad path costs nothing
        check_plot(args.plot)
    if args.animate:
        from ggc.sim.kinematic.animation import check_animation_path

        check_animation_path(args.animate)
    if args.firmware is not None and args.engine not in FIRMWARE_ENGINES:
        raise UsageError(f"--firmware runs a module controller: it needs --engine kinematic, not {args.engine}")
    if args.engine.startswith("kinematic"):
        from ggc.experiments.firmware import install

        install()
        if args.firmware is not None:
            from ggc.sim.kinematic.engine import use_firmware_folder

            use_firmware_folder(rs, args.firmware)
    with ProgressDisplay(args.progress) as display:
        results = run_trials(spec, args.jobs, display("ggc simulate"),
                             lambda label: display("ggc simulate: " + label))
    if args.out is not None:
        how = {"command": {"name": "simulate", "arguments": command_arguments(args)}}
        record = reproducibility(args.file, sources[args.file].text, how,
                                 world,
                                 controller_record(args.engine, rs))
        write_output(args.out, sim_results.convert(spec, results, source=args.file, series=not args.no_series,
                                                   record=record))
    if args.animate:
        from ggc.sim.kinematic.animation import write_animation

        write_animation(args.animate, rs, n, spec.params, args.seed,
                        world, args.engine)
    if args.plot:
        unit = get_engine(args.engine).time_unit
        title = f"{rs.target.name}: {args.engine}, N = {n}, FRR {rs.frr:g}" + (
            f", ASA MSI {asa.msi:g} MPP {asa.mpp:g}" if asa else "")
        plot_run(args.plot, results, rs.target.size, unit, title, exact_curve(spec, results), args.dpi)
    if not args.quiet:
        s = summarize(results)
        mean = "-" if s.mean is None else f"{s.mean:.6g}"
        sys.stderr.write(f"ggc: {s.completed}/{s.trials} trials completed; mean time {mean} "
                         f"{get_engine(args.engine).time_unit}\n")
    return EXIT_OK
