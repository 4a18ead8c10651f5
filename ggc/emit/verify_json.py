"""A ``ggc verify`` report as ``ggc-verify/1`` JSON (docs/verify.md; its schema is
:data:`ggc.verify.report.JSON_SCHEMA`): every run, every property with its numbers and trace, whether ports and geometry were
checked, the claims for every N, whether the verdict is the one for every N, the verdict and the exit code. No timings: the same run gives the same bytes.
"""

from __future__ import annotations

import json
from typing import Any

from ggc.emit._header import header
from ggc.verify.properties import RunResult
from ggc.verify.report import FORMAT, Report
from ggc.verify.trace import state_json

__all__ = ["convert"]


def _status(r: RunResult) -> str:
    return "fail" if r.failed else "limit" if r.undecided else "pass"


def _run(report: Report, r: RunResult) -> dict[str, Any]:
    props = []
    for f in r.findings:
        d: dict[str, Any] = {"name": f.name, "verdict": f.verdict, "figure": f.figure,
                             "details": list(f.details), "numbers": f.numbers, "trace": None}
        if f.trace is not None:
            d["trace"] = {"steps": [s.to_json() for s in f.trace.steps],
                          "state": state_json(report.types, f.trace.state)}
        props.append(d)
    return {"modules": r.modules, "status": _status(r), "states": r.states, "transitions": r.transitions,
            "component_types": r.types, "truncated": r.truncated, "expanded": r.expanded,
            "frontier": r.frontier, "properties": props}


def convert(report: Report) -> str:
    """The ggc-verify/1 text of ``report`` (indented by two spaces, keys in the schema's order)."""
    rs = report.ruleset
    doc = {
        # The report names its input under "input" and records no generator (docs/verify.md).
        **header(FORMAT, with_generator=False),
        "input": report.input,
        "target": {"name": rs.target.name, "modules": rs.target.size},
        "rules": len(rs.rules),
        "frr": rs.frr,
        "strict": report.strict,
        "max_states": report.max_states,
        "checks": report.checks.to_json(),
        "runs": [_run(report, r) for r in report.runs],
        "all_n": report.all_n.to_json() if report.all_n is not None else None,
        "every_n": report.every_n,
        "verdict": report.verdict,
        "exit_code": report.exit_code,
    }
    return json.dumps(doc, indent=2, sort_keys=False) + "\n"
