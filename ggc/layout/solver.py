"""Grid layout with z3: a cell and an orientation for every module, facing ports for every edge.

The encoding (see docs/layout.md for the measurements behind it):

* The tree is rooted at its first module. Each edge gets one 2-bit variable, the world
  direction from parent to child; each module's cell is the root's cell plus the unit steps on
  its path, so every edge joins neighbouring cells *by construction*.
* A module's orientation is a 2-bit variable (a constant N without rotations). The port of the
  parent end is ``direction - orientation`` and that of the child end ``direction + 2 -
  orientation`` (2-bit arithmetic wraps mod 4), so the two ports face each other by construction.
* What remains are constraints: a module's edges leave in different directions (so its ports
  are distinct), and no two modules share a cell. Two modules can only meet when their tree
  distance is even (a cell's colour on the checkerboard alternates along a path) and at least 4
  (distance 2 is ruled out by the distinct directions), so only those pairs get a constraint.
* Each user annotation (a port on an edge end, an orientation) is asserted under its own
  tracking literal, so that an unsat core names the annotations that conflict.
* The bounding box: coordinates are bounded by ``W-1`` and ``H-1``; after a first solution, a
  descending search on the semi-perimeter (each probe a fresh encoding with the bound, solved by
  bit-blasting) tightens it until it is proved minimal or the time budget is spent.

Before z3 runs, two cheap checks explain the commonest impossibilities exactly: a module with
more neighbours than ports, and a *packing* argument (a module with more modules within k steps,
at distances of k's parity, than the grid has cells of that parity within Manhattan distance k).
Then a depth-first placement (:mod:`ggc.layout.search`) gets a short budget for a first layout:
it lays out long thin trees at once, on which z3 is slowest; z3 finds the first layout when it
fails, decides that there is none, and always does the box tightening.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass

import z3  # type: ignore[import-untyped]

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import (
    LAYOUT_CONFLICT,
    LAYOUT_IMPOSSIBLE,
    LAYOUT_TIMEOUT,
    LAYOUT_TOO_LARGE,
    TOO_MANY_NEIGHBOURS,
)
from ggc.layout.model import (
    DEFAULT_OPTIMISE_TIME,
    DEFAULT_TIMEOUT,
    Annotation,
    Layout,
    LayoutProblem,
    Placement,
)
from ggc.layout.search import greedy_layout
from ggc.ports import PORTS
from ggc.progress import Progress

__all__ = ["LayoutError", "MAX_LAYOUT_MODULES", "PackingWitness", "packing_witness", "solve", "DEFAULT_TIMEOUT", "DEFAULT_OPTIMISE_TIME"]

#: The largest target the z3 encoding accepts (it has a constraint per pair of modules at even
#: tree distance, so its size grows with the square of the module count).
MAX_LAYOUT_MODULES = 1000
#: Placements the depth-first search may try before z3 takes over (about 0.3 s).
_SEARCH_BUDGET = 50_000
#: How far (tree steps) the packing check looks around each module.
_PACKING_RADIUS = 12
#: z3's random seed. The canonical tie-break makes the layout independent of it (and of z3's
#: version); it stays fixed so that a layout the tie-break had no time for is reproducible.
_Z3_SEED = 0

#: A canonical key: the port of one end of an edge, as (edge, end).
_Key = tuple[int, int]


@dataclass(frozen=True, slots=True)
class PackingWitness:
    """Module ``centre`` has ``count`` modules at tree distance ≤ ``radius`` with the parity of
    ``radius``, but the grid has only ``cells`` cells of that parity within Manhattan distance
    ``radius`` of a cell: two of them would share a cell."""

    centre: int
    radius: int
    count: int
    cells: int


class LayoutError(GgcError):
    """No layout: the diagnostic, and for tests and tools the reason as data — the conflicting
    annotations (``core``) or the counting ``witness`` (both empty: z3 proved the tree alone
    impossible, or ``timed_out``)."""

    def __init__(self, diagnostic: Diagnostic, core: tuple[Annotation, ...] = (),
                 witness: PackingWitness | None = None, timed_out: bool = False) -> None:
        super().__init__(diagnostic)
        self.core = core
        self.witness = witness
        self.timed_out = timed_out


def grid_cells(radius: int) -> int:
    """Cells at Manhattan distance ≤ radius from a cell and of the same parity as radius."""
    return sum(4 * i if i else 1 for i in range(radius % 2, radius + 1, 2))


def packing_witness(problem: LayoutProblem, max_radius: int = _PACKING_RADIUS) -> PackingWitness | None:
    """A proof by counting that ``problem``'s tree has no grid layout, or None.

    A module at tree distance j from c lies at Manhattan distance ≤ j from c, of j's parity;
    those with j ≤ k and j ≡ k (mod 2) need distinct cells among ``grid_cells(k)``.
    """
    adj = problem.adjacency()
    for c in range(problem.size):
        dist = {c: 0}
        frontier = [c]
        counts = [1]
        while frontier and len(counts) <= max_radius:
            nxt = []
            for x in frontier:
                for y, _ in adj[x]:
                    if y not in dist:
                        dist[y] = dist[x] + 1
                        nxt.append(y)
            frontier = nxt
            if not nxt:
                break
            counts.append(len(nxt))
            # Check each radius as soon as it is known: a bushy tree fails at a small one,
            # before its balls grow large.
            k = len(counts) - 1
            count = sum(counts[k % 2: k + 1: 2])
            cells = grid_cells(k)
            if count > cells:
                return PackingWitness(c, k, count, cells)
    return None


def _degree_errors(problem: LayoutProblem) -> list[Diagnostic]:
    out = []
    adj = problem.adjacency()
    for i, nb in enumerate(adj):
        if len(nb) > len(PORTS):
            notes = tuple((f"edge {problem.names[i]} -- {problem.names[j]}", problem.edge_span(k))
                          for j, k in nb)
            out.append(Diagnostic(
                f"module '{problem.names[i]}' has {len(nb)} neighbours but only {len(PORTS)} ports",
                TOO_MANY_NEIGHBOURS, span=problem.node_span(i), path=problem.source, notes=notes,
                hint=f"a module docks at most {len(PORTS)} neighbours; move some further down the tree"))
    return out


class _Tree:
    """What every encoding of one problem shares: the rooted tree and the module pairs that need
    a non-overlap constraint (computed once; each z3 probe builds a fresh encoding from it)."""

    def __init__(self, problem: LayoutProblem) -> None:
        n = problem.size
        self.adj = adj = problem.adjacency()
        # Root at module 0; BFS order, parent and the edge to the parent.
        self.parent = [-1] * n
        self.parent_edge = [-1] * n
        order = [0]
        seen = [False] * n
        seen[0] = True
        for x in order:
            for y, k in adj[x]:
                if not seen[y]:
                    seen[y] = True
                    self.parent[y] = x
                    self.parent_edge[y] = k
                    order.append(y)
        self.order = order
        self.pairs: list[tuple[int, int]] = []
        for a in range(n):
            dist = {a: 0}
            queue = [a]
            for x in queue:
                for y, _ in adj[x]:
                    if y not in dist:
                        dist[y] = dist[x] + 1
                        queue.append(y)
            self.pairs.extend((a, b) for b, d in dist.items() if b > a and d >= 4 and d % 2 == 0)


class _Encoding:
    """The z3 model of one problem (see the module docstring).

    With ``tracked`` every annotation is asserted under its own literal (for unsat cores), else
    as a plain constraint; ``bound`` caps the box's semi-perimeter (W-1)+(H-1). Each encoding is
    checked once, without assumptions: z3 then bit-blasts the whole problem to its SAT solver,
    which on these problems is many times faster than its incremental core (measured: 4 s
    against 30-40 s for 100 modules).
    """

    def __init__(self, problem: LayoutProblem, tree: _Tree, tracked: bool = False,
                 bound: int | None = None) -> None:
        self.problem = problem
        n = problem.size
        self.n = n
        self.parent = tree.parent
        adj = tree.adj
        # A context of its own: z3's choices depend on the terms created before, so a shared
        # context would make the layout depend on what else ran in the process.
        self.ctx = ctx = z3.Context()
        self.solver = z3.SolverFor("QF_BV", ctx=ctx)
        self.solver.set("random_seed", _Z3_SEED)
        s = self.solver
        w = max(n.bit_length() + 1, 3)
        self.dirs = [z3.BitVec(f"d{k}", 2, ctx) for k in range(len(problem.edges))]
        has_orient = any(a.edge is None for a in problem.annotations)
        self.theta: list[z3.BitVecRef] = []
        for v in range(n):
            if problem.rotations and not (v == 0 and not has_orient):
                self.theta.append(z3.BitVec(f"o{v}", 2, ctx))
            else:
                self.theta.append(z3.BitVecVal(0, 2, ctx))
        one, zero, minus = z3.BitVecVal(1, w, ctx), z3.BitVecVal(0, w, ctx), z3.BitVecVal(-1, w, ctx)
        xs: list[z3.BitVecRef] = [z3.BitVecVal(0, w, ctx)] * n
        ys: list[z3.BitVecRef] = [z3.BitVecVal(0, w, ctx)] * n
        xs[0] = z3.BitVec("x0", w, ctx)
        ys[0] = z3.BitVec("y0", w, ctx)
        for v in tree.order[1:]:
            d = self.dirs[tree.parent_edge[v]]
            p = tree.parent[v]
            xs[v] = xs[p] + z3.If(d == 1, one, z3.If(d == 3, minus, zero))
            ys[v] = ys[p] + z3.If(d == 0, one, z3.If(d == 2, minus, zero))
        self.xs, self.ys = xs, ys
        # The direction each edge leaves each module in: distinct per module.
        for v in range(n):
            dv = [self.dirs[k] if self.parent[y] == v else self.dirs[k] + 2 for y, k in adj[v]]
            for i in range(len(dv)):
                for j in range(i + 1, len(dv)):
                    s.add(dv[i] != dv[j])
        # The box; coordinates below W-1 < n also keep the 2-bit steps from wrapping.
        self.wm1 = z3.BitVec("Wm1", w, ctx)
        self.hm1 = z3.BitVec("Hm1", w, ctx)
        s.add(z3.ULT(self.wm1, n), z3.ULT(self.hm1, n))
        for v in range(n):
            s.add(z3.ULE(xs[v], self.wm1), z3.ULE(ys[v], self.hm1))
        if bound is not None:
            s.add(z3.ULE(self.wm1 + self.hm1, bound))
        for a, b in tree.pairs:
            s.add(z3.Or(xs[a] != xs[b], ys[a] != ys[b]))
        self.trackers: list[z3.BoolRef] = []
        for i, note in enumerate(problem.annotations):
            holds = self._annotation_expr(note) == PORTS.index(note.value)
            if tracked:
                t = z3.Bool(f"a{i}", ctx)
                self.trackers.append(t)
                s.add(z3.Implies(t, holds))
            else:
                s.add(holds)

    def port_expr(self, k: int, end: int) -> z3.BitVecRef:
        u, v = self.problem.edges[k]
        here = u if end == 0 else v
        d = self.dirs[k]
        leave = d if self.parent[(v if end == 0 else u)] == here else d + 2
        return leave - self.theta[here]

    def _annotation_expr(self, note: Annotation) -> z3.BitVecRef:
        if note.edge is None:
            return self.theta[note.module]
        return self.port_expr(note.edge, note.end)

    def check(self, assumptions: Sequence[z3.BoolRef], budget: float | None) -> z3.CheckSatResult:
        ms = 0 if budget is None else max(1, int(budget * 1000))
        self.solver.set("timeout", ms if budget is not None else 4294967295)
        res = self.solver.check(*assumptions)
        # z3 takes Ctrl-C itself and answers "unknown": it is the user stopping ggc, not a
        # search out of time, so it must not end in a layout written as if all went well.
        if res == z3.unknown and "interrupted" in self.solver.reason_unknown():
            raise KeyboardInterrupt
        return res

    def extract(self, model: z3.ModelRef, optimal: bool) -> Layout:
        p = self.problem

        def val(e: z3.BitVecRef) -> int:
            return model.eval(e, model_completion=True).as_long()  # type: ignore[no-any-return]

        xs = [val(x) for x in self.xs]
        ys = [val(y) for y in self.ys]
        x0, y0 = min(xs), min(ys)
        mods = tuple(Placement(p.names[v], xs[v] - x0, ys[v] - y0, PORTS[val(self.theta[v])])
                     for v in range(self.n))
        ports = tuple((PORTS[val(self.port_expr(k, 0))], PORTS[val(self.port_expr(k, 1))])
                      for k in range(len(p.edges)))
        edges = tuple((p.names[u], p.names[v]) for u, v in p.edges)
        return Layout(p.name, mods, edges, ports, p.rotations, optimal, p.source,
                      chosen_by=f"z3 {z3.get_version_string()}")


def _semi(layout: Layout) -> int:
    return layout.width - 1 + layout.height - 1


def _lower_bound(n: int) -> int:
    """The smallest (W-1)+(H-1) of a box with at least n cells."""
    best = 2 * n
    for w in range(1, n + 1):
        h = -(-n // w)
        best = min(best, w + h - 2)
    return best


def _conflict(problem: LayoutProblem, core: list[Annotation]) -> Diagnostic:
    edges = problem.edges
    ordered = sorted(core, key=lambda a: (a.span.line, a.span.column) if a.span else (1 << 30, 0))
    first = ordered[0]
    if len(ordered) == 1:
        msg = f"no layout of target '{problem.name}' can honour: {first.describe(problem.names, edges)}"
    else:
        msg = (f"no layout of target '{problem.name}' can honour these {len(ordered)} annotations "
               "together; drop or change one of them")
    notes = tuple((a.describe(problem.names, edges), a.span) for a in ordered)
    hint = ("docking ports face each other: N with S, E with W"
            + ("" if problem.rotations else "; with --rotate modules may turn by quarter turns"))
    return Diagnostic(msg, LAYOUT_CONFLICT, span=first.span, path=problem.source, notes=notes,
                      hint=hint)


def _impossible(problem: LayoutProblem, witness: PackingWitness | None) -> Diagnostic:
    if witness is not None:
        c = problem.names[witness.centre]
        parity = "an even" if witness.radius % 2 == 0 else "an odd"
        return Diagnostic(
            f"target '{problem.name}' cannot be laid out on the square grid: module '{c}' has "
            f"{witness.count} modules at {parity} number of steps ≤ {witness.radius} from it (itself "
            f"included), but only {witness.cells} grid cells lie at such distances, so two would "
            "share a cell", LAYOUT_IMPOSSIBLE, span=problem.node_span(witness.centre) or problem.target_span,
            path=problem.source,
            hint="spread the branches out: make the subtrees around this module longer and thinner")
    return Diagnostic(
        f"target '{problem.name}' cannot be laid out on the square grid: every placement of its "
        "modules puts two on one cell (proved by z3)", LAYOUT_IMPOSSIBLE, span=problem.target_span,
        path=problem.source, hint="make the tree's branches longer and thinner")


def _timeout(problem: LayoutProblem, seconds: float) -> LayoutError:
    return LayoutError(Diagnostic(
        f"no layout of target '{problem.name}' ({problem.size} modules) was found within the "
        f"time limit of {seconds:g} s; the search was stopped, nothing is known either way",
        LAYOUT_TIMEOUT, span=problem.target_span, path=problem.source,
        hint="allow more time with --timeout SECONDS, or annotate some ports to guide the search"),
        timed_out=True)


def solve(problem: LayoutProblem, timeout: float | None = DEFAULT_TIMEOUT,
          optimise_time: float | None = DEFAULT_OPTIMISE_TIME, precheck: bool = True,
          search: bool = True, progress: Progress | None = None) -> Layout:
    """A layout of ``problem`` with a compact bounding box.

    Parameters
    ----------
    problem:
        The tree and its annotations.
    timeout:
        Seconds for finding a first layout (None: no limit).
    optimise_time:
        Seconds for tightening the bounding box afterwards (0: keep the first layout).
    precheck:
        Run the counting check before z3 (off: let z3 alone decide; for tests).
    search:
        Try the depth-first placement of :mod:`ggc.layout.search` for the first layout before
        z3 (off: z3 alone; for tests and benchmarks).
    progress:
        Called as the box is tightened: ``progress(done, total)`` with ``total`` the gap
        between the first layout's semi-perimeter and the lower bound, plus one for the
        tie-break, and ``done`` how much of it is closed (:mod:`ggc.progress`).

    Returns
    -------
    Layout
        ``optimal`` is True when no box of smaller semi-perimeter exists.

    Raises
    ------
    LayoutError
        ``too-many-neighbours``, ``layout-impossible`` (with a counting witness when one exists),
        ``layout-conflict`` (the smallest conflicting set of annotations z3 found),
        ``layout-timeout`` or ``layout-too-large``.
    """
    degree = _degree_errors(problem)
    if degree:
        err = LayoutError(degree[0])
        err.diagnostics = degree
        raise err
    n = problem.size
    if n == 1:
        return Layout(problem.name, (Placement(problem.names[0], 0, 0, "N"),), (), (),
                      problem.rotations, True, problem.source)
    if n > MAX_LAYOUT_MODULES:
        raise LayoutError(Diagnostic(
            f"target '{problem.name}' has {n} modules; ggc lays out at most {MAX_LAYOUT_MODULES}",
            LAYOUT_TOO_LARGE, span=problem.target_span, path=problem.source,
            hint="use --no-layout (firmware) to keep only the annotated ports"))
    witness = packing_witness(problem) if precheck else None
    if witness is not None:
        raise LayoutError(_impossible(problem, witness), witness=witness)
    t0 = time.monotonic()
    tree = _Tree(problem)

    def remaining(limit: float | None, since: float) -> float | None:
        return None if limit is None else limit - (time.monotonic() - since)

    left = remaining(timeout, t0)
    if left is not None and left <= 0:
        raise _timeout(problem, timeout or 0.0)
    first = greedy_layout(problem, budget=_SEARCH_BUDGET, restarts=2) if search else None
    if first is not None:
        best = first
    else:
        enc = _Encoding(problem, tree)
        res = enc.check([], remaining(timeout, t0))
        if res == z3.unknown:
            raise _timeout(problem, timeout or 0.0)
        if res == z3.unsat:
            tracked = _Encoding(problem, tree, tracked=True)
            res = tracked.check(tracked.trackers, remaining(timeout, t0))
            if res != z3.unsat:  # unknown: the time ran out while looking for the core
                raise _timeout(problem, timeout or 0.0)
            raise _explain(tracked, problem, t0, timeout)
        best = enc.extract(enc.solver.model(), False)
    lo, hi = _lower_bound(n), _semi(best)
    gap = hi - lo + 1

    def report(closed: int) -> None:
        if progress is not None:
            progress(closed, gap)

    report(0)
    t1 = time.monotonic()
    while lo < hi:
        left = remaining(optimise_time, t1)
        if left is not None and left <= 0:
            break
        # Descend from the top in steps of a quarter of the gap: a bound just below a known
        # layout is usually quick to satisfy, while one near the optimum can take longer than
        # the whole budget to decide (measured: bisection spent 10 s on its first probe at 100
        # modules and improved nothing).
        mid = max(lo, hi - max(1, (hi - lo) // 4))
        probe = _Encoding(problem, tree, bound=mid)
        res = probe.check([], left)
        if res == z3.sat:
            best = probe.extract(probe.solver.model(), False)
            hi = _semi(best)
        elif res == z3.unsat:
            lo = mid + 1
        else:
            break
        report(gap - 1 - (hi - lo))
    if lo >= hi:
        best = dataclasses.replace(best, optimal=True)
        # The tie-break among the smallest boxes gets a budget of its own, as long as the
        # tightening's; kept to the proved optimum, where the set it chooses from is exact.
        if optimise_time is None or optimise_time > 0:
            best = _canonical(problem, tree, best, _semi(best), optimise_time) or best
    report(gap)
    return best


def _canonical_keys(problem: LayoutProblem) -> list[_Key]:
    """The ports that decide a layout, in the order of the canonical tie-break: edge by edge,
    the u end's port and, with rotations, the v end's; annotated ends are left out (they are
    fixed).

    Without rotations the v end's port is the opposite of the u end's. With rotations the ports
    and the first module's orientation (N, or fixed by an ``--orient``) decide every other
    orientation, going down the tree, so the ports decide the layout up to a translation."""
    annotated = {(a.edge, a.end) for a in problem.annotations if a.edge is not None}
    ends = (0, 1) if problem.rotations else (0,)
    return [(k, end) for k in range(len(problem.edges)) for end in ends if (k, end) not in annotated]


def _canonical(problem: LayoutProblem, tree: _Tree, layout: Layout, bound: int,
               budget: float | None) -> Layout | None:
    """The canonical layout among those whose box has a semi-perimeter ≤ ``bound``: the one
    whose ports (:func:`_canonical_keys`, N < E < S < W) come first in lexicographic order; None
    when ``budget`` seconds run out first. ``layout`` is one of them.

    Each key in turn is pinned to its least feasible value: starting from its value in the
    layout at hand (feasible), z3 is asked for a layout with the earlier pins and a smaller
    value, until there is none. Only satisfiability decides, never z3's choice among models, so
    every z3 version gives the same answer. The probes re-check one encoding incrementally:
    they are small steps from a known layout, where that beats a fresh bit-blast each time
    (measured: the hexapod's tie-break 0.1 s against 0.8 s).
    """
    t0 = time.monotonic()
    enc = _Encoding(problem, tree, bound=bound)
    current = layout
    for key in _canonical_keys(problem):
        port = enc.port_expr(*key)
        value = PORTS.index(current.ports[key[0]][key[1]])
        while value > 0:
            left = None if budget is None else budget - (time.monotonic() - t0)
            if left is not None and left <= 0:
                return None
            enc.solver.push()
            enc.solver.add(z3.ULT(port, value))
            res = enc.check([], left)
            if res == z3.sat:
                current = enc.extract(enc.solver.model(), layout.optimal)
                value = PORTS.index(current.ports[key[0]][key[1]])
            enc.solver.pop()
            if res == z3.unknown:
                return None
            if res == z3.unsat:
                break
        enc.solver.add(port == value)
    return dataclasses.replace(current, chosen_by=None)


def _explain(enc: _Encoding, problem: LayoutProblem, t0: float, timeout: float | None) -> LayoutError:
    """Why there is no layout: the smallest conflicting set of annotations, or geometry."""
    core_lits = list(enc.solver.unsat_core())
    index = {str(t): i for i, t in enumerate(enc.trackers)}
    core = [index[str(c)] for c in core_lits if str(c) in index]
    # Deletion-based minimisation: drop each annotation whose removal keeps the conflict.
    i = 0
    while i < len(core):
        trial = core[:i] + core[i + 1:]
        left = None if timeout is None else max(0.5, timeout - (time.monotonic() - t0))
        if enc.check([enc.trackers[j] for j in trial], min(left, 5.0) if left else 5.0) == z3.unsat:
            core = trial
        else:
            i += 1
    if not core:
        return LayoutError(_impossible(problem, None))
    notes = tuple(problem.annotations[j] for j in core)
    return LayoutError(_conflict(problem, list(notes)), core=notes)

