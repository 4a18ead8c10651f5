"""The properties ``ggc verify`` decides on an explored state graph (docs/semantics.md §1–3).

Each property is one function from the :class:`Evidence` of one run to a :class:`Finding`: a
verdict (``pass``, ``fail``, ``unknown`` when the state limit stopped exploration before a
verdict, ``warn`` for lint findings), a one-line figure, and for a failure the offending state
with the shortest trace to it from the all-free state. :data:`CHECKS` names them in report
order; :func:`verify_run` explores once and decides each.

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

from ggc.errorcodes import INEXACT_REVERSAL, IRREVERSIBLE, REVERSE_OF
from ggc.model.explore import Exploration, Progress, State, explore
from ggc.model.graph import bottom_sccs, can_reach, state_graph
from ggc.model.types import FREE, ComponentTypes, Transition
from ggc.rules.check import check, unproduced_labels
from ggc.rules.ir import RuleSet
from ggc.verify.geometry import component_fault
from ggc.verify.trace import Trace, render_state, trace_to
from ggc.verify.undo import undo_failures, undo_sites

__all__ = ["CHECKS", "PROPERTIES", "Evidence", "Finding", "RunResult", "verify_run", "label_collisions"]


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


@dataclass(slots=True)
class Evidence:
    """What the properties of one run read: the component types, the explored graph, every
    type transition met in reachable states with what it consumed, and the types reached."""

    types: ComponentTypes
    modules: int
    ex: Exploration
    strict: bool
    transitions: list[tuple[tuple[int, ...], Transition]]
    reached: set[int]
    #: The state graph as a scipy matrix, built on first use (``graph()``).
    _graph: Any = None

    @property
    def partial(self) -> str:
        """The qualifier of a figure that holds only within the explored states."""
        return " (within the explored states)" if self.ex.truncated else ""

    def graph(self) -> Any:
        if self._graph is None:
            self._graph = state_graph(self.ex.offsets, self.ex.succ)
        return self._graph

    def goals(self) -> list[int]:
        return [i for i in range(len(self.ex.states)) if self.ex.goal[i]]

    def first_state(self, pred: Callable[[State], bool]) -> int | None:
        """The first explored state (the nearest, in breadth-first order) satisfying ``pred``."""
        for i, s in enumerate(self.ex.states):
            if pred(s):
                return i
        return None

    def attach(self, f: Finding, state: int | None) -> Finding:
        """``f`` with ``state`` and the shortest trace to it (if there is such a state)."""
        if state is not None:
            f.state = state
            f.trace = trace_to(self.types, self.ex, state)
        return f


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


def _is_self_loop(consumed: tuple[int, ...], tr: Transition) -> bool:
    return sorted(consumed) == _produced(tr)


def safety(ev: Evidence) -> Finding:
    """Every reachable component type may form (:func:`ggc.verify.geometry.component_fault`): a
    subtree of the target, and for a ported rule set a port-respecting one that uses no port
    twice and does not overlap itself on the lattice."""
    types, reached = ev.types, ev.reached
    faults = {t: why for t in reached if (why := component_fault(types, t)) is not None}
    unsafe = sorted(faults)
    total = len(reached) + 1
    numbers = {"types": total, "unsafe_types": len(unsafe)}
    if unsafe:
        where = ev.first_state(lambda s: any(t in faults for t in s[1:]))
        if types.ported:
            f = Finding("safety", "fail", f"{len(unsafe)} of {total} reachable component types cannot "
                        f"form physically or are not port-respecting subtrees of the target", numbers=numbers)
        else:
            f = Finding("safety", "fail", f"{len(unsafe)} of {total} reachable component types "
                        f"are not subtrees of the target", numbers=numbers)
        ev.attach(f, where)
        if not types.ported:
            f.details.append("malformed: " + render_state(types, (0, unsafe[0]))[0])
            return f
        # The nearest offending state's parent has no unsafe component (it was found earlier)
        # and one step makes one component: its last step's rule made the one shown.
        shown, rule = unsafe[0], ""
        if where is not None and f.trace is not None and f.trace.steps:
            shown = next(t for t in ev.ex.states[where][1:] if t in faults)
            rule = f" (made by rule r{f.trace.steps[-1].rule})"
        f.details.append("malformed: " + render_state(types, (0, shown))[0])
        f.details.append(f"the component{rule} {faults[shown]}")
        return f
    if types.ported:
        figure = (f"all {total} reachable component types are port-respecting subtrees of the target, "
                  f"use no port twice and do not overlap on the lattice{ev.partial}")
    else:
        figure = f"all {total} reachable component types are subtrees of the target{ev.partial}"
    return Finding("safety", "unknown" if ev.ex.truncated else "pass", figure, numbers=numbers)


def completion(ev: Evidence) -> Finding:
    """A complete target is reachable from every reachable state (probability-1 completion);
    otherwise the nearest trap (a bottom SCC without a complete target) is shown."""
    ex = ev.ex
    if ex.truncated:
        return Finding("completion", "unknown", "not decided: the state limit stopped exploration")
    n = len(ex.states)
    goals = ev.goals()
    can = can_reach(ev.graph(), goals)
    stuck = n - int(can.sum())
    if stuck == 0:
        return Finding("completion", "pass", f"a complete target is reachable from all {n:,} states",
                       numbers={"states": n, "goal_states": len(goals), "stuck_states": 0})
    bottoms = bottom_sccs(ev.graph(), ~can)
    nearest = bottoms[0]  # the one holding the state found first
    where = nearest[0]
    dead = len(nearest) == 1 and ex.offsets[where] == ex.offsets[where + 1]
    what = "a deadlock" if dead else f"a trap of {len(nearest):,} states"
    f = Finding("completion", "fail",
                f"{stuck:,} of {n:,} states cannot reach a complete target; "
                f"{len(bottoms):,} trap(s) (bottom SCCs without a complete target), the nearest "
                f"is {what} at depth {ex.depth(where)}",
                numbers={"states": n, "goal_states": len(goals), "stuck_states": stuck,
                         "traps": len(bottoms), "trap_states": len(nearest)})
    if ev.modules < ev.types.target_size:
        f.details.append(f"N = {ev.modules} is less than the target's {ev.types.target_size} modules: "
                         f"no complete target can form")
    return ev.attach(f, where)


def stability(ev: Evidence) -> Finding:
    """No rule changes a complete target."""
    types = ev.types
    # Any application that changes a label or a connection counts, even when the result is
    # isomorphic to the complete target again.
    changes = [(c, tr) for c, tr in ev.transitions if any(types.complete[t] for t in c)
               and any(rid == tr[0] for rid, _undo in undo_sites(types, c))]
    ncomplete = sum(1 for t in ev.reached if types.complete[t])
    if changes:
        c, tr = changes[0]
        f = Finding("stability", "fail", f"rule r{tr[0]} changes a complete target "
                    f"({len({tr[0] for _c, tr in changes})} rule(s) do)",
                    numbers={"complete_types": ncomplete, "changing_rules": sorted({tr[0] for _c, tr in changes})})
        return ev.attach(f, ev.first_state(_holds(c)))
    return Finding("stability", "unknown" if ev.ex.truncated else "pass",
                   f"no rule changes a complete target ({ncomplete} complete type(s) reachable)"
                   f"{ev.partial}", numbers={"complete_types": ncomplete, "changing_rules": []})


def single_irreversible(ev: Evidence) -> Finding:
    """Exactly one rule, the final one, has no reversal: declared (``reverse_of``) and
    semantic (every other reachable application is undone by one application)."""
    types, ex = ev.types, ev.ex
    rs = types.ruleset
    problems: list[str] = []
    for v in check(rs):
        if v.code in (REVERSE_OF, INEXACT_REVERSAL, IRREVERSIBLE):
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
    checked = sum(1 for c, tr in ev.transitions if not _is_self_loop(c, tr))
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
        where = ev.first_state(_holds(semantic_bad[0][0])) if semantic_bad else None
        return ev.attach(f, where)
    return Finding("single-irreversible", "unknown" if ex.truncated else "pass",
                   f"only r{types.final_rule} has no reversal; all {checked} other reachable "
                   f"transitions are undone by one transition{ev.partial}", numbers=numbers)


def reversibility(ev: Evidence) -> Finding:
    """Every reachable state without a complete target can return to all-free."""
    ex = ev.ex
    if ex.truncated:
        return Finding("reversibility", "unknown", "not decided: the state limit stopped exploration")
    n = len(ex.states)
    back = can_reach(ev.graph(), [0]).tolist()
    stuck = [i for i, (home, goal) in enumerate(zip(back, ex.goal)) if not home and not goal]
    partials = n - sum(ex.goal)
    if not stuck:
        return Finding("reversibility", "pass", f"all {partials:,} states without a complete "
                       f"target can return to all-free", numbers={"states": partials, "stuck": 0})
    count = len(stuck)
    f = Finding("reversibility", "fail", f"{count:,} of {partials:,} states without a complete target "
                f"cannot return to all-free", numbers={"states": partials, "stuck": count})
    return ev.attach(f, stuck[0])


def lint(ev: Evidence) -> Finding:
    """Dead rules, label collisions and partial structures with more than one growth point
    (``fail`` with ``strict``, else ``warn``)."""
    types, ex, rs = ev.types, ev.ex, ev.types.ruleset
    enabled = {tr[0] for _c, tr in ev.transitions}
    dead_rules = [r.id for r in rs.rules if r.id not in enabled]
    collisions = label_collisions(rs)
    growth = sorted(t for t in ev.reached if not types.complete[t] and types.size[t] >= 2
                    and types.growth_sites(t) > 1)
    found: list[str] = []
    if dead_rules and not ex.truncated:
        found.append("dead rules (never enabled): " + ", ".join(f"r{x}" for x in dead_rules))
    found.extend(collisions)
    found.extend(v.message for v in unproduced_labels(rs))
    if growth:
        found.append(f"{len(growth)} reachable partial structure type(s) with more than one growth point, "
                     f"e.g. {render_state(types, (0, growth[0]))[0]}")
    lnum = {"dead_rules": dead_rules if not ex.truncated else None, "label_collisions": len(collisions),
            "multi_growth_types": len(growth)}
    if found:
        f = Finding("lint", "fail" if ev.strict else "warn", f"{len(found)} finding(s){ev.partial}", found, lnum)
        if growth:
            ev.attach(f, ev.first_state(_holds((growth[0],))))
        return f
    return Finding("lint", "pass", f"no dead rules, label collisions or extra growth points"
                   f"{ev.partial}", numbers=lnum)


#: Every property, by name, in report order.
CHECKS: dict[str, Callable[[Evidence], Finding]] = {
    "safety": safety,
    "completion": completion,
    "stability": stability,
    "single-irreversible": single_irreversible,
    "reversibility": reversibility,
    "lint": lint,
}
#: The properties in report order.
PROPERTIES = tuple(CHECKS)


def verify_run(types: ComponentTypes, modules: int, max_states: int | None = None, strict: bool = False,
               progress: Progress | None = None) -> RunResult:
    """Explore ``modules`` modules and decide every property."""
    t0 = time.perf_counter()
    ex = explore(types, modules, max_states, progress)
    transitions: list[tuple[tuple[int, ...], Transition]] = []
    for t, trs in ex.unary_seen.items():
        transitions.extend(((t,), tr) for tr in trs)
    for (a, b), trs in ex.binary_seen.items():
        transitions.extend(((a, b), tr) for tr in trs)
    reached = set(ex.unary_seen)
    for _c, tr in transitions:
        reached.update(tr[2])
    reached.discard(FREE)
    ev = Evidence(types, modules, ex, strict, transitions, reached)
    findings = [decide(ev) for decide in CHECKS.values()]
    n = len(ex.states)
    depth = ex.depth(n - 1) if ex.states else 0
    return RunResult(modules, n, ex.transitions, len(reached) + 1, ex.truncated, ex.expanded,
                     n - ex.expanded, depth, time.perf_counter() - t0, findings)
