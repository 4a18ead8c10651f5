"""A ``ggc analyze`` report as ``ggc-analyze/1`` JSON (docs/analyze.md): the chain, the exact
quantities, the completion curve, and the FRR search or table. Infinite times are null.
"""

from __future__ import annotations

import json
import math
from typing import Any

from ggc.analyze.report import FORMAT, AnalysisReport
from ggc.emit._header import header

__all__ = ["convert"]


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def convert(report: AnalysisReport) -> str:
    """The ggc-analyze/1 text of ``report`` (indented by one space, keys in a fixed order)."""
    rs, res, optimum = report.ruleset, report.analysis, report.optimum
    doc: dict[str, Any] = {
        # The report names its input under "input" and records no generator (docs/analyze.md).
        **header(FORMAT, with_generator=False), "input": report.input,
        "target": {"name": rs.target.name, "size": rs.target.size},
        "rules": len(rs.rules), "modules": report.modules, "semantics": report.semantics,
        "time_unit": report.time_unit, "states": report.states,
    }
    if optimum is not None and report.optimise_range is not None:
        doc["optimise"] = {
            "range": list(report.optimise_range), "integer_frr": optimum.integer,
            "integer_time": _num(optimum.integer_time), "real_frr": optimum.real,
            "real_time": _num(optimum.real_time), "scan": [[f, _num(t)] for f, t in optimum.scan]}
    elif report.scan is not None:
        doc["scan"] = [[f, _num(t)] for f, t in report.scan]
    doc.update({
        "frr": report.frr, "transitions": res.transitions,
        "expected_time": _num(res.expected), "std": _num(res.std),
        "completion_probability": res.completion_probability,
        "applications": {k: _num(v) for k, v in res.applications.items()},
        "curve": {"time": list(res.curve_times), "probability": list(res.curve_probability)},
        "solver": res.solver,
    })
    if report.timing:
        doc["seconds"] = res.seconds
    return json.dumps(doc, indent=1, sort_keys=False) + "\n"
