"""Plots of simulation results (matplotlib, drawn off screen).

One function per kind of figure in the thesis's Chapter 5: progress of the largest structure
over time (Fig. 5.2), live seeds over time (5.4), completion-time histograms (5.6, 5.7), and a
sweep's mean time against a parameter (5.3, 5.5). PNGs carry no timestamp or version, so the
same data gives the same file with the same matplotlib.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ggc.plotting import pyplot, save_figure
from ggc.sim.metrics import TrialResult

__all__ = ["plot_progress", "plot_seeds", "plot_histogram", "plot_sweep", "plot_run"]


def _progress_axes(ax: Any, trials: Sequence[TrialResult], target_size: int, unit: str) -> None:
    for i, r in enumerate(trials):
        pct = [100.0 * x / target_size for x in r.series.largest]
        ax.plot(r.series.time, pct, lw=1.0 if i == 0 else 0.6, alpha=1.0 if i == 0 else 0.35,
                color="C0" if i == 0 else "0.5", drawstyle="steps-post")
    ax.set_ylim(0, 105)
    ax.set_xlabel(f"time ({unit})")
    ax.set_ylabel("largest structure (% of target)")


def plot_progress(path: str, trials: Sequence[TrialResult], target_size: int, unit: str,
                  title: str = "Assembly progress") -> None:
    """Fig. 5.2: the largest structure, in % of the target, over time (first trial in colour)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    _progress_axes(ax, trials, target_size, unit)
    ax.set_title(title)
    save_figure(fig, path)
    plt.close(fig)


def plot_seeds(path: str, trials: Sequence[TrialResult], unit: str, title: str = "Seeds") -> None:
    """Fig. 5.4: the number of live seeds (growing structures) over time."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for i, r in enumerate(trials):
        ax.plot(r.series.time, r.series.seeds, drawstyle="steps-post",
                lw=1.0 if i == 0 else 0.6, color="C1" if i == 0 else "0.5", alpha=1.0 if i == 0 else 0.35)
    ax.set_xlabel(f"time ({unit})")
    ax.set_ylabel("number of seeds")
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_title(title)
    save_figure(fig, path)
    plt.close(fig)


def plot_histogram(path: str, trials: Sequence[TrialResult], unit: str, title: str = "Completion times",
                   bins: int = 20) -> None:
    """Figs. 5.6/5.7: histogram of completion times of the completed trials."""
    plt = pyplot()
    times = [r.time for r in trials if r.time is not None]
    fig, ax = plt.subplots(figsize=(7, 3.6))
    if times:
        ax.hist(times, bins=bins, color="C2", edgecolor="white")
    ax.set_xlabel(f"completion time ({unit})")
    ax.set_ylabel("trials")
    ax.yaxis.get_major_locator().set_params(integer=True)
    done = len(times)
    ax.set_title(f"{title} ({done}/{len(trials)} completed)")
    save_figure(fig, path)
    plt.close(fig)


def plot_sweep(path: str, rows: Sequence[dict[str, Any]], x: str, group: str | None, unit: str,
               title: str = "Sweep", logy: bool = False) -> None:
    """Figs. 5.3/5.5: mean completion time ± standard deviation against ``x``, one line per
    value of ``group``. ``rows`` are summary rows (``x``, ``group``, mean, std, yield)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    groups: dict[Any, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r[group] if group else None, []).append(r)
    for i, (g, rs) in enumerate(sorted(groups.items(), key=lambda kv: (kv[0] is None, kv[0]))):
        rs = sorted(rs, key=lambda r: r[x])
        xs = [r[x] for r in rs if r["mean"] is not None]
        ys = [r["mean"] for r in rs if r["mean"] is not None]
        es = [r["std"] or 0.0 for r in rs if r["mean"] is not None]
        label = f"{group} = {g}" if group else None
        ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, color=f"C{i}", label=label)
        for r in rs:
            if r["mean"] is None:  # nothing completed: mark the point at the bottom of the axes
                ax.plot([r[x]], [0.03], marker="x", color=f"C{i}", transform=ax.get_xaxis_transform())
                ax.annotate("0%", (r[x], 0.06), xycoords=ax.get_xaxis_transform(),
                            fontsize=6, color=f"C{i}", ha="center")
            elif r["yield"] < 1.0:
                ax.annotate(f"{100 * r['yield']:.0f}%", (r[x], r["mean"]),
                            textcoords="offset points", xytext=(4, 4), fontsize=7, color=f"C{i}")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(x.upper() if x in ("frr", "msi", "mpp") else x)
    ax.set_ylabel(f"mean completion time ({unit})")
    ax.set_title(title)
    if group:
        ax.legend(fontsize=8)
    save_figure(fig, path)
    plt.close(fig)


def plot_run(path: str, trials: Sequence[TrialResult], target_size: int, unit: str, title: str) -> None:
    """The ``ggc simulate --plot`` figure: progress, seeds and the completion-time histogram."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7, 8.5))
    _progress_axes(axes[0], trials, target_size, unit)
    axes[0].set_title(title)
    for i, r in enumerate(trials):
        axes[1].plot(r.series.time, r.series.seeds, drawstyle="steps-post", lw=1.0 if i == 0 else 0.6,
                     color="C1" if i == 0 else "0.5", alpha=1.0 if i == 0 else 0.35)
    axes[1].set_xlabel(f"time ({unit})")
    axes[1].set_ylabel("number of seeds")
    axes[1].yaxis.get_major_locator().set_params(integer=True)
    times = [r.time for r in trials if r.time is not None]
    if times:
        axes[2].hist(times, bins=min(20, max(5, len(times) // 2)), color="C2", edgecolor="white")
    axes[2].set_xlabel(f"completion time ({unit})")
    axes[2].set_ylabel("trials")
    axes[2].set_title(f"{len(times)}/{len(trials)} completed")
    save_figure(fig, path)
    plt.close(fig)
