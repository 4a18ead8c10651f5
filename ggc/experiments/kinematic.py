"""The thesis's Player/Stage experiments (section 5.1.2.2, Figs. 5.8-5.10) with the kinematic
engine, and the hexapod runs Player/Stage could not do, one function per figure.
``ggc.experiments.thesis.EXPERIMENTS`` lists them with their claims, so ``ggc experiment NAME``
runs them.

The scenario: the 5-module snake, 8 robots, ASA with MSI 60 s vs 180 s (Psplit varied), under
the thesis's Player/Stage protocol (the ``kinematic-ps`` engine, params.PLAYER_STAGE): a
wanderer docks only with a growth-point module it sees itself, and seeds start wherever the
target fits. The hexapod runs use the default protocol (``kinematic``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ggc.diagnostics import Diagnostic, GgcError
from ggc.emit import sim_results
from ggc.errorcodes import FILE_NOT_FOUND
from ggc.output import write_output
from ggc.plotting import pyplot, save_figure
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import PLAYER_STAGE as PS_PARAMS
from ggc.sim.metrics import summarize
from ggc.sim.params import SimParams
from ggc.sim.plots import plot_sweep
from ggc.sim.results import ProgressBar, RunSpec, run_trials
from ggc.sim.sweep import Grid, run_sweep, summary_rows, tidy_csv

if TYPE_CHECKING:  # ggc.experiments.thesis imports this module to list its experiments
    from ggc.experiments.thesis import ExperimentOptions

__all__ = ["snake5", "fig58", "fig59", "fig510", "hexapod23", "hexapod115"]

N_ROBOTS = 8
UNIT = "seconds"
#: The engine of the Player/Stage figures (the thesis's protocol).
PS_ENGINE = "kinematic-ps"
#: Default time limit of the Player/Stage scenario (s).
PS_MAX_TIME = 3600.0


def _grammar(name: str) -> RuleSet:
    from ggc.pipeline import compile_source

    here = Path(__file__).resolve().parents[2] / "grammars" / f"{name}.gg"
    if not here.exists():
        raise GgcError(Diagnostic(f"the experiments need {here}, which is not there", FILE_NOT_FOUND,
                                  path=str(here), hint="run ggc experiment from a ggc source checkout"))
    return compile_source(str(here)).ruleset


def snake5() -> RuleSet:
    return _grammar("snake5")


def _path(o: ExperimentOptions, name: str) -> str:
    return os.path.join(o.out_dir, name)


def fig58(_: RuleSet, o: ExperimentOptions) -> str:
    """Assembly time against MSI, one line per Psplit."""
    rs = snake5()
    grid = Grid(frr=(float(rs.frr),), modules=(N_ROBOTS,), msi=(30.0, 60.0, 120.0, 180.0),
                mpp=(1.0,), psplit=(0.0, 1.0))
    bar = ProgressBar("ps5.8", None if o.progress else False)
    pts = run_sweep(rs, PS_ENGINE, grid, o.trials or 8, o.seed, o.max_time or PS_MAX_TIME, o.jobs,
                    progress=bar)
    write_output(_path(o, "ps5.8.csv"), tidy_csv(pts, PS_ENGINE))
    rows = summary_rows(pts)
    plot_sweep(_path(o, "ps5.8.png"), rows, "msi", "psplit", UNIT,
               "Fig. 5.8 (kinematic): snake5, 8 robots: assembly time vs MSI")
    lines = ["ps5.8:"]
    for r in rows:
        mean = "-" if r["mean"] is None else f"{r['mean']:.0f}"
        std = "-" if r["std"] is None else f"{r['std']:.0f}"
        lines.append(f"  msi={r['msi']}, psplit={r['psplit']}: mean {mean} ± {std} s, "
                     f"yield {100 * r['yield']:.0f}%")
    return "\n".join(lines)


def fig59(_: RuleSet, o: ExperimentOptions) -> str:
    """Seeds over time, MSI 60 (left) and 180 (right)."""
    rs = snake5()
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), sharey=True)
    lines = ["ps5.9:"]
    for ax, msi in zip(axes, (60.0, 180.0)):
        spec = RunSpec(rs, PS_ENGINE, N_ROBOTS, SimParams(max_time=o.max_time or PS_MAX_TIME,
                                                            asa=ASAParams(msi=msi), sample_cap=1024),
                       o.seed, o.trials or 8)
        res = run_trials(spec, o.jobs)
        write_output(_path(o, f"ps5.9-msi{msi:g}.json"), sim_results.convert(spec, res, source="snake5"))
        for i, r in enumerate(res):
            ax.plot(r.series.time, r.series.seeds, drawstyle="steps-post", lw=1.2 if i == 0 else 0.6,
                    color="C1" if i == 0 else "0.5", alpha=1.0 if i == 0 else 0.4)
        ax.set_title(f"MSI {msi:g} s")
        ax.set_xlabel("time (s)")
        peaks = [max(r.series.seeds) for r in res]
        s = summarize(res)
        mean = "-" if s.mean is None else f"{s.mean:.0f}"
        lines.append(f"  MSI {msi:g}: peak seeds mean {sum(peaks) / len(peaks):.2f} (max {max(peaks)}), "
                     f"completed {s.completed}/{s.trials}, mean time {mean} s")
    axes[0].set_ylabel("number of seeds")
    axes[0].yaxis.get_major_locator().set_params(integer=True)
    fig.suptitle("Fig. 5.9 (kinematic): seeds over time, snake5, 8 robots")
    save_figure(fig, _path(o, "ps5.9.png"))
    plt.close(fig)
    return "\n".join(lines)


def fig510(_: RuleSet, o: ExperimentOptions) -> str:
    """A still of the arena at the moment of most parallel structures, MSI 180."""
    from ggc.sim.kinematic.animation import draw_frame, record_trial

    rs = snake5()
    params = SimParams(max_time=o.max_time or PS_MAX_TIME, asa=ASAParams(msi=180.0))
    best = None
    for seed in range(o.seed, o.seed + (o.trials or 10)):
        res, rec = record_trial(rs, N_ROBOTS, params, seed, cap=2000, kparams=PS_PARAMS)
        counts = [sum(1 for c in set(int(f[4 * i + 3]) for i in range(rec.n)) if c >= 5) for f in rec.frames]
        k = max(range(len(counts)), key=lambda j: counts[j])
        if best is None or counts[k] > best[0]:
            best = (counts[k], seed, k, rec, res)
    assert best is not None
    count, seed, k, rec, res = best
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5.3))
    draw_frame(ax, rec, k)
    save_figure(fig, _path(o, "ps5.10.png"))
    plt.close(fig)
    outcome = f"completed at {res.time:g} s" if res.time is not None else "not completed"
    return f"ps5.10: seed {seed}: {count} structures at once at t = {rec.times[k]:.0f} s (MSI 180); trial {outcome}"


def _hexapod(o: ExperimentOptions, name: str, n: int, default_trials: int) -> str:
    rs = _grammar("hexapod")
    spec = RunSpec(rs, "kinematic", n, SimParams(max_time=o.max_time or 7200.0, asa=ASAParams(msi=60.0)),
                   o.seed, o.trials or default_trials)
    res = run_trials(spec, o.jobs, ProgressBar(name, None if o.progress else False))
    write_output(_path(o, f"{name}.json"), sim_results.convert(spec, res, source="hexapod"))
    s = summarize(res)
    mean = "-" if s.mean is None else f"{s.mean:.0f}"
    fails = sum(getattr(r, "failed_dockings", 0) for r in res)
    return (f"{name}: {n} modules, ASA MSI 60 s: {s.completed}/{s.trials} completed a hexapod; "
            f"mean time {mean} s; failed docking attempts {fails}")


def hexapod23(_: RuleSet, o: ExperimentOptions) -> str:
    return _hexapod(o, "kin-hexapod23", 23, 4)


def hexapod115(_: RuleSet, o: ExperimentOptions) -> str:
    return _hexapod(o, "kin-hexapod115", 115, 2)
