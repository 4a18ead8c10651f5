"""What one ``ggc analyze`` invocation found (:class:`AnalysisReport`) and the format name of its
JSON. The writers are :mod:`ggc.emit.analyze_text` and :mod:`ggc.emit.analyze_json`."""

from __future__ import annotations

from dataclasses import dataclass

from ggc.analyze.optimise import FrrOptimum
from ggc.analyze.solve import Analysis
from ggc.rules.ir import RuleSet

__all__ = ["FORMAT", "AnalysisReport"]

FORMAT = "ggc-analyze/1"


@dataclass(frozen=True, slots=True)
class AnalysisReport:
    """The analysis of ``ruleset`` (read from ``input``) at FRR ``frr``, and the FRR search or
    table that came before it: ``optimum`` over ``optimise_range`` (``--optimise frr``) or
    ``scan``, the expected time at each FRR of a range. ``timing`` asks the writers for seconds
    (reports are otherwise the same on every run)."""

    input: str
    ruleset: RuleSet
    semantics: str
    modules: int
    states: int
    time_unit: str
    frr: float
    analysis: Analysis
    optimum: FrrOptimum | None = None
    optimise_range: tuple[int, int] | None = None
    scan: tuple[tuple[float, float], ...] | None = None
    timing: bool = False
