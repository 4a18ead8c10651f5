"""Simulation results as ``ggc-sim/1`` JSON (docs/simulate.md): the run's parameters, its summary
and one trial a line. The reader is :func:`ggc.sim.results.load_results`.

The document is built and written by :mod:`ggc.sim.results` (``results_document`` and
``dump_results``), which the thesis experiments of ``ggc.sim`` write with as well; this module is
the entry the command line calls, in the shape every writer of :mod:`ggc.emit` shares.
"""

from __future__ import annotations

from collections.abc import Sequence

from ggc.sim.metrics import TrialResult
from ggc.sim.results import RunSpec, dump_results, results_document

__all__ = ["convert"]


def convert(spec: RunSpec, results: Sequence[TrialResult], *, source: str | None = None,
            series: bool = True) -> str:
    """The ggc-sim/1 text of the ``results`` of ``spec`` (``source``: the input they were made
    from; without ``series`` the trials leave out their sampled progress)."""
    return dump_results(results_document(spec, results, source, with_series=series))
