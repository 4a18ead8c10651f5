"""Matplotlib set up the one way every ggc figure is drawn: off screen, and byte-stable.

The simulator's and the analyser's plots all draw through :func:`pyplot` and write through
:func:`save_figure`, so that the same data gives the same file with the same matplotlib, as
PNG, PDF or SVG (:data:`FORMATS`).
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["FORMATS", "DEFAULT_DPI", "MAX_DPI", "plot_format", "pyplot", "save_figure"]

#: The file types a figure can be written as, by extension.
FORMATS = (".png", ".pdf", ".svg")
#: Dots per inch of a raster figure unless asked otherwise (PDF and SVG are vector graphics;
#: the dpi only sizes what they embed as images).
DEFAULT_DPI = 90
#: The finest raster a figure is drawn at (a 6-inch figure at 1200 dpi is 7,200 pixels wide).
MAX_DPI = 1200

# No entry that names the matplotlib version or the date, which would make files differ between
# machines or runs for the same data.
_METADATA: dict[str, dict[str, Any]] = {
    ".png": {"Software": None},
    ".pdf": {"Creator": None, "Producer": None, "CreationDate": None},
    ".svg": {"Creator": None, "Date": None},
}


def plot_format(path: str) -> str | None:
    """The extension of ``path`` if a figure can be written as it (``.png``, ``.pdf``,
    ``.svg``, any case), else None."""
    ext = os.path.splitext(path)[1].lower()
    return ext if ext in FORMATS else None


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed), with SVG ids salted
    so that they do not change from run to run."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "ggc"
    return plt


def save_figure(fig: Any, path: str, dpi: float = DEFAULT_DPI) -> None:
    """Lay ``fig`` out tightly and write it to ``path`` (format from the extension, one of
    :data:`FORMATS`; ``dpi`` for raster output; no metadata that varies between machines)."""
    ext = plot_format(path)
    if ext is None:
        raise ValueError(f"{path}: a figure is written as {', '.join(FORMATS)}")
    fig.tight_layout()
    # "tight" also takes in what stands outside the axes (a legend beside them).
    fig.savefig(path, dpi=dpi, metadata=_METADATA[ext], format=ext[1:], bbox_inches="tight", pad_inches=0.08)
