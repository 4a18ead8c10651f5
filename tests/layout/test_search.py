"""The depth-first search: both placement orders give valid layouts, pinned (golden) for every
shipped grammar because layout.json, the firmware and the kinematic simulations are built from
them; exhaustion is a proof (checked by an independent exhaustive search); the placement
budget means what it says."""

from __future__ import annotations

import dataclasses

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggc.dsl.lower import target_names
from ggc.dsl.parser import parse_text
from ggc.inputs import read_source
from ggc.layout import Layout, LayoutProblem, problem_from_target, validate
from ggc.layout.model import Annotation
from ggc.layout.search import SearchResult, backtracking_layout, greedy_layout
from ggc.pipeline import compile_source
from ggc.randtree import random_ports, random_tree
from tests.conftest import GOLDEN, GRAMMARS, check_golden
from tests.layout.helpers import brute_force_embeds, grid_grown_tree, problem

#: The first try of ggc.layout.solve (its budget and restarts).
SOLVER_TRY = {"budget": 50_000, "restarts": 2}


def _shipped() -> list[LayoutProblem]:
    out = []
    for path in sorted(GRAMMARS.glob("*.gg")):
        file = parse_text(read_source(str(path)).text, str(path))
        for name in target_names(file):
            out.append(problem_from_target(compile_source(str(path), target=name).ruleset.target))
    return out


def _drawn(layout: Layout) -> list[str]:
    """The layout as rows of module names, north up ('.' for an empty cell)."""
    at = {(m.x, m.y): m.name for m in layout.modules}
    width = max(len(m.name) for m in layout.modules)
    return [" ".join(at.get((x, y), ".").rjust(width) for x in range(layout.width)).rstrip()
            for y in reversed(range(layout.height))]


def test_shipped_grammars_golden(update_golden: bool) -> None:
    lines = []
    for p in _shipped():
        greedy = greedy_layout(p, **SOLVER_TRY)
        back = backtracking_layout(p).layout
        for order, layout in (("greedy", greedy), ("backtracking", back)):
            assert layout is not None and validate(p, layout) == []
            lines.append(f"{p.name} ({order}, {layout.width}x{layout.height})")
            lines.extend(_drawn(layout))
            lines.append("")
    check_golden(GOLDEN / "embeddings.txt", "\n".join(lines), update_golden)


def test_annotations_fix_directions_or_the_search_defers() -> None:
    p = next(q for q in _shipped() if q.name == "hexapod")
    for layout in (greedy_layout(p), backtracking_layout(p).layout):
        assert layout is not None and validate(p, layout) == []
        ports = layout.edge_ports()
        assert ports[("b1", "m1")] == ("E", "W") and ports[("b2", "l4_hip")] == ("S", "N")
    # Ports that cannot both hold with every module facing north, and an orientation other than
    # north: greedy gives up, the backtracking search knows there is no such layout.
    clash = problem(["a", "b"], [("a", "b")], [("N", "E")])
    turned = dataclasses.replace(problem(["a", "b"], [("a", "b")]), rotations=True,
                                 annotations=(Annotation(0, "E"),))
    for p in (clash, turned):
        assert greedy_layout(p) is None
        assert backtracking_layout(p) == SearchResult(None, exhausted=True)


def test_placement_budget() -> None:
    # A chain needs no backtracking: n - 1 placements lay it out, one fewer is not enough.
    names = [f"s{i}" for i in range(6)]
    chain = problem(names, list(zip(names, names[1:])))
    assert backtracking_layout(chain, limit=5).layout is not None
    short = backtracking_layout(chain, limit=4)
    assert short.layout is None and not short.exhausted
    assert greedy_layout(chain, budget=5, restarts=1) is not None
    assert greedy_layout(chain, budget=4, restarts=4) is None
    # A chain of 900 is 900 levels deep: the search does not recurse.
    long = [f"c{i}" for i in range(900)]
    p = problem(long, list(zip(long, long[1:])))
    for layout in (greedy_layout(p), backtracking_layout(p).layout):
        assert layout is not None and validate(p, layout) == []


def test_one_module() -> None:
    p = problem(["a"], [])
    for layout in (greedy_layout(p), backtracking_layout(p).layout):
        assert layout is not None and [(m.x, m.y) for m in layout.modules] == [(0, 0)]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 14), seed=st.integers(0, 10_000), share=st.sampled_from([0.0, 0.3, 0.8]),
       max_degree=st.integers(2, 4))
def test_both_orders_agree_and_exhaustion_is_a_proof(n: int, seed: int, share: float,
                                                     max_degree: int) -> None:
    names, edges = random_tree(n, seed, max_degree=max_degree)
    p = problem(names, edges, random_ports(edges, seed, share=share))
    back = backtracking_layout(p)
    greedy = greedy_layout(p, budget=10**7, restarts=1)
    assert back.layout is not None or back.exhausted  # small trees: the limit is never reached
    # Two complete searches in different orders: both find a layout or neither does.
    assert (back.layout is None) == (greedy is None)
    for layout in (back.layout, greedy):
        if layout is not None:
            assert validate(p, layout) == []
    if back.exhausted and not p.annotations:
        assert brute_force_embeds(p) is False


@settings(max_examples=15, deadline=None)
@given(n=st.integers(2, 40), seed=st.integers(0, 10_000))
def test_grid_grown_trees_are_laid_out(n: int, seed: int) -> None:
    names, edges = grid_grown_tree(n, seed)
    p = problem(names, edges)
    found = backtracking_layout(p, limit=10**6)
    assert found.layout is None or validate(p, found.layout) == []
    assert not found.exhausted  # a layout exists by construction
