"""Plots of simulation results (matplotlib, drawn off screen), as PNG, PDF or SVG.

One function per kind of figure in the thesis's Chapter 5: progress of the largest structure
over time (Fig. 5.2), live seeds over time (5.4), completion-time histograms (5.6, 5.7), a
sweep's completion time against a parameter (5.3, 5.5), and ``ggc simulate --plot``'s summary
of a run. Completion times are estimated with censoring taken into account
(:mod:`ggc.sim.estimates`): a trial that hit the time limit counts as "not completed by then",
never as missing, and every figure says how many did. Files carry no timestamp or version, so
the same data gives the same file with the same matplotlib.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ggc.plotting import DEFAULT_DPI, pyplot, save_figure
from ggc.sim.estimates import Observation, estimate, kaplan_meier
from ggc.sim.metrics import TrialResult

__all__ = ["plot_progress", "plot_seeds", "plot_histogram", "plot_sweep", "plot_run", "observations",
           "ExactCurve", "PARAMETER_LABELS"]

#: An exact completion curve (``ggc analyze``): times and P(complete within t).
ExactCurve = tuple[Sequence[float], Sequence[float]]

#: How the figures name the sweepable parameters.
PARAMETER_LABELS = {"frr": "FRR", "modules": "modules N", "msi": "MSI", "mpp": "MPP", "psplit": "Psplit"}

_HIGHLIGHT = {"lw": 1.3, "alpha": 1.0}
_OTHERS = {"lw": 0.6, "alpha": 0.35, "color": "0.5"}


def observations(trials: Sequence[TrialResult]) -> list[Observation]:
    """Each trial's completion time, or for one that did not complete the time it stopped at."""
    return [(r.time if r.completed and r.time is not None else r.end_time, r.completed) for r in trials]


def _traces(ax: Any, trials: Sequence[TrialResult], values: Any, colour: str) -> None:
    """One step line per trial, the first highlighted, with a legend naming both kinds."""
    for i, r in enumerate(trials):
        style: dict[str, Any] = ({**_HIGHLIGHT, "color": colour, "label": f"trial with seed {r.seed}"}
                                 if i == 0 else dict(_OTHERS))
        if i == 1:
            style["label"] = f"the other {len(trials) - 1} trial{'s' if len(trials) > 2 else ''}"
        ax.plot(r.series.time, values(r), drawstyle="steps-post", **style)
    if not any(r.series.time for r in trials):
        ax.text(0.5, 0.5, "the results hold no time series", transform=ax.transAxes, ha="center",
                color="0.4")
    elif trials:
        ax.legend(loc="best", fontsize=7)


def _progress_axes(ax: Any, trials: Sequence[TrialResult], target_size: int, unit: str) -> None:
    _traces(ax, trials, lambda r: [100.0 * x / target_size for x in r.series.largest], "C0")
    ax.set_ylim(0, 105)
    ax.set_xlabel(f"time ({unit})")
    ax.set_ylabel("largest structure (% of target)")


def _seeds_axes(ax: Any, trials: Sequence[TrialResult], unit: str) -> None:
    _traces(ax, trials, lambda r: r.series.seeds, "C1")
    ax.set_xlabel(f"time ({unit})")
    ax.set_ylabel("number of seeds")
    ax.yaxis.get_major_locator().set_params(integer=True)


def _censoring_note(trials: Sequence[TrialResult]) -> str:
    censored = [r.end_time for r in trials if not r.completed]
    if not censored:
        return f"all {len(trials)} trials completed"
    return (f"{len(trials) - len(censored)}/{len(trials)} completed; {len(censored)} stopped at "
            f"the limit ({max(censored):,.0f}) without completing")


def _histogram_axes(ax: Any, trials: Sequence[TrialResult], unit: str, bins: int) -> None:
    times = [r.time for r in trials if r.completed and r.time is not None]
    if times:
        ax.hist(times, bins=bins, color="C2", edgecolor="white", label="completed trials")
        est = estimate(observations(trials))
        if est.value is not None:
            what = "mean" if not est.censored else "restricted mean (a lower bound)"
            ax.axvline(est.value, color="k", lw=1.0, ls="--", label=f"{what} {est.value:,.0f}")
        ax.legend(loc="upper right", fontsize=7)
    ax.set_xlabel(f"completion time ({unit})")
    ax.set_ylabel("trials")
    ax.yaxis.get_major_locator().set_params(integer=True)


def _completion_axes(ax: Any, trials: Sequence[TrialResult], unit: str, exact: ExactCurve | None) -> None:
    ts, fs = kaplan_meier(observations(trials))
    end = max((r.end_time for r in trials), default=0.0)
    if exact is not None:
        ax.plot(exact[0], exact[1], color="k", lw=1.2, ls="--", label="exact (ggc analyze)")
        end = max(end, max(exact[0], default=0.0))
    ax.step([0.0, *ts, end], [0.0, *fs, fs[-1] if fs else 0.0], where="post", color="C2", lw=1.4,
            label=f"simulated, Kaplan-Meier ({len(trials)} trials)")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(f"t ({unit})")
    ax.set_ylabel("P(complete within t)")
    ax.legend(loc="lower right", fontsize=7)


