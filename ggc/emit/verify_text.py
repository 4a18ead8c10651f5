"""A ``ggc verify`` report as text (docs/verify.md): whether ports and geometry were checked, a line per N and per property, each failing
property's shortest trace and offending state, and the result line. ``ggc verify`` and the
pre-commit hook (:mod:`ggc.commands.hook`) print it.
"""

from __future__ import annotations

from ggc.verify.report import Report
from ggc.verify.trace import render_state

__all__ = ["convert"]


def _header(rep: Report) -> str:
    rs = rep.ruleset
    nf = len(rs.forward_rules)
    return (f"ggc verify {rep.input}: target {rs.target.name} ({rs.target.size} modules), "
            f"{len(rs.rules)} rules ({nf} forward, {len(rs.rules) - nf} reversals), frr {rs.frr}")


def convert(rep: Report, *, timing: bool = False) -> str:
    """The text of ``rep``; with ``timing`` each N's line adds its seconds and states/s
    (the report is otherwise the same on every run)."""
    out = [_header(rep), rep.checks.text()]
    for r in rep.runs:
        head = (f"N = {r.modules}: {r.states:,} states, {r.transitions:,} transitions, "
                f"{r.types} component types")
        if r.truncated:
            head += f" (stopped by the state limit: {r.expanded:,} expanded, {r.frontier:,} in the frontier)"
        if timing:
            rate = r.states / r.seconds if r.seconds > 0 else 0.0
            head += f"; {r.seconds:.3f} s, {rate:,.0f} states/s"
        out.append(head)
        for f in r.findings:
            out.append(f"  {f.verdict.upper():<7} {f.name:<20} {f.figure}")
            for d in f.details:
                out.append(f"            {d}")
            if f.trace is not None and f.verdict in ("fail", "warn"):
                steps = f.trace.steps
                out.append(f"            shortest trace from all-free ({len(steps)} step{'s' * (len(steps) != 1)}):")
                for k, st in enumerate(steps, 1):
                    out.append(f"              {k:>3}. {st.text()}")
                out.append("            offending state:")
                for line in render_state(rep.types, f.trace.state):
                    out.append(f"              {line}")
        if r.truncated:
            undecided = [f.name for f in r.findings if f.verdict == "unknown"]
            out.append(f"  state limit {rep.max_states:,} reached at depth {r.depth}: not decided: "
                       f"{', '.join(undecided)}. Rerun with a larger --max-states (or fewer --modules) "
                       f"to decide them.")
    if rep.all_n is not None:
        out.extend(rep.all_n.text_lines())
    verdict = rep.verdict
    ns = ", ".join(str(r.modules) for r in rep.runs)
    if verdict == "pass" and rep.every_n and rep.all_n is not None:
        out.append(f"result: PASS (for every N ≥ {rep.all_n.bound})")
    elif verdict == "pass":
        out.append(f"result: PASS (every property holds for N = {ns})")
    elif verdict == "fail":
        out.append("result: FAIL")
    elif rep.every_n and rep.all_n is not None:
        covered = [f"not proved for every N: {', '.join(rep.all_n.unproved())}"]
        if rep.runs and not any(r.undecided for r in rep.runs):
            covered.append(f"every property holds for N = {ns}")
        elif rep.runs:
            covered.append(f"the state limit stopped N = {ns}")
        out.append(f"result: UNDECIDED ({'; '.join(covered)})")
    else:
        out.append("result: UNDECIDED (state limit)")
    return "\n".join(out) + "\n"
