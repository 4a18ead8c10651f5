"""The proof for every N (docs/verify.md, "The proof for every N"): what holds for every number
of modules, not only the N explored.

1. **The closure.** The least set of component types holding the free module and closed under
   every transition (a rule on an edge of one type, a construct joining two) is exactly the
   set of types that *some* N forms: every reachable state's components lie in it (induction
   on the run), and each of its types forms from ``cost(t)`` free modules, the least number a
   shortest-derivation fixed point gives, and then for every N ≥ ``cost(t)`` (extra free
   modules never disable a rule, docs/semantics.md §2). Safety, stability and the single
   irreversible rule are facts about the closure's types and transitions, so they hold or fail
   for every N at once.
2. **Decomposition.** D is the *least* set holding the free module and every type with a unary
   transition whose products all lie in D: each type of D falls apart into free modules by
   rules inside itself, whatever the other components do. If every incomplete type of the
   closure is in D, every reachable state without a complete target returns to all-free
   (reversibility, every N), and every reachable state reaches a complete target for every
   N ≥ N0, the fewest modules that form one (completion, hence deadlock-freedom).
3. Where that sufficient condition fails, the incomplete type of least cost outside D is named
   (it *blocks* the proof), and the explicit explorer searches N upwards, from the size of the
   smallest blocking type, for the smallest counterexample, with its shortest trace. z3's state equation is asked about
   deadlock-freedom only then: it can still prove that part of completion.

Every claim is cross-checked against the explicit explorer (``tests/verify/test_alln.py``).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Any

from ggc.model.shared import SharedTypes
from ggc.model.types import FREE, ComponentTypes, Transition
from ggc.rules.check import reversal_findings
from ggc.verify.geometry import component_fault
from ggc.verify.properties import label_collisions, verify_run
from ggc.verify.trace import tree_text
from ggc.verify.undo import irreversibility_problem, undone_by

__all__ = ["Claim", "AllN", "Closure", "closure", "decomposable", "costs", "prove_all_n",
           "COUNTEREXAMPLE_STATES", "Z3_MAX_PLACES", "CLOSURE_BASE_BYTES", "CLOSURE_BYTES_PER_MODULE", "safety"]

#: The state limit of each explicit run that searches a counterexample.
COUNTEREXAMPLE_STATES = 100_000
#: The memory the closure's store may take, in proportion to the target:
#: ``CLOSURE_BASE_BYTES + CLOSURE_BYTES_PER_MODULE * |V|``, counting each type at
#: :attr:`~ggc.model.shared.SharedTypes.type_bytes` (about 1.2 KB for small targets, 3 KB at
#: 10^5 modules). RSGP's closures have |V| to 2|V| types, far below it; a rule set whose types
#: combine freely can have vastly more, and is then left to the explorer (for small targets
#: the bound is the 1,000 + 20 |V| types it always was).
CLOSURE_BASE_BYTES = 1000 * 1240
CLOSURE_BYTES_PER_MODULE = 20 * 1240
#: z3 is asked about deadlock-freedom only for closures up to this many types (its problem
#: grows with the closure; the direct argument needs no such limit).
Z3_MAX_PLACES = 4000


@dataclass(frozen=True, slots=True)
class Claim:
    name: str
    verdict: str  # "proved" | "fail" | "unproved" | "warn"
    text: str
    #: For a failure (or target-reachable): the least N from which it holds.
    from_n: int | None = None
    #: More lines: the blocking type, a counterexample's trace.
    details: tuple[str, ...] = ()


@dataclass(slots=True)
class AllN:
    places: int
    transitions: int
    #: N0: the fewest modules that form a complete target (None: no N forms one).
    bound: int | None = None
    claims: list[Claim] = field(default_factory=list)
    #: A dead marking the state equation allows: (N, {type: count}), if any.
    witness: tuple[int, dict[int, int]] | None = None

    @property
    def failed(self) -> bool:
        return any(c.verdict == "fail" for c in self.claims)

    @property
    def proved(self) -> bool:
        """Whether every claim is proved (a lint warning does not count against it)."""
        return self.bound is not None and all(c.verdict in ("proved", "warn") for c in self.claims)

    def unproved(self) -> list[str]:
        return [c.name for c in self.claims if c.verdict == "unproved"]

    def claim(self, name: str) -> Claim:
        return next(c for c in self.claims if c.name == name)

    def text_lines(self) -> list[str]:
        out = [f"all N (closure of component types: {self.places} types, {self.transitions} transitions):"]
        for c in self.claims:
            out.append(f"  {c.verdict.upper():<9} {c.name:<20} {c.text}")
            out.extend(f"            {d}" for d in c.details)
        return out

    def to_json(self) -> dict[str, Any]:
        return {"places": self.places, "transitions": self.transitions, "from_n": self.bound,
                "proved": self.proved,
                "claims": [{"name": c.name, "verdict": c.verdict, "text": c.text, "from_n": c.from_n,
                            "details": list(c.details)} for c in self.claims],
                "deadlock_witness": None if self.witness is None else
                {"modules": self.witness[0],
                 "marking": [[t, n] for t, n in sorted(self.witness[1].items())]}}


Arc = tuple[tuple[int, ...], Transition]


@dataclass(frozen=True, slots=True)
class Closure:
    """The types any N can form (``places``, in discovery order, the free type first), every
    transition among them, and whether it is complete: False when it was cut short at types
    larger than the target (unsafe, and not followed: there may be no end to them) or past
    ``max_types``."""

    places: list[int]
    arcs: list[Arc]
    closed: bool


def closure(store: SharedTypes, max_types: int | None = None) -> Closure:
    """The closure of the free type under every transition (see the module docstring), in
    the order of discovery: each type's unary transitions, then its constructs with each
    type met before it (and itself) that has a module it may join. Partners are looked up by
    the labels of open modules, never by scanning the types: linear in the types and
    transitions."""
    places = [FREE]
    position = {FREE: 0}
    arcs: list[Arc] = []
    closed = True
    #: label -> the expanded types with an open module of that label, in place order.
    having: dict[int, list[int]] = {}
    i = 0
    while i < len(places):
        t = places[i]
        i += 1
        if store.size[t] > store.target_size:
            closed = False
            continue
        new: list[Arc] = [((t,), tr) for tr in store.unary_of(t)]
        for lab in store.open_labels(t):
            having.setdefault(lab, []).append(t)
        met: set[int] = set()
        for lab in store.partners(t):
            met.update(having.get(lab, ()))
        for u in sorted(met, key=position.__getitem__):
            a, b = (u, t) if u <= t else (t, u)
            new.extend(((a, b), tr) for tr in store.binary_of(a, b))
        for arc in new:
            arcs.append(arc)
            for p in arc[1][2]:
                if p not in position:
                    position[p] = len(places)
                    places.append(p)
        if max_types is not None and len(places) > max_types:
            return Closure(places, arcs, False)
    return Closure(places, arcs, closed)


def safety(store: SharedTypes, cl: Closure) -> dict[int, str]:
    """Per unsafe type of the closure, why (docs/verify.md, "Safety for every N"). A type is
    *certified* safe, without looking at its tree, when it is complete and safe, or a
    communicate away from a certified type (same shape, same ports), or a part of a destroy
    of one, or consumed by a construct that makes one: each is a subtree, with its ports, of
    a certified type. Every other type is checked explicitly (the exact method, O(|t|))."""
    scratch = store.scratch
    implies: dict[int, list[int]] = {}
    for consumed, tr in cl.arcs:
        if len(consumed) == 2:
            implies.setdefault(tr[2][0], []).extend(consumed)
        elif store.is_communicate(tr):
            implies.setdefault(consumed[0], []).append(tr[2][0])
            implies.setdefault(tr[2][0], []).append(consumed[0])
        else:
            implies.setdefault(consumed[0], []).extend(tr[2])
    # A complete type has the target's shape, so it embeds; with ports it is checked as well
    # (the target itself may be laid out so that it overlaps). The certificate carries the
    # port checks too: a part of a component that uses no port twice, does not overlap itself
    # and embeds with its ports has each of these properties (ggc.verify.geometry).
    certified = {t for t in cl.places
                 if store.complete[t] and (not store.ported or component_fault(scratch, store.explicit(t)) is None)}
    queue = list(certified)
    while queue:
        for u in implies.get(queue.pop(), ()):
            if u not in certified:
                certified.add(u)
                queue.append(u)
    out: dict[int, str] = {}
    for t in cl.places:
        if t not in certified and t != FREE:
            why = component_fault(scratch, store.explicit(t))
            if why is not None:
                out[t] = why
    return out


def _produced(tr: Transition) -> list[int]:
    return sorted(list(tr[2]) + [FREE] * tr[1])


def costs(cl: Closure) -> dict[int, int]:
    """Per type of the closure: the fewest free modules a derivation of it starts from (a
    shortest-hyperpath fixed point: cost(free) = 1, and a transition's products cost at most
    the sum of what it consumes). Knuth's generalisation of Dijkstra's algorithm: types are
    settled in order of cost, a transition fires once all it consumes is settled —
    O(A log T) for A transitions and T types. Types not derivable are absent."""
    waiting: dict[int, list[int]] = {}
    missing = [0] * len(cl.arcs)
    for j, (consumed, _tr) in enumerate(cl.arcs):
        distinct = set(consumed)
        missing[j] = len(distinct)
        for t in distinct:
            waiting.setdefault(t, []).append(j)
    best: dict[int, int] = {FREE: 1}
    settled: dict[int, int] = {}
    heap = [(1, FREE)]
    while heap:
        c, t = heapq.heappop(heap)
        if t in settled:
            continue
        settled[t] = c
        for j in waiting.get(t, ()):
            missing[j] -= 1
            if missing[j]:
                continue
            consumed, tr = cl.arcs[j]
            total = sum(settled[x] for x in consumed)
            for p in tr[2]:
                if p not in settled and total < best.get(p, 1 << 62):
                    best[p] = total
                    heapq.heappush(heap, (total, p))
    return settled


def decomposable(cl: Closure) -> tuple[set[int], dict[int, Transition]]:
    """D, the least set holding the free type and every type with a unary transition whose
    products all lie in D, and for each of its types one such transition (a well-founded
    decomposition: following them from any type of D reaches free modules only). A worklist
    over the unary transitions, each counted down once per distinct product: linear."""
    waiting: dict[int, list[int]] = {}
    unary = [(j, consumed[0], tr) for j, (consumed, tr) in enumerate(cl.arcs) if len(consumed) == 1]
    missing: dict[int, int] = {}
    ready: list[int] = []
    for j, _t, tr in unary:
        distinct = set(tr[2])
        missing[j] = len(distinct)
        for p in distinct:
            waiting.setdefault(p, []).append(j)
        if not distinct:
            ready.append(j)
    source = {j: (t, tr) for j, t, tr in unary}
    members = {FREE}
    how: dict[int, Transition] = {}
    queue = list(ready)
    while queue:
        j = queue.pop()
        t, tr = source[j]
        if t in members:
            continue
        members.add(t)
        how[t] = tr
        for k in waiting.get(t, ()):
            missing[k] -= 1
            if missing[k] == 0:
                queue.append(k)
    return members, how


def prove_all_n(types: ComponentTypes, timeout_ms: int = 20000, max_types: int | None = None,
                search_states: int | None = COUNTEREXAMPLE_STATES, strict: bool = False) -> AllN:
    """Decide, for every N, what the closure can decide (see the module docstring); where the
    decomposition argument does not hold, explore explicitly (at most ``search_states`` states
    per N; None: no search) for the smallest counterexample. The closure is built in a
    :class:`~ggc.model.shared.SharedTypes` over ``types``' rule set (``types`` itself is left
    as it was: the explorer's runs use it) and cut short past ``max_types`` types (None: as
    many as ``CLOSURE_BASE_BYTES + CLOSURE_BYTES_PER_MODULE * |V|`` of memory hold)."""
    store = SharedTypes(types)
    V = store.target_size
    if max_types is None:
        max_types = (CLOSURE_BASE_BYTES + CLOSURE_BYTES_PER_MODULE * V) // store.type_bytes
    cl = closure(store, max_types)
    places, arcs, closed = cl.places, cl.arcs, cl.closed
    cost = costs(cl)
    res = AllN(len(places), len(arcs))

    def need(ts: tuple[int, ...]) -> int:
        return sum(cost[t] for t in ts)

    limit = (f"the closure was cut short past {max_types:,} types" if len(places) > max_types else
             "the closure of component types is incomplete (types larger than the target are not followed)")
    # safety
    unsafe = safety(store, cl)
    if unsafe:
        worst = min(unsafe, key=lambda t: (cost[t], t))
        res.claims.append(Claim("safety", "fail", f"a malformed structure ({store.size[worst]} modules, not a "
                                f"subtree of the target) forms for every N >= {cost[worst]}", cost[worst],
                                (f"malformed: {_text(store, worst)}",)))
    elif not closed:
        res.claims.append(Claim("safety", "unproved", limit))
    else:
        what = ("port-respecting subtrees of the target that use no port twice and do not overlap on "
                "the lattice" if store.ported else "subtrees of the target")
        res.claims.append(Claim("safety", "proved", f"for every N, the {len(places)} component types any "
                                f"number of modules can form are {what}"))
    proper = [(c, tr) for c, tr in arcs if sorted(c) != _produced(tr)]
    # stability
    changes = [(c, tr) for c, tr in arcs if any(store.complete[t] for t in c)
               and any(app.rule == tr[0] for app in store.applications(c))]
    if changes:
        c, tr = min(changes, key=lambda a: need(a[0]))
        res.claims.append(Claim("stability", "fail", f"rule r{tr[0]} changes a complete target for every "
                                f"N >= {need(c)}", need(c)))
    elif not closed:
        res.claims.append(Claim("stability", "unproved", limit))
    else:
        res.claims.append(Claim("stability", "proved", "for every N, no rule applies to a complete target"))
    # single irreversible rule (semantic)
    bad = []
    for c in sorted({c for c, _tr in arcs}):
        for app in store.applications(c):
            why_not = irreversibility_problem(app.rule, undone_by(app, store.edge_rules, store.construct_rules),
                                              store.final_rule)
            if why_not is not None:
                bad.append((need(c), why_not))
    # What the declared reversals get wrong (a dangling or missing reverse_of, zero or several
    # irreversible rules) fails the property for every N, as the explicit check says.
    declared = reversal_findings(types.ruleset)
    if declared:
        more = f" (and {len(declared) - 1} more)" if len(declared) > 1 else ""
        res.claims.append(Claim("single-irreversible", "fail", declared[0].message + more))
    elif store.final_rule is None:
        res.claims.append(Claim("single-irreversible", "fail", "no rule is declared irreversible"))
    elif bad:
        n, why = min(bad)
        res.claims.append(Claim("single-irreversible", "fail", f"{why} for every N >= {n}", n))
    elif not closed:
        res.claims.append(Claim("single-irreversible", "unproved", limit))
    else:
        res.claims.append(Claim("single-irreversible", "proved", f"for every N, every one of the {len(proper)} "
                                f"transitions but r{store.final_rule}'s is undone by one transition"))
    # a complete target forms
    goal = [t for t in places if store.complete[t]]
    best = min((cost[t] for t in goal), default=None)
    res.bound = best
    if best is not None:
        exact = " (no fewer can: it has that many modules)" if best == V else ""
        res.claims.append(Claim("target-reachable", "proved", f"a complete target forms for every N >= {best}"
                                f"{exact}; extra free modules never disable a rule", best))
    elif closed:
        res.claims.append(Claim("target-reachable", "fail", "no number of modules forms a complete target"))
    else:
        res.claims.append(Claim("target-reachable", "unproved", limit))
    # completion and reversibility: decomposition
    members, _how = decomposable(cl)
    blocking = sorted((t for t in places if not store.complete[t] and t not in members),
                      key=lambda t: (cost.get(t, 1 << 62), store.size[t], t))
    if closed and not blocking and best is not None:
        res.claims.append(Claim("completion", "proved", f"for every N >= {best}: every incomplete type of the "
                                f"closure decomposes on its own ({len(members) - 1} types), so every reachable "
                                f"state returns to all-free, from which a complete target forms"))
        res.claims.append(Claim("deadlock-freedom", "proved", f"for every N >= {best}: follows from completion"))
        res.claims.append(Claim("reversibility", "proved", "for every N: every incomplete type of the closure "
                                "decomposes into free modules by rules inside itself"))
    else:
        _undecomposed(types, store, cl, cost, blocking, best, closed, search_states, timeout_ms, proper, res,
                      limit)
    res.claims.append(_lint(store, cl, strict))
    return res


def _undecomposed(types: ComponentTypes, store: SharedTypes, cl: Closure, cost: dict[int, int],
                  blocking: list[int], best: int | None, closed: bool, search_states: int | None,
                  timeout_ms: int, proper: list[Arc], res: AllN, limit: str) -> None:
    """Completion, deadlock-freedom and reversibility where the decomposition argument fails:
    the blocking type, and the smallest counterexample the explorer finds (on ``types``), N
    upwards from the fewest modules that hold a blocking type."""
    why: tuple[str, ...] = (limit,)
    if closed and blocking:
        t = blocking[0]
        why = (f"blocking type ({store.size[t]} modules, forms for every N >= {cost[t]}; no rule inside "
               f"it starts a decomposition into free modules): {_text(store, t)}",)
    else:
        if closed:
            why = ("no number of modules forms a complete target",)
        blocking = []  # an unexpanded type is not known to block
    found: dict[str, tuple[int, tuple[str, ...]]] = {}
    searched: int | None = None
    lo = 2
    if search_states is not None:
        # A state from which all-free is unreachable holds a type outside D (else its types
        # decompose one after the other), an incomplete one unless the state holds a
        # target: a blocking type. So no N below the smallest blocking type's size is a
        # counterexample to reversibility, and the first N refuted from there is the smallest.
        # (Its cost, where the search once began, is only an upper bound on the N that forms it.)
        lo = max(2, min((store.size[t] for t in blocking), default=best or 2))
        hi = max(lo, best or lo) + 2
        n = lo
        while n <= hi:
            run = verify_run(types, n, search_states)
            if run.truncated:
                break
            searched = n
            for f in run.findings:
                if f.name in ("completion", "reversibility") and f.verdict == "fail" and f.name not in found:
                    if f.name == "completion" and (best is None or n < best):
                        continue  # no complete target can form yet: not a counterexample
                    steps = f.trace.steps if f.trace is not None else ()
                    lines = [f"counterexample: N = {n}: {f.figure}"]
                    lines.append(f"shortest trace from all-free ({len(steps)} step{'s' * (len(steps) != 1)}):")
                    lines.extend(f"  {k:>3}. {st.text()}" for k, st in enumerate(steps, 1))
                    found[f.name] = (n, tuple(lines))
            if len(found) == 2:
                break
            # Below N0 only reversibility can be refuted: once it is, go on at N0.
            n = best if "reversibility" in found and best is not None and n + 1 < best else n + 1
    for name in ("completion", "reversibility"):
        start = best if name == "completion" else lo
        covered = (f" (the explorer finds no counterexample for N = {start} … {searched})"
                   if searched is not None and start is not None and searched >= start else "")
        if name in found:
            n, shown = found[name]
            res.claims.append(Claim(name, "fail", f"fails for N = {n} (the first counterexample the explorer "
                                    f"finds, searching from N = {start} up)", n, why + shown))
        else:
            res.claims.append(Claim(name, "unproved", f"not proved for every N{covered}", None, why))
        if name == "completion":
            if "completion" in found:
                n = found["completion"][0]
                res.claims.append(Claim("deadlock-freedom", "unproved", f"not proved for every N: completion "
                                        f"fails for N = {n}"))
            elif closed and best is not None and len(cl.places) <= Z3_MAX_PLACES:
                res.claims.append(_deadlock(store, cl.places, proper, best, timeout_ms, res))
            else:
                res.claims.append(Claim("deadlock-freedom", "unproved", f"not proved for every N{covered}"))


def _lint(store: SharedTypes, cl: Closure, strict: bool) -> Claim:
    """Lint for every N: dead rules (no transition of the closure uses them), label collisions,
    and incomplete types of the closure with more than one growth point."""
    rs = store.ruleset
    used = {tr[0] for _c, tr in cl.arcs}
    dead = [r.id for r in rs.rules if r.id not in used] if cl.closed else []
    found: list[str] = []
    if dead:
        found.append("dead rules (no number of modules enables them): " + ", ".join(f"r{x}" for x in dead))
    found.extend(label_collisions(rs))
    growth = [t for t in cl.places if not store.complete[t] and store.size[t] >= 2 and store.growth_sites(t) > 1]
    if growth:
        found.append(f"{len(growth)} partial structure type(s) with more than one growth point, e.g. "
                     f"{_text(store, growth[0])}")
    if found:
        return Claim("lint", "fail" if strict else "warn", f"{len(found)} finding(s)", None, tuple(found))
    return Claim("lint", "proved", "for every N: no dead rules, label collisions or extra growth points")


def _text(store: SharedTypes, t: int) -> str:
    """A type as :func:`ggc.verify.trace.tree_text` writes it (materialised: O(|t|))."""
    return tree_text(store.scratch, store.explicit(t))


def _deadlock(types: SharedTypes, places: list[int], arcs: list[Arc], V: int, timeout_ms: int, res: AllN) -> Claim:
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