def plot_progress(path: str, trials: Sequence[TrialResult], target_size: int, unit: str,
                  title: str = "Assembly progress", dpi: float = DEFAULT_DPI) -> None:
    """Fig. 5.2: the largest structure, in % of the target, over time (the first trial
    highlighted)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    _progress_axes(ax, trials, target_size, unit)
    ax.set_title(title)
    save_figure(fig, path, dpi)
    plt.close(fig)


def plot_seeds(path: str, trials: Sequence[TrialResult], unit: str, title: str = "Seeds",
               dpi: float = DEFAULT_DPI) -> None:
    """Fig. 5.4: the number of live seeds (growing structures) over time."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    _seeds_axes(ax, trials, unit)
    ax.set_title(title)
    save_figure(fig, path, dpi)
    plt.close(fig)


def plot_histogram(path: str, trials: Sequence[TrialResult], unit: str, title: str = "Completion times",
                   bins: int = 20, dpi: float = DEFAULT_DPI) -> None:
    """Figs. 5.6/5.7: histogram of the completed trials' times, with the (restricted) mean; the
    caption counts the trials that did not complete."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    _histogram_axes(ax, trials, unit, bins)
    ax.set_title(f"{title}\n{_censoring_note(trials)}", fontsize=10)
    save_figure(fig, path, dpi)
    plt.close(fig)


def _number(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def plot_sweep(path: str, points: Sequence[tuple[Mapping[str, Any], Sequence[Observation]]], x: str,
               group: str | None, unit: str, title: str = "Sweep", logy: bool = False,
               dpi: float = DEFAULT_DPI) -> None:
    """Figs. 5.3/5.5: completion time against parameter ``x``, one line per value of ``group``,
    with the yield below (lines of several groups shifted a little apart along ``x``, so that
    their bars do not overlap). ``points`` are (grid point, observations) pairs.

    The value is the Kaplan-Meier restricted mean with its 95% bootstrap interval: the mean
    where every trial completed (filled marker), a lower bound of it where some did not (open
    marker); a point where none completed has no value, and shows in the yield panel only."""
    from matplotlib.lines import Line2D

    plt = pyplot()
    fig, (ax, ay) = plt.subplots(2, 1, figsize=(9, 5.4), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    groups: dict[Any, list[tuple[Mapping[str, Any], Sequence[Observation]]]] = {}
    for p, obs in points:
        groups.setdefault(p[group] if group else None, []).append((p, obs))
    xs_all = [float(p[x]) for p, _ in points]
    # Lines of several groups share their x values: each is shifted by a little of the span, so
    # that their error bars stand side by side instead of on top of each other.
    dodge = 0.012 * (max(xs_all) - min(xs_all)) if len(groups) > 1 and xs_all else 0.0
    for i, (g, members) in enumerate(sorted(groups.items(), key=lambda kv: (kv[0] is None, kv[0]))):
        colour = f"C{i}"
        shift = dodge * (i - (len(groups) - 1) / 2)
        members = sorted(members, key=lambda m: m[0][x])
        ests = [(float(m[0][x]) + shift, estimate(m[1])) for m in members]
        shown = [(xv, e) for xv, e in ests if e.value is not None]
        label = f"{PARAMETER_LABELS.get(group, group)} = {_number(g)}" if group else "simulated"
        if shown:
            ys = [e.value for _, e in shown]
            err = [[(e.value - e.low) if e.low is not None and e.value is not None else 0.0 for _, e in shown],
                   [(e.high - e.value) if e.high is not None and e.value is not None else 0.0 for _, e in shown]]
            ax.errorbar([xv for xv, _ in shown], ys, yerr=err, color=colour, capsize=3, lw=1.2,
                        fmt="-", label=label)
            for xv, e in shown:
                ax.plot([xv], [e.value], marker="o", ms=5, color=colour,
                        mfc="white" if e.censored else colour, mec=colour)
        ay.plot([xv for xv, _ in ests], [100 * e.yield_ for _, e in ests], marker="o", ms=4, lw=1.0,
                color=colour, mfc=colour)
    if logy:
        ax.set_yscale("log")
    ax.set_ylabel(f"completion time ({unit})")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], ls="", marker="o", color="k", label="mean, every trial completed"),
                Line2D([], [], ls="", marker="o", color="k", mfc="white",
                       label="restricted mean, some censored (a lower bound)"),
                Line2D([], [], ls="-", marker="|", ms=8, color="k", label="95% bootstrap interval")]
    # Beside the axes, where it covers no point.
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ay.set_ylim(-5, 105)
    ay.axhline(100, color="0.7", lw=0.8, ls=":")
    ay.set_ylabel("yield (%)")
    ay.set_xlabel(PARAMETER_LABELS.get(x, x))
    ay.grid(alpha=0.3)
    save_figure(fig, path, dpi)
    plt.close(fig)


def plot_run(path: str, trials: Sequence[TrialResult], target_size: int, unit: str, title: str,
             exact: ExactCurve | None = None, dpi: float = DEFAULT_DPI) -> None:
    """The ``ggc simulate --plot`` figure: progress, seeds, the completion curve (Kaplan-Meier,
    with ``exact``, the exact curve of ``ggc analyze``, overlaid when given) and the
    completion-time histogram."""
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(7, 11))
    _progress_axes(axes[0], trials, target_size, unit)
    axes[0].set_title(title, fontsize=10)
    _seeds_axes(axes[1], trials, unit)
    _completion_axes(axes[2], trials, unit, exact)
    times = [r.time for r in trials if r.time is not None]
    _histogram_axes(axes[3], trials, unit, min(20, max(5, len(times) // 2)))
    axes[3].set_title(_censoring_note(trials), fontsize=9)
    save_figure(fig, path, dpi)
    plt.close(fig)
