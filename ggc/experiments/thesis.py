"""The thesis's Matlab experiments (Chapter 5, Figs. 5.2-5.7) on the 23-module hexapod, one
function per figure, and :data:`EXPERIMENTS`, the table of every experiment ``ggc experiment``
runs (these and the kinematic engine's, :mod:`ggc.experiments.kinematic`). Each writes
``figN.png`` and its data (``.json`` ggc-sim/1 for runs, ``.csv`` tidy rows for sweeps) into an
output folder, and returns a one-paragraph summary.

All use the ``thesis`` engine (the Matlab scheduler) with N = 23 modules, as in the thesis.
The FRR for the ASA figures is not stated in the thesis; we use 6, its Fig. 5.2 value.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ggc.emit import sim_results
from ggc.errorcodes import FILE_NOT_FOUND
from ggc.experiments import kinematic
from ggc.output import write_output
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.metrics import summarize
from ggc.sim.params import SimParams
from ggc.sim.plots import plot_histogram, plot_progress, plot_seeds, plot_sweep
from ggc.sim.results import ProgressBar, RunSpec, run_trials
from ggc.sim.sweep import Grid, run_sweep, summary_rows, tidy_csv

__all__ = ["EXPERIMENTS", "Experiment", "ExperimentOptions", "hexapod"]

N_HEXAPOD = 23


@dataclass(frozen=True, slots=True)
class ExperimentOptions:
    out_dir: str
    seed: int = 1
    trials: int | None = None  # None: the thesis's count
    jobs: int = 1
    max_time: float | None = None
    progress: bool = False


@dataclass(frozen=True, slots=True)
class Experiment:
    name: str
    claim: str
    run: Callable[[RuleSet, ExperimentOptions], str]


def hexapod() -> RuleSet:
    """The thesis's hexapod, from the repository's grammars/hexapod.gg."""
    from ggc.diagnostics import Diagnostic, GgcError
    from ggc.pipeline import compile_source

    here = Path(__file__).resolve().parents[2] / "grammars" / "hexapod.gg"
    if not here.exists():
        raise GgcError(Diagnostic(f"the experiments need {here}, which is not there", FILE_NOT_FOUND,
                                  path=str(here), hint="run ggc experiment from a ggc source checkout"))
    return compile_source(str(here)).ruleset


def _path(o: ExperimentOptions, name: str) -> str:
    return os.path.join(o.out_dir, name)


def _sample_run(rs: RuleSet, o: ExperimentOptions, name: str, asa: ASAParams | None) -> str:
    spec = RunSpec(rs.reweighed(6), "thesis", N_HEXAPOD, SimParams(max_time=o.max_time, asa=asa, sample_cap=1024),
                   o.seed, o.trials or 1)
    res = run_trials(spec, o.jobs)
    write_output(_path(o, f"{name}.json"), sim_results.convert(spec, res, source="hexapod"))
    if asa is None:
        plot_progress(_path(o, f"{name}.png"), res[:1], N_HEXAPOD, "frames",
                      "Fig. 5.2: hexapod (23 modules), FRR 6, sample run")
    else:
        plot_seeds(_path(o, f"{name}.png"), res[:1], "frames",
                   f"Fig. 5.4: ASA, MSI {asa.msi:g}, MPP {asa.mpp:g}: seeds over time")
    r = res[0]
    return (f"{name}: seed {r.seed}: completed={r.completed} at {r.time} frames; "
            f"peak seeds {max(r.series.seeds)}")


def fig52(rs: RuleSet, o: ExperimentOptions) -> str:
    return _sample_run(rs, o, "fig5.2", None)


def fig54(rs: RuleSet, o: ExperimentOptions) -> str:
    return _sample_run(rs, o, "fig5.4", ASAParams(msi=50, mpp=1.0, psplit=0.0))


def _sweep(rs: RuleSet, o: ExperimentOptions, name: str, grid: Grid, x: str, group: str | None,
           trials: int, title: str, logy: bool = False, engine: str = "thesis") -> str:
    bar = ProgressBar(name, None if o.progress else False)
    pts = run_sweep(rs, engine, grid, o.trials or trials, o.seed, o.max_time, o.jobs, progress=bar)
    write_output(_path(o, f"{name}.csv"), tidy_csv(pts, engine))
    rows = summary_rows(pts)
    unit = "frames" if engine == "thesis" else "time units"
    plot_sweep(_path(o, f"{name}.png"), rows, x, group, unit, title, logy)
    lines = [f"{name}:"]
    for r in rows:
        key = ", ".join(f"{k}={r[k]}" for k in ("frr", "msi", "mpp") if r[k] is not None)
        mean = "-" if r["mean"] is None else f"{r['mean']:.0f}"
        std = "-" if r["std"] is None else f"{r['std']:.0f}"
        lines.append(f"  {key}: mean {mean} ± {std} {unit}, yield {100 * r['yield']:.0f}%")
    return "\n".join(lines)


def fig53(rs: RuleSet, o: ExperimentOptions) -> str:
    grid = Grid(frr=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 15.0, 20.0, 30.0, 40.0, 50.0),
                modules=(N_HEXAPOD,))
    return _sweep(rs, o, "fig5.3", grid, "frr", None, 30,
                  "Fig. 5.3: hexapod, mean completion time vs FRR (± std)", logy=True)


def fig55(rs: RuleSet, o: ExperimentOptions) -> str:
    grid = Grid(frr=(6.0,), modules=(N_HEXAPOD,), msi=(50.0, 100.0, 200.0, 300.0, 400.0, 500.0),
                mpp=(1.0, 0.75, 0.5, 0.25), psplit=(0.0,))
    return _sweep(rs, o, "fig5.5", grid, "msi", "mpp", 30,
                  "Fig. 5.5: ASA, mean completion time vs MSI per MPP (FRR 6)")


def fig55_ssa(rs: RuleSet, o: ExperimentOptions) -> str:
    grid = Grid(frr=(6.0,), modules=(N_HEXAPOD,), msi=(0.5, 1.0, 2.0, 4.0, 8.0, 16.0),
                mpp=(1.0, 0.5, 0.25), psplit=(0.0,))
    return _sweep(rs, o, "fig5.5-ssa", grid, "msi", "mpp", 30,
                  "Fig. 5.5 with the CTMC engine: mean time vs MSI per MPP (FRR 6)", engine="ssa")


def _histogram(rs: RuleSet, o: ExperimentOptions, name: str, msi: float) -> str:
    spec = RunSpec(rs.reweighed(6), "thesis", N_HEXAPOD,
                   SimParams(max_time=o.max_time, asa=ASAParams(msi=msi, mpp=1.0), sample_cap=8),
                   o.seed, o.trials or 100)
    res = run_trials(spec, o.jobs, ProgressBar(name, None if o.progress else False))
    write_output(_path(o, f"{name}.json"), sim_results.convert(spec, res, source="hexapod", series=False))
    plot_histogram(_path(o, f"{name}.png"), res, "frames",
                   f"Fig. {name[3:]}: ASA, MSI {msi:g}, MPP 1, FRR 6", bins=25)
    s = summarize(res)
    return (f"{name}: {s.completed}/{s.trials} completed; mean {s.mean:.0f}, median {s.median:.0f}, "
            f"std {s.std:.0f} frames" if s.mean is not None and s.std is not None and s.median is not None
            else f"{name}: {s.completed}/{s.trials} completed")


def fig56(rs: RuleSet, o: ExperimentOptions) -> str:
    return _histogram(rs, o, "fig5.6", 50.0)


def fig57(rs: RuleSet, o: ExperimentOptions) -> str:
    return _histogram(rs, o, "fig5.7", 500.0)


EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    Experiment("fig5.2", "progress fluctuates, then the structure completes and stays (FRR 6)", fig52),
    Experiment("fig5.3", "FRR <= 3: no complete structure in the run; time falls with FRR, then rises", fig53),
    Experiment("fig5.4", "ASA (MSI 50, MPP 1): after parallel growth a single seed prevails", fig54),
    Experiment("fig5.5", "time linear in MSI; lower MPP slower, still 100% yield", fig55),
    Experiment("fig5.5-ssa", "the same sweep with the CTMC engine (MSI in time units)", fig55_ssa),
    Experiment("fig5.6", "MSI 50: most completions in 1000-1750 frames", fig56),
    Experiment("fig5.7", "MSI 500: most completions in 4000-5500 frames", fig57),
    Experiment("ps5.8", "Player/Stage Fig. 5.8: low MSI assembles the snake faster than high MSI",
               kinematic.fig58),
    Experiment("ps5.9", "Player/Stage Fig. 5.9: MSI 60 keeps seeds in check; with 180 they grow to ~3",
               kinematic.fig59),
    Experiment("ps5.10", "Player/Stage Fig. 5.10: parallel structures with MSI 180 s", kinematic.fig510),
    Experiment("kin-hexapod23", "kinematic: the 23-module hexapod with 23 modules (ASA MSI 60 s)",
               kinematic.hexapod23),
    Experiment("kin-hexapod115", "kinematic: a hexapod among 115 modules (5 hexapods' worth)",
               kinematic.hexapod115),
)}
