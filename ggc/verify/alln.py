"""``ggc verify --all-n``: what holds for every number of modules, not only the N explored.

The *counter abstraction* forgets which modules form which component and keeps how many
components of each type there are: a Petri net whose places are the component types and whose
transitions are the type transitions (a unary rule consumes one component, a construct two).

1. The places are the closure of the free type under all transitions, with unlimited tokens:
   exactly the types that *some* N can form (each needs at most ``cost(t)`` modules, found by
   a shortest-derivation fixpoint; extra free modules never disable anything, so it is
   reachable for every N ≥ cost(t)). Safety, stability and the semantic single-irreversible
   rule are facts about this finite net, hence hold or fail for all N at once.
2. Deadlock-freedom for all N ≥ |V| is an SMT question (z3): is there an N ≥ |V|, a marking M
   and firing counts x ≥ 0 with ``M = N·[free] + C·x`` (the state equation, an
   over-approximation of reachability) in which no transition is enabled and no place holds a
   complete target? *unsat* proves every reachable state without a complete target has a move.
3. Completion with probability 1 and reversibility are reachability-from-every-state
   properties; the state equation over-approximates reachability, so it cannot establish
   them. They are reported as not proved for all N (checked explicitly for the N explored).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ggc.model.types import FREE, ComponentTypes, Transition
from ggc.verify.undo import undo_failures, undo_sites

__all__ = ["Claim", "AllN", "prove_all_n"]

#: Beyond this many types the closure is given up (the claims become "unproved").
MAX_TYPES = 4000


@dataclass(frozen=True, slots=True)
class Claim:
    name: str
    verdict: str  # "proved" | "fail" | "unproved"
    text: str
    #: For a failure (or target-reachable): the least N from which it holds.
    from_n: int | None = None


@dataclass(slots=True)
class AllN:
    places: int
    transitions: int
    claims: list[Claim] = field(default_factory=list)
    #: A dead marking the state equation allows: (N, {type: count}), if any.
    witness: tuple[int, dict[int, int]] | None = None

    @property
    def failed(self) -> bool:
        return any(c.verdict == "fail" for c in self.claims)

    def claim(self, name: str) -> Claim:
        return next(c for c in self.claims if c.name == name)

    def text_lines(self) -> list[str]:
        out = [f"all N (counter abstraction: {self.places} places, {self.transitions} transitions):"]
        for c in self.claims:
            out.append(f"  {c.verdict.upper():<9} {c.name:<20} {c.text}")
        return out

    def to_json(self) -> dict[str, Any]:
        return {"places": self.places, "transitions": self.transitions,
                "claims": [{"name": c.name, "verdict": c.verdict, "text": c.text, "from_n": c.from_n}
                           for c in self.claims],
                "deadlock_witness": None if self.witness is None else
                {"modules": self.witness[0],
                 "marking": [[t, n] for t, n in sorted(self.witness[1].items())]}}


Arc = tuple[tuple[int, ...], Transition]


def _closure(types: ComponentTypes, limit: int) -> tuple[list[int], list[Arc], bool]:
    """The types any N can form, every transition among them, and whether the closure is
    complete (not cut short by ``limit`` or by structures larger than the target)."""
    places = [FREE]
    known = {FREE}
    arcs: list[Arc] = []
    complete = True
    i = 0
    while i < len(places):
        t = places[i]
        i += 1
        if types.size[t] > types.target_size:
            complete = False  # unsafe anyway; do not follow it
            continue
        new: list[Arc] = [((t,), tr) for tr in types.unary_of(t)]
        for u in places[:i]:
            if types.size[u] > types.target_size:
                continue
            a, b = (u, t) if u <= t else (t, u)
            if types.interacts(a, b):
                new.extend(((a, b), tr) for tr in types.binary_of(a, b))
        for arc in new:
            arcs.append(arc)
            for p in arc[1][2]:
                if p not in known:
                    known.add(p)
                    places.append(p)
        if len(places) > limit:
            return places, arcs, False
    return places, arcs, complete


def _costs(types: ComponentTypes, places: list[int], arcs: list[Arc]) -> dict[int, int]:
    inf = 1 << 60
    cost = {t: inf for t in places}
    cost[FREE] = 1
    changed = True
    while changed:
        changed = False
        for consumed, tr in arcs:
            c = sum(cost[x] for x in consumed)
            if c >= inf:
                continue
            prods = list(tr[2]) + ([FREE] if tr[1] else [])
            for p in prods:
                if c < cost.get(p, inf):
                    cost[p] = c
                    changed = True
    return cost


def _produced(tr: Transition) -> list[int]:
    return sorted(list(tr[2]) + [FREE] * tr[1])


def prove_all_n(types: ComponentTypes, timeout_ms: int = 20000) -> AllN:
    """Decide, for all N, what the counter abstraction can decide (see the module docstring)."""
    places, arcs, closed = _closure(types, MAX_TYPES)
    cost = _costs(types, places, arcs)
    res = AllN(len(places), len(arcs))
    V = types.target_size

    def need(ts: tuple[int, ...]) -> int:
        return sum(cost[t] for t in ts)

    # safety
    unsafe = [t for t in places if not types.safe[t]]
    if unsafe:
        worst = min(unsafe, key=lambda t: (cost[t], t))
        res.claims.append(Claim("safety", "fail", f"a malformed structure ({types.size[worst]} modules, not a "
                                f"subtree of the target) forms for every N >= {cost[worst]}", cost[worst]))
    elif not closed:
        res.claims.append(Claim("safety", "unproved", f"the closure of component types exceeds {MAX_TYPES}"))
    else:
        res.claims.append(Claim("safety", "proved", f"for every N, the {len(places)} component types any "
                                f"number of modules can form are subtrees of the target"))
    proper = [(c, tr) for c, tr in arcs if sorted(c) != _produced(tr)]
    # stability
    changes = [(c, tr) for c, tr in arcs if any(types.complete[t] for t in c)
               and any(rid == tr[0] for rid, _undo in undo_sites(types, c))]
    if changes:
        c, tr = min(changes, key=lambda a: need(a[0]))
        res.claims.append(Claim("stability", "fail", f"rule r{tr[0]} changes a complete target for every "
                                f"N >= {need(c)}", need(c)))
    elif not closed:
        res.claims.append(Claim("stability", "unproved", "the closure of component types is incomplete"))
    else:
        res.claims.append(Claim("stability", "proved", "for every N, no rule applies to a complete target"))
    # single irreversible rule (semantic)
    consumed_sets = sorted({c for c, _tr in arcs})
    bad = [(need(c), why) for c, _rid, why in undo_failures(types, consumed_sets)]
    if types.final_rule is None:
        res.claims.append(Claim("single-irreversible", "fail", "no rule is declared irreversible"))
    elif bad:
        n, why = min(bad)
        res.claims.append(Claim("single-irreversible", "fail", f"{why} for every N >= {n}", n))
    elif not closed:
        res.claims.append(Claim("single-irreversible", "unproved", "the closure of component types is incomplete"))
    else:
        res.claims.append(Claim("single-irreversible", "proved", f"for every N, every one of the {len(proper)} "
                                f"transitions but r{types.final_rule}'s is undone by one transition"))
    # a complete target forms
    goal = [t for t in places if types.complete[t]]
    best = min((cost[t] for t in goal), default=None)
    if best is not None and best <= V:
        res.claims.append(Claim("target-reachable", "proved", f"a complete target is reachable for every "
                                f"N >= {best} (monotonicity: extra free modules never disable a rule)", best))
    elif best is not None:
        res.claims.append(Claim("target-reachable", "fail", f"a complete target needs N >= {best} modules", best))
    elif closed:
        res.claims.append(Claim("target-reachable", "fail", "no number of modules forms a complete target"))
    else:
        res.claims.append(Claim("target-reachable", "unproved", "the closure of component types is incomplete"))
    # deadlock-freedom (z3)
    if not closed:
        res.claims.append(Claim("deadlock-freedom", "unproved", "the closure of component types is incomplete"))
    else:
        res.claims.append(_deadlock(types, places, proper, V, timeout_ms, res))
    res.claims.append(Claim("completion", "unproved", "probability-1 completion needs reachability from every "
                            "state; the state equation over-approximates reachability, so it cannot prove it "
                            "for all N (decided explicitly for the N explored)"))
    res.claims.append(Claim("reversibility", "unproved", "a return to all-free from every state is likewise "
                            "beyond the state equation (decided explicitly for the N explored)"))
    return res


def _deadlock(types: ComponentTypes, places: list[int], arcs: list[Arc], V: int, timeout_ms: int, res: AllN) -> Claim:
    import z3  # type: ignore[import-untyped]

    # A fresh context per question: z3's answers (the witness) then do not depend on what
    # was asked before in the same process, so reports stay byte-identical.
    ctx = z3.Context()
    M = {t: z3.Int(f"m{t}", ctx) for t in places}
    X = [z3.Int(f"x{j}", ctx) for j in range(len(arcs))]
    N = z3.Int("N", ctx)
    opt = z3.Optimize(ctx=ctx)
    opt.set("timeout", timeout_ms)
    opt.add(N >= V)
    for v in list(M.values()) + X:
        opt.add(v >= 0)
    delta: dict[int, list[tuple[int, int]]] = {t: [] for t in places}
    for j, (c, tr) in enumerate(arcs):
        net: dict[int, int] = {}
        for t in c:
            net[t] = net.get(t, 0) - 1
        for t in _produced(tr):
            net[t] = net.get(t, 0) + 1
        for t, k in net.items():
            if k:
                delta[t].append((j, k))
    for t in places:
        rhs = z3.Sum([k * X[j] for j, k in delta[t]]) if delta[t] else z3.IntVal(0, ctx)
        opt.add(M[t] == (N if t == FREE else 0) + rhs)
    opt.add(z3.Sum([types.size[t] * M[t] for t in places]) == N)
    for t in places:
        if types.complete[t]:
            opt.add(M[t] == 0)
    for c, _tr in arcs:
        if len(c) == 2 and c[0] == c[1]:
            opt.add(M[c[0]] <= 1)
        else:
            opt.add(z3.Or([M[t] == 0 for t in set(c)]))
    opt.minimize(N)
    verdict = opt.check()
    if verdict == z3.unknown and "interrupted" in opt.reason_unknown():
        raise KeyboardInterrupt  # z3 took the Ctrl-C: the user stopped ggc, nothing is undecided
    if verdict == z3.unsat:
        return Claim("deadlock-freedom", "proved", f"z3: for every N >= {V}, every state the state equation "
                     f"allows without a complete target has an enabled rule ({len(arcs)} transitions)")
    if verdict == z3.sat:
        mdl = opt.model()
        n = mdl.eval(N).as_long()
        marking = {t: mdl.eval(M[t]).as_long() for t in places}
        marking = {t: k for t, k in marking.items() if k}
        res.witness = (n, marking)
        return Claim("deadlock-freedom", "unproved", f"z3: the state equation allows a dead marking without a "
                     f"complete target at N = {n} (it may be unreachable; the explorer decides for the N it "
                     f"explores)")
    return Claim("deadlock-freedom", "unproved", f"z3 gave no answer ({opt.reason_unknown()})")
