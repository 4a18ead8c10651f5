"""Canonical layouts: among the layouts with the smallest box, ggc returns the one whose ports
come first (edge by edge, N < E < S < W), whatever z3's choice among them, so the same target
gets the same layout from every z3 version."""

from __future__ import annotations

import itertools

import pytest

from ggc.layout import solver
from ggc.layout.grid import STEP
from ggc.layout.model import Layout, LayoutProblem
from ggc.ports import PORTS
from tests.layout.helpers import grid_grown_tree, problem


def _key(layout: Layout) -> tuple[int, ...]:
    return tuple(PORTS.index(u) for u, _ in layout.ports)


def _brute_force_canonical(p: LayoutProblem) -> tuple[int, int, tuple[int, ...]]:
    """The smallest semi-perimeter and, among the layouts that have it, the least port tuple,
    by trying every direction of every edge (no rotations, no annotations)."""
    n = p.size
    best: tuple[int, tuple[int, ...]] | None = None
    for dirs in itertools.product(range(4), repeat=len(p.edges)):
        pos = {0: (0, 0)}
        used: dict[int, set[int]] = {v: set() for v in range(n)}
        ok = True
        pending = list(range(len(p.edges)))
        while pending and ok:
            progressed = False
            for k in list(pending):
                u, v = p.edges[k]
                if u in pos and v not in pos:
                    a, b, d = u, v, dirs[k]
                elif v in pos and u not in pos:
                    a, b, d = v, u, (dirs[k] + 2) % 4
                else:
                    continue
                pending.remove(k)
                progressed = True
                if d in used[a] or (d + 2) % 4 in used[b]:
                    ok = False
                    break
                used[a].add(d)
                used[b].add((d + 2) % 4)
                pos[b] = (pos[a][0] + STEP[d][0], pos[a][1] + STEP[d][1])
            if not progressed:
                break
        if not ok or len(set(pos.values())) < n:
            continue
        xs = [x for x, _ in pos.values()]
        ys = [y for _, y in pos.values()]
        semi = (max(xs) - min(xs)) + (max(ys) - min(ys))
        cand = (semi, tuple(dirs))
        if best is None or cand < best:
            best = cand
    assert best is not None
    return best[0], n, best[1]


@pytest.mark.parametrize("seed", range(4))
def test_the_layout_is_the_least_among_the_smallest_boxes(seed: int) -> None:
    names, edges = grid_grown_tree(7, seed)
    p = problem(names, edges)
    semi, _, least = _brute_force_canonical(p)
    got = solver.solve(p, search=False)
    assert got.optimal
    assert got.width - 1 + got.height - 1 == semi
    assert _key(got) == least
    assert got.chosen_by is None


@pytest.mark.parametrize("rotations", [False, True])
def test_the_layout_does_not_depend_on_z3s_choices(monkeypatch: pytest.MonkeyPatch, rotations: bool) -> None:
    """z3's seed changes which model it returns; the canonical layout stays the same (and
    without the tie-break the seeds do give different layouts, so this test can tell)."""
    names, edges = grid_grown_tree(14, 3)
    p = problem(names, edges, rotations=rotations)
    canonical, raw = set(), set()
    for z3_seed in range(4):
        monkeypatch.setattr(solver, "_Z3_SEED", z3_seed)
        canonical.add(solver.solve(p, search=False))
        monkeypatch.setattr(solver, "_canonical", lambda *args: None)
        raw.add(solver.solve(p, search=False))
        monkeypatch.undo()
    assert len(canonical) == 1
    assert len(raw) > 1


def test_a_tie_break_out_of_time_keeps_the_solvers_choice_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    names, edges = grid_grown_tree(10, 1)
    monkeypatch.setattr(solver, "_canonical", lambda *args: None)
    got = solver.solve(problem(names, edges), search=False)
    assert got.chosen_by is not None and got.chosen_by.startswith("z3 ")


def test_a_layout_z3_chose_says_so_in_its_file(monkeypatch: pytest.MonkeyPatch) -> None:
    from ggc.emit import layout_json
    from ggc.layout.model import layout_from_json

    names, edges = grid_grown_tree(10, 1)
    canonical = solver.solve(problem(names, edges), search=False)
    assert '"chosen_by"' not in layout_json.convert(canonical)
    monkeypatch.setattr(solver, "_canonical", lambda *args: None)
    chosen = solver.solve(problem(names, edges), search=False)
    text = layout_json.convert(chosen)
    assert f'"chosen_by": "{chosen.chosen_by}"' in text
    assert layout_from_json(text) == chosen
