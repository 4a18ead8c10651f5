"""A ``ggc analyze`` report as text (docs/analyze.md): the chain, the expected time and its
spread, the completion quantiles, the expected rule applications, and the FRR search or table.
"""

from __future__ import annotations

import math

from ggc.analyze.report import AnalysisReport

__all__ = ["convert"]


def _fmt(x: float, unit: str = "") -> str:
    if not math.isfinite(x):
        return "inf"
    return f"{x:,.6g}" + (f" {unit}" if unit else "")


def _quantile(times: tuple[float, ...], probs: tuple[float, ...], p: float) -> float | None:
    for i in range(1, len(times)):
        if probs[i] >= p:
            t0, t1, p0, p1 = times[i - 1], times[i], probs[i - 1], probs[i]
            return t1 if p1 == p0 else t0 + (p - p0) * (t1 - t0) / (p1 - p0)
    return None


def _search(report: AnalysisReport) -> list[str]:
    """The lines of ``--optimise frr`` or of an ``--frr A..B`` table (none without either)."""
    unit, optimum = report.time_unit, report.optimum
    if optimum is not None and report.optimise_range is not None:
        lo, hi = report.optimise_range
        if optimum.real is None:
            return [f"optimal FRR: none in {lo}..{hi}: completion is not certain at any"]
        return [f"optimal FRR (integer, {lo}..{hi}): {optimum.integer}  "
                f"expected time {_fmt(optimum.integer_time, unit)}",
                f"optimal FRR (real):    {optimum.real:.4f}  expected time {_fmt(optimum.real_time, unit)}"]
    if report.scan is not None:
        return ["FRR   expected time (" + unit + ")"] + [f"{f:>3g}   {_fmt(t)}" for f, t in report.scan]
    return []


def convert(report: AnalysisReport) -> str:
    """The text of ``report``, one finding a line."""
    rs, res, unit = report.ruleset, report.analysis, report.time_unit
    lines = [f"ggc analyze {report.input}: target {rs.target.name} ({rs.target.size} modules), "
             f"{len(rs.rules)} rules, semantics {report.semantics}, N = {report.modules}"]
    lines += _search(report)
    lines.append(f"chain: {report.states:,} states, {res.transitions:,} transitions (solver: {res.solver})")
    lines.append(f"FRR {report.frr:.6g}: expected time {_fmt(res.expected, unit)}, std {_fmt(res.std)}"
                 + ("" if res.completion_probability == 1.0
                    else f"; completes with probability {res.completion_probability:.6g}"))
    if res.curve_times:
        qs = []
        for p in (0.5, 0.9, 0.99):
            q = _quantile(res.curve_times, res.curve_probability, p)
            qs.append(f"{int(p * 100)}% by {_fmt(q) if q is not None else '> ' + _fmt(res.curve_times[-1])}")
        lines.append("P(complete within t): " + ", ".join(qs))
    ap = res.applications
    lines.append("expected applications: " + ", ".join(f"{k} {_fmt(ap[k])}" for k in ap))
    if report.timing:
        lines.append("seconds: " + ", ".join(f"{k} {v:.3f}" for k, v in res.seconds.items()))
    return "\n".join(lines) + "\n"
