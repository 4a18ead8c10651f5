"""Shortest traces and readable states.

A trace is the BFS path from the all-free state to an offending state, one step per rule
application: the rule, the two modules' labels before and after, and whether they were
connected. A state is shown as its components, each a small tree written ``label(child, …)``
rooted at its centre.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ggc.model.canon import centres
from ggc.model.explore import Exploration, State, successors
from ggc.model.types import FREE, ComponentTypes, Witness
from ggc.verify.geometry import component_fault

__all__ = ["Step", "Trace", "trace_to", "render_state", "state_json", "tree_text"]


@dataclass(frozen=True, slots=True)
class Step:
    rule: int
    kind: str
    before: tuple[str, str]
    after: tuple[str, str]
    connected: tuple[bool, bool]

    def text(self) -> str:
        b = f"{self.before[0]} {'-' if self.connected[0] else ' '} {self.before[1]}"
        a = f"{self.after[0]} {'-' if self.connected[1] else ' '} {self.after[1]}"
        return f"r{self.rule} [{self.kind}] {b} => {a}"

    def to_json(self) -> dict[str, Any]:
        return {"rule": self.rule, "kind": self.kind, "before": list(self.before),
                "after": list(self.after), "connected_before": self.connected[0],
                "connected_after": self.connected[1]}


@dataclass(frozen=True, slots=True)
class Trace:
    """The shortest rule sequence from all-free to ``state`` (its index in the exploration)."""

    state_index: int
    state: State
    steps: tuple[Step, ...]


def trace_to(types: ComponentTypes, ex: Exploration, target: int) -> Trace:
    path = ex.path(target)
    steps: list[Step] = []
    kinds = {r.id: r.kind.value for r in types.ruleset.rules}
    for a, b in zip(path, path[1:]):
        want = ex.states[b]
        rid = ex.parent_rule[b]
        found: Witness | None = None
        for new, r, wit in successors(types, ex.states[a]):
            if new == want and r == rid:
                found = wit
                break
        if found is None:  # pragma: no cover - the fast and slow successor paths agree
            raise AssertionError(f"no transition from state {a} to state {b}")
        steps.append(Step(found.rule, kinds[found.rule], found.before, found.after, found.connected))
    return Trace(target, ex.states[target], tuple(steps))


def tree_text(types: ComponentTypes, t: int) -> str:
    """A type as ``label(child, child)``, rooted at its (first) centre, children sorted."""
    labels, adj = types.labels[t], types.adj[t]
    root = centres(adj)[0]
    parent = [-2] * len(labels)
    parent[root] = -1
    order = [root]
    for v in order:
        for w in adj[v]:
            if parent[w] == -2:
                parent[w] = v
                order.append(w)
    text = [""] * len(labels)
    kids: list[list[str]] = [[] for _ in labels]
    for v in reversed(order):
        ks = sorted(kids[v])
        name = types.label(labels[v])
        text[v] = f"{name}({', '.join(ks)})" if ks else name
        if parent[v] >= 0:
            kids[parent[v]].append(text[v])
    return text[root]


def _components(s: State) -> list[tuple[int, int]]:
    counts: dict[int, int] = {}
    for t in s[1:]:
        counts[t] = counts.get(t, 0) + 1
    return sorted(counts.items())


def _malformed_tag(types: ComponentTypes, t: int) -> str:
    """The short tag of a malformed component: what is wrong with it, in the reading the
    verification used (for a ported rule set: a port used twice, a collision on the lattice,
    or no port-respecting subtree)."""
    if not types.ported:
        return "not a subtree of the target"
    fault = component_fault(types, t) or ""
    if fault.startswith("uses port"):
        return "a port used twice"
    if fault.startswith("overlaps"):
        return "a collision on the lattice"
    return "not a port-respecting subtree of the target"


def render_state(types: ComponentTypes, s: State) -> list[str]:
    """One line per component type of a state (free modules last)."""
    out = []
    for t, c in _components(s):
        flags = []
        if types.complete[t]:
            flags.append("complete")
        if not types.safe[t]:
            flags.append(_malformed_tag(types, t))
        note = f"  [{', '.join(flags)}]" if flags else ""
        out.append(f"{c} x ({types.size[t]} modules) {tree_text(types, t)}{note}")
    if s[0]:
        out.append(f"{s[0]} x free {types.label(0)}")
    return out


def state_json(types: ComponentTypes, s: State) -> dict[str, Any]:
    comps = []
    for t, c in _components(s):
        labels, adj = types.labels[t], types.adj[t]
        comps.append({"count": c, "size": types.size[t], "complete": types.complete[t],
                      "subtree_of_target": types.safe[t], "tree": tree_text(types, t),
                      "labels": [types.label(x) for x in labels],
                      "edges": sorted([u, v] for u in range(len(adj)) for v in adj[u] if u < v)})
    return {"free": s[0], "components": comps}


def state_dot(types: ComponentTypes, s: State, title: str, steps: tuple[Step, ...]) -> str:
    """A Graphviz drawing of a state's components, with the trace as the graph's caption."""
    def q(x: str) -> str:
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = ["graph state {", f"  label={q(title + chr(10) + chr(10).join(st.text() for st in steps))};",
             "  labeljust=l; node [shape=circle, fontsize=10];"]
    k = 0
    for ci, (t, c) in enumerate(_components(s) + ([(FREE, s[0])] if s[0] else [])):
        labels, adj = types.labels[t], types.adj[t]
        lines.append(f"  subgraph cluster_{ci} {{ label={q(f'{c} x')};")
        for u, lab in enumerate(labels):
            lines.append(f"    n{k + u} [label={q(types.label(lab))}];")
        for u in range(len(adj)):
            for v in adj[u]:
                if u < v:
                    lines.append(f"    n{k + u} -- n{k + v};")
        lines.append("  }")
        k += len(labels)
    lines.append("}")
    return "\n".join(lines) + "\n"
