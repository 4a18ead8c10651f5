"""Matplotlib set up the one way every ggc figure is drawn: off screen, and byte-stable.

The simulator's and the analyser's plots both draw through :func:`pyplot` and write through
:func:`save_figure`, so that the same data gives the same file with the same matplotlib.
"""

from __future__ import annotations

from typing import Any

__all__ = ["pyplot", "save_figure"]

# No "Software" entry: it names the matplotlib version, which would make PNGs differ between
# machines for the same data.
_METADATA = {"Software": None}


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed), with SVG ids salted
    so that they do not change from run to run."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "ggc"
    return plt


def save_figure(fig: Any, path: str) -> None:
    """Lay ``fig`` out tightly and write it to ``path`` (format from the extension, 90 dpi,
    no metadata that varies between machines)."""
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata=_METADATA)
