"""The properties ``ggc verify`` decides on an explored state graph (SEMANTICS.md §1–3).

Each property gives a :class:`Finding`: a verdict (``pass``, ``fail``, ``unknown`` when the state
limit stopped exploration before a verdict, ``warn`` for lint findings), a one-line figure, and
for a failure the offending state with the shortest trace to it from the all-free state.

Type-level facts (safety, stability, the undoing of transitions) are decided on the cached
transitions of the component types met in reachable states: a transition is enabled in some
reachable state exactly when its consumed types occur together in one, and its undo, if any,
is enabled in the state it leads to. Only completion and reversibility need the state graph.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from ggc.model.explore import Exploration, Progress, State, explore
from ggc.model.graph import backward_reach, bottom_sccs, reverse_rows
from ggc.model.types import FREE, ComponentTypes, Transition
from ggc.rules.check import check
from ggc.rules.ir import RuleSet
from ggc.verify.trace import Trace, render_state, trace_to
from ggc.verify.undo import undo_failures, undo_sites

__all__ = ["PROPERTIES", "Finding", "RunResult", "verify_run", "label_collisions"]

#: The properties in report order.
PROPERTIES = ("safety", "completion", "stability", "single-irreversible", "reversibility", "lint")


@dataclass(slots=True)
class Finding:
    name: str
    verdict: str
    figure: str
    details: list[str] = field(default_factory=list)
    numbers: dict[str, Any] = field(default_factory=dict)
    state: int | None = None
    trace: Trace | None = None


@dataclass(slots=True)
class RunResult:
    """Every property for one number of modules."""

    modules: int
    states: int
    transitions: int
    types: int
    truncated: bool
    expanded: int
    frontier: int
    depth: int
    seconds: float
    findings: list[Finding]

    @property
    def failed(self) -> bool:
        return any(f.verdict == "fail" for f in self.findings)

    @property
    def undecided(self) -> bool:
        return any(f.verdict == "unknown" for f in self.findings)


def label_collisions(rs: RuleSet) -> list[str]:
    """Static label findings: a label produced by two forward rules, a forward rule that
    produces the free label, and two forward rules (or two reversals) with the same left-hand
    side, either way round."""
    out: list[str] = []
    produced: dict[str, int] = {}
    for r in rs.forward_rules:
        for lab in dict.fromkeys(r.rhs):
            if lab == rs.free_label:
                out.append(f"forward rule r{r.id} produces the free label {lab}")
            elif lab in produced:
                out.append(f"label {lab} is produced by forward rules r{produced[lab]} and r{r.id}")
            else:
                produced[lab] = r.id
    # A forward rule and a reversal may share a left-hand side (the growth point's next step and
    # the undoing of its last one); two forward rules or two reversals may not.
    lhs_of: dict[tuple[bool, bool, tuple[str, str]], int] = {}
    for r in rs.rules:
        key = (r.is_forward, r.lhs_connected, min(r.lhs, r.lhs[::-1]))
        if key in lhs_of:
            which = "forward rules" if r.is_forward else "reversals"
            out.append(f"{which} r{lhs_of[key]} and r{r.id} have the same left-hand side "
                       f"{r.lhs[0]} {'-' if r.lhs_connected else ' '} {r.lhs[1]}")
        else:
            lhs_of[key] = r.id
    return out


def _first_state(ex: Exploration, pred: Callable[[State], bool]) -> int | None:
    for i, s in enumerate(ex.states):
        if pred(s):
            return i
    return None


def _holds(types: Iterable[int]) -> Callable[[State], bool]:
    need: dict[int, int] = {}
    for t in types:
        need[t] = need.get(t, 0) + 1

    def pred(s: State) -> bool:
        for t, c in need.items():
            have = s[0] if t == FREE else s[1:].count(t)
            if have < c:
                return False
        return True

    return pred


def _produced(tr: Transition) -> list[int]:
    return sorted(list(tr[2]) + [FREE] * tr[1])


def _seen_transitions(ex: Exploration) -> list[tuple[tuple[int, ...], Transition]]:
    out: list[tuple[tuple[int, ...], Transition]] = []
    for t, trs in ex.unary_seen.items():
        out.extend(((t,), tr) for tr in trs)
    for (a, b), trs in ex.binary_seen.items():
        out.extend(((a, b), tr) for tr in trs)
    return out


def _is_self_loop(consumed: tuple[int, ...], tr: Transition) -> bool:
    return sorted(consumed) == _produced(tr)


def verify_run(types: ComponentTypes, modules: int, max_states: int | None = None, strict: bool = False,
               progress: Progress | None = None) -> RunResult:
    """Explore ``modules`` modules and decide every property."""
    rs = types.ruleset
    t0 = time.perf_counter()
    ex = explore(types, modules, max_states, progress)
    n = len(ex.states)
    trans = _seen_transitions(ex)
    reached = set(ex.unary_seen)
    for _c, tr in trans:
        reached.update(tr[2])
    reached.discard(FREE)
    findings: list[Finding] = []
    partial = " (within the explored states)" if ex.truncated else ""

    def attach(f: Finding, state: int | None) -> Finding:
        if state is not None:
            f.state = state
            f.trace = trace_to(types, ex, state)
        return f

    # -- safety --
    unsafe = sorted(t for t in reached if not types.safe[t])
    if unsafe:
        bad = set(unsafe)
        where = _first_state(ex, lambda s: any(t in bad for t in s[1:]))
        f = Finding("safety", "fail", f"{len(unsafe)} of {len(reached) + 1} reachable component types "
                    f"are not subtrees of the target", numbers={"types": len(reached) + 1,
                                                                "unsafe_types": len(unsafe)})
        f.details.append("malformed: " + render_state(types, (0, unsafe[0]))[0])
        findings.append(attach(f, where))
    else:
        findings.append(Finding("safety", "unknown" if ex.truncated else "pass",
                                f"all {len(reached) + 1} reachable component types are subtrees of the "
                                f"target{partial}", numbers={"types": len(reached) + 1, "unsafe_types": 0}))

    # -- completion and reversibility need the whole graph --
    rows = None
    goals = [i for i in range(n) if ex.goal[i]]
    if ex.truncated:
        findings.append(Finding("completion", "unknown", "not decided: the state limit stopped exploration"))
    else:
        rows = reverse_rows(ex.offsets, ex.succ)
        can = backward_reach(rows, goals, n)
        stuck = n - sum(can)
        if stuck == 0:
            findings.append(Finding("completion", "pass",
                                    f"a complete target is reachable from all {n:,} states",
                                    numbers={"states": n, "goal_states": len(goals), "stuck_states": 0}))
        else:
            within = bytearray(1 - c for c in can)
            bottoms = bottom_sccs(ex.offsets, ex.succ, within)
            nearest = min(bottoms, key=lambda m: m[0])
            where = nearest[0]
            dead = len(nearest) == 1 and ex.offsets[where] == ex.offsets[where + 1]
            what = "a deadlock" if dead else f"a trap of {len(nearest):,} states"
            f = Finding("completion", "fail",
                        f"{stuck:,} of {n:,} states cannot reach a complete target; "
                        f"{len(bottoms):,} trap(s) (bottom SCCs without a complete target), the nearest "
                        f"is {what} at depth {ex.depth(where)}",
                        numbers={"states": n, "goal_states": len(goals), "stuck_states": stuck,
                                 "traps": len(bottoms), "trap_states": len(nearest)})
            if modules < types.target_size:
                f.details.append(f"N = {modules} is less than the target's {types.target_size} modules: "
                                 f"no complete target can form")
            findings.append(attach(f, where))

    # -- stability --
    # Any application that changes a label or a connection counts, even when the result is
    # isomorphic to the complete target again.
    changes = [(c, tr) for c, tr in trans if any(types.complete[t] for t in c)
               and any(rid == tr[0] for rid, _undo in undo_sites(types, c))]
    ncomplete = sum(1 for t in reached if types.complete[t])
    if changes:
        c, tr = changes[0]
        f = Finding("stability", "fail", f"rule r{tr[0]} changes a complete target "
                    f"({len({tr[0] for _c, tr in changes})} rule(s) do)",
                    numbers={"complete_types": ncomplete, "changing_rules": sorted({tr[0] for _c, tr in changes})})
        findings.append(attach(f, _first_state(ex, _holds(c))))
    else:
        findings.append(Finding("stability", "unknown" if ex.truncated else "pass",
                                f"no rule changes a complete target ({ncomplete} complete type(s) reachable)"
                                f"{partial}", numbers={"complete_types": ncomplete, "changing_rules": []}))

    # -- single irreversible rule: declared and semantic --
    problems: list[str] = []
    for v in check(rs):
        if v.code in ("reverse-of", "inexact-reversal", "irreversible"):
            problems.append(str(v))
    reversed_ids = {r.reverse_of for r in rs.rules if r.reverse_of is not None}
    unreversed = [r.id for r in rs.forward_rules if r.id not in reversed_ids]
    if len(unreversed) != 1 or (types.final_rule is not None and unreversed != [types.final_rule]):
        shown = ", ".join("r" + str(x) for x in unreversed[:8]) or "none"
        if len(unreversed) > 8:
            shown += f" and {len(unreversed) - 8} more"
        problems.append(f"{len(unreversed)} forward rule(s) without a declared reversal: {shown} "
                        f"(exactly one, the irreversible rule, should have none)")
    consumed_sets = [(t,) for t in ex.unary_seen] + [k for k, trs in ex.binary_seen.items() if trs]
    checked = sum(1 for c, tr in trans if not _is_self_loop(c, tr))
    semantic_bad = undo_failures(types, consumed_sets)
    numbers = {"transitions_checked": checked, "declared_problems": len(problems),
               "not_undone": len(semantic_bad), "final_rule": types.final_rule}
    if problems or semantic_bad:
        parts = []
        if problems:
            parts.append(f"declared: {len(problems)} problem(s)")
        if semantic_bad:
            nrules = len({rid for _c, rid, _why in semantic_bad})
            parts.append(f"semantic: {nrules} rule(s) with a reachable application that breaks it")
        f = Finding("single-irreversible", "fail", "; ".join(parts), numbers=numbers)
        f.details.extend(problems)
        whys = sorted({(rid, why) for _c, rid, why in semantic_bad})
        f.details.extend(why for _r, why in whys[:5])
        if len(whys) > 5:
            f.details.append(f"… and {len(whys) - 5} more rule(s) like these")
        where = _first_state(ex, _holds(semantic_bad[0][0])) if semantic_bad else None
        findings.append(attach(f, where))
    else:
        findings.append(Finding("single-irreversible", "unknown" if ex.truncated else "pass",
                                f"only r{types.final_rule} has no reversal; all {checked} other reachable "
                                f"transitions are undone by one transition{partial}", numbers=numbers))

    # -- reversibility --
    if ex.truncated or rows is None:
        findings.append(Finding("reversibility", "unknown", "not decided: the state limit stopped exploration"))
    else:
        back = backward_reach(rows, [0], n)
        where = None
        count = 0
        for i in range(n):
            if not back[i] and not ex.goal[i]:
                count += 1
                if where is None:
                    where = i
        partials = n - len(goals)
        if where is None:
            findings.append(Finding("reversibility", "pass", f"all {partials:,} states without a complete "
                                    f"target can return to all-free", numbers={"states": partials, "stuck": 0}))
        else:
            f = Finding("reversibility", "fail", f"{count:,} of {partials:,} states without a complete target "
                        f"cannot return to all-free", numbers={"states": partials, "stuck": count})
            findings.append(attach(f, where))

    # -- lint --
    enabled = {tr[0] for _c, tr in trans}
    dead_rules = [r.id for r in rs.rules if r.id not in enabled]
    collisions = label_collisions(rs)
    growth = sorted(t for t in reached if not types.complete[t] and types.size[t] >= 2
                    and types.growth_sites(t) > 1)
    lint: list[str] = []
    if dead_rules and not ex.truncated:
        lint.append("dead rules (never enabled): " + ", ".join(f"r{x}" for x in dead_rules))
    lint.extend(collisions)
    if growth:
        lint.append(f"{len(growth)} reachable partial structure type(s) with more than one growth point, "
                    f"e.g. {render_state(types, (0, growth[0]))[0]}")
    lnum = {"dead_rules": dead_rules if not ex.truncated else None, "label_collisions": len(collisions), "multi_growth_types": len(growth)}
    if lint:
        f = Finding("lint", "fail" if strict else "warn", f"{len(lint)} finding(s){partial}", lint, lnum)
        if growth:
            attach(f, _first_state(ex, _holds((growth[0],))))
        findings.append(f)
    else:
        findings.append(Finding("lint", "pass", f"no dead rules, label collisions or extra growth points"
                                f"{partial}", numbers=lnum))

    depth = ex.depth(len(ex.states) - 1) if ex.states else 0
    return RunResult(modules, n, ex.transitions, len(reached) + 1, ex.truncated, ex.expanded,
                     n - ex.expanded, depth, time.perf_counter() - t0, findings)
