"""Plots of exact analyses (matplotlib, drawn off screen, as PNG, PDF or SVG; no timestamps, so
byte-stable)."""

from __future__ import annotations

from collections.abc import Sequence

from ggc.plotting import DEFAULT_DPI
from ggc.plotting import pyplot as _pyplot
from ggc.plotting import save_figure as _save

__all__ = ["plot_curve", "plot_frr"]


def plot_curve(path: str, times: Sequence[float], probs: Sequence[float], unit: str, title: str,
               mean: float | None = None, dpi: float = DEFAULT_DPI) -> None:
    """P(complete within t) against t."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    ax.plot(times, probs, color="C0", lw=1.5)
    if mean is not None:
        ax.axvline(mean, color="0.5", lw=0.8, ls="--", label=f"mean {mean:,.0f}")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel(f"t ({unit})")
    ax.set_ylabel("P(complete within t)")
    ax.set_ylim(0, 1.02)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    _save(fig, path, dpi)
    plt.close(fig)


def plot_frr(path: str, scan: Sequence[tuple[float, float]], unit: str, title: str,
             best: tuple[float, float] | None = None, dpi: float = DEFAULT_DPI) -> None:
    """Exact expected time against FRR (the exact counterpart of the thesis's Fig. 5.3)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    xs = [f for f, t in scan if t != float("inf")]
    ys = [t for f, t in scan if t != float("inf")]
    ax.plot(xs, ys, marker="o", ms=3, lw=1.2, color="C0")
    if best is not None:
        ax.plot([best[0]], [best[1]], marker="*", ms=11, color="C3",
                label=f"optimum FRR {best[0]:.3g}: {best[1]:,.4g}")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_yscale("log")
    ax.set_xlabel("FRR")
    ax.set_ylabel(f"expected time ({unit})")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3, which="both")
    _save(fig, path, dpi)
    plt.close(fig)
