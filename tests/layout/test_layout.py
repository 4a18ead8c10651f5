"""Grid layout: every layout found is checked by the independent validator; every refusal is
checked to be right (a counting witness recomputed here, or a core of annotations that is
unsatisfiable on its own while the bare tree has a layout)."""

from __future__ import annotations

import dataclasses
import json
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggc.commands.main import main
from ggc.emit import layout_json, layout_svg
from ggc.layout import (
    Layout,
    Placement,
    layout_from_json,
    problem_from_target,
    solve,
    validate,
)
from ggc.layout.solver import LayoutError
from ggc.pipeline import compile_source, compile_text
from ggc.randtree import random_ports, random_tree
from tests.conftest import GRAMMARS
from tests.layout.helpers import (
    brute_force_embeds,
    cells_at_parity,
    grid_grown_tree,
    modules_at_parity,
    problem,
)

GG = sorted(p for p in GRAMMARS.glob("*.gg") if p.name != "snakes.gg")


@pytest.mark.parametrize("path", GG, ids=lambda p: p.stem)
@pytest.mark.parametrize("rotations", [False, True], ids=["fixed", "rotate"])
def test_grammars_have_valid_layouts(path, rotations):
    p = problem_from_target(compile_source(str(path)).ruleset.target, rotations=rotations)
    layout = solve(p)
    assert validate(p, layout) == []
    assert layout.width * layout.height >= p.size


def test_hexapod_fast_and_honours_annotations():
    p = problem_from_target(compile_source(str(GRAMMARS / "hexapod.gg")).ruleset.target)
    t0 = time.perf_counter()
    layout = solve(p)
    assert time.perf_counter() - t0 < 1.0
    assert validate(p, layout) == []
    ports = layout.edge_ports()
    assert ports[("b1", "m1")] == ("E", "W")
    assert ports[("b2", "l4_hip")] == ("S", "N")
    assert layout.optimal
    # The spine is annotated west to east: b1 .. b3 on one row, in order.
    at = {m.name: m for m in layout.modules}
    assert [at[n].x - at["b1"].x for n in ("b1", "m1", "b2", "m2", "b3")] == [0, 1, 2, 3, 4]


def test_validator_rejects_broken_layouts():
    names, edges = ["a", "b", "c"], [("a", "b"), ("b", "c")]
    p = problem(names, edges, [("E", None), (None, None)])
    good = solve(p)
    assert validate(p, good) == []
    mods = list(good.modules)
    # Overlap: c on b's cell.
    bad = dataclasses.replace(good, modules=(mods[0], mods[1], dataclasses.replace(mods[2], x=mods[1].x, y=mods[1].y)))
    assert any("share cell" in e for e in validate(p, bad))
    # Ports that do not face each other.
    bad = dataclasses.replace(good, ports=(("E", "N"), good.ports[1]))
    assert any("do not face" in e for e in validate(p, bad))
    # Not adjacent.
    bad = dataclasses.replace(good, modules=(mods[0], mods[1], dataclasses.replace(mods[2], x=mods[2].x + 5)))
    assert any("is not next to" in e for e in validate(p, bad))
    # Annotation ignored (a mirrored layout: a docks b at W).
    flipped = Layout("t", (Placement("a", 1, 0, "N"), Placement("b", 0, 0, "N"), Placement("c", 0, 1, "N")),
                     good.edges, (("W", "E"), ("N", "S")), False, False)
    assert any("not honoured" in e for e in validate(p, flipped))
    # A turned module without rotations.
    bad = dataclasses.replace(good, modules=(dataclasses.replace(mods[0], orientation="E"), mods[1], mods[2]))
    assert validate(p, bad)


def _check_refusal(p, err: LayoutError) -> None:
    """A refusal must be right: recompute its reason independently."""
    if err.witness is not None:
        w = err.witness
        assert modules_at_parity(p, w.centre, w.radius) == w.count
        assert cells_at_parity(w.radius) == w.cells
        assert w.count > w.cells
        return
    assert not err.timed_out
    if not err.core:
        # z3 says the bare tree cannot be laid out: confirm by exhaustive search.
        assert err.diagnostics[0].code == "layout-impossible"
        assert brute_force_embeds(p) is not True
        return
    assert set(err.core) <= set(p.annotations)
    # The core alone is contradictory ...
    with pytest.raises(LayoutError):
        solve(dataclasses.replace(p, annotations=err.core), optimise_time=0)
    # ... while the bare tree has a layout (otherwise the core would be empty).
    bare = dataclasses.replace(p, annotations=())
    assert validate(bare, solve(bare, optimise_time=0)) == []


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 40), seed=st.integers(0, 10_000), share=st.sampled_from([0.0, 0.3, 0.8]),
       rotations=st.booleans(), max_degree=st.integers(2, 4), search=st.booleans())
def test_random_trees_layout_or_correct_refusal(n, seed, share, rotations, max_degree, search):
    names, edges = random_tree(n, seed, max_degree=max_degree)
    ports = random_ports(edges, seed, share=share)
    p = problem(names, edges, ports, rotations)
    try:
        layout = solve(p, timeout=20, optimise_time=0.5, search=search)
    except LayoutError as err:
        _check_refusal(p, err)
        return
    assert validate(p, layout) == []


@settings(max_examples=15, deadline=None)
@given(n=st.integers(2, 40), seed=st.integers(0, 10_000))
def test_grid_grown_trees_always_get_a_layout(n, seed):
    names, edges = grid_grown_tree(n, seed)
    p = problem(names, edges)
    layout = solve(p, timeout=20, optimise_time=0.5)
    assert validate(p, layout) == []


def test_five_neighbours_is_refused():
    names = ["hub", "a", "b", "c", "d", "e"]
    p = problem(names, [("hub", x) for x in names[1:]])
    with pytest.raises(LayoutError) as exc:
        solve(p)
    assert exc.value.diagnostics[0].code == "too-many-neighbours"
    assert "5 neighbours" in exc.value.diagnostics[0].message


def test_contradictory_annotations_are_located(tmp_path, capsys):
    # Four annotated edges turning left each time: e would land on a's cell.
    src = "target loop {\n  a.E -- b.W\n  b.N -- c.S\n  c.W -- d.E\n  d.S -- e.N\n}\n"
    path = tmp_path / "loop.gg"
    path.write_text(src)
    target = compile_text(src, str(path)).ruleset.target
    p = problem_from_target(target)
    with pytest.raises(LayoutError) as exc:
        solve(p)
    err = exc.value
    assert err.diagnostics[0].code == "layout-conflict"
    # One annotation per edge is needed; every note points at a line of the file.
    assert len(err.core) == 4
    assert {a.span.line for a in err.core} == {2, 3, 4, 5}
    _check_refusal(p, err)
    assert main(["layout", str(path)]) == 1
    out = capsys.readouterr().err
    assert f"{path}:2:3: error: no layout of target 'loop'" in out and "[layout-conflict]" in out
    assert out.count("note:") == 4
    # Turning modules does not help: b, c and d each use two adjacent ports, so each turns the
    # chain by a quarter turn the same way; the core is then both ports of b, c and d.
    pr = problem_from_target(target, rotations=True)
    with pytest.raises(LayoutError) as exc:
        solve(pr)
    assert len(exc.value.core) == 6
    _check_refusal(pr, exc.value)


def test_non_facing_ports_on_one_edge():
    p = problem(["a", "b"], [("a", "b")], [("N", "E")])
    with pytest.raises(LayoutError) as exc:
        solve(p)
    assert len(exc.value.core) == 2
    assert validate(dataclasses.replace(p, rotations=True), solve(dataclasses.replace(p, rotations=True))) == []


def ternary(depth: int) -> tuple[list[str], list[tuple[str, str]]]:
    """The complete tree whose root has 4 children and every other inner module 3."""
    names, edges = ["r"], []
    level = ["r"]
    for _d in range(depth):
        nxt = []
        for parent in level:
            for i in range(4 if parent == "r" else 3):
                child = f"{parent}{i}"
                names.append(child)
                edges.append((parent, child))
                nxt.append(child)
        level = nxt
    return names, edges


def test_known_non_embeddable_tree():
    # 1 + 4 + 12 = 17 modules. Proof: the 12 grandchildren and the root lie at an even number of
    # steps ≤ 2 from the root, but only 1 + 8 = 9 cells do (the centre and the 8 at distance 2).
    names, edges = ternary(2)
    p = problem(names, edges)
    with pytest.raises(LayoutError) as exc:
        solve(p)
    w = exc.value.witness
    assert w is not None and (w.radius, w.count, w.cells) == (2, 13, 9)
    _check_refusal(p, exc.value)
    # z3 proves the same without the counting argument.
    with pytest.raises(LayoutError) as exc:
        solve(p, precheck=False)
    assert exc.value.witness is None and not exc.value.core and not exc.value.timed_out
    assert exc.value.diagnostics[0].code == "layout-impossible"
    # Its depth-1 subtree (the star) embeds.
    names1, edges1 = ternary(1)
    assert validate(problem(names1, edges1), solve(problem(names1, edges1))) == []


def test_cli_layout_json_and_svg(tmp_path):
    out, svg = tmp_path / "hex.json", tmp_path / "hex.svg"
    assert main(["layout", str(GRAMMARS / "hexapod.gg"), "-o", str(out), "--draw", str(svg), "-q"]) == 0
    layout = layout_from_json(out.read_text())
    target = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset.target
    assert validate(problem_from_target(target), layout) == []
    doc = json.loads(out.read_text())
    assert doc["format"] == "ggc-layout/1" and doc["generator"].startswith("ggc ")
    text = svg.read_text()
    assert text.startswith("<?xml") and text.count("<rect") == 1 + 23
    # Deterministic.
    out2 = tmp_path / "hex2.json"
    assert main(["layout", str(GRAMMARS / "hexapod.gg"), "-o", str(out2), "-q"]) == 0
    assert out.read_bytes() == out2.read_bytes()
    assert layout_json.convert(layout) == out.read_text()
    assert layout_svg.convert(layout) == text


def test_cli_layout_rules_json_and_rotate(tmp_path):
    rules = tmp_path / "rules.json"
    assert main(["compile", str(GRAMMARS / "star.gg"), "-o", str(rules), "-q"]) == 0
    out = tmp_path / "star.json"
    assert main(["layout", str(rules), "-o", str(out), "--rotate", "--orient", "hub=E", "-q"]) == 0
    layout = layout_from_json(out.read_text())
    assert {m.name: m.orientation for m in layout.modules}["hub"] == "E"


def test_cli_timeout_message(tmp_path, capsys):
    from ggc.randtree import tree_to_gg

    _, edges = grid_grown_tree(200, 1)
    path = tmp_path / "dense.gg"
    path.write_text(tree_to_gg("dense", edges))
    t0 = time.perf_counter()
    assert main(["layout", str(path), "--timeout", "0.5"]) == 1
    assert time.perf_counter() - t0 < 15
    err = capsys.readouterr().err
    assert "[layout-timeout]" in err and "--timeout" in err


def test_cli_usage_errors(capsys):
    assert main(["layout", str(GRAMMARS / "star.gg"), "--orient", "hub=E"]) == 2
    assert main(["layout", str(GRAMMARS / "star.gg"), "--draw", "x.png"]) == 2
    assert main(["layout", str(GRAMMARS / "star.gg"), "--rotate", "--orient", "nobody=E"]) == 2


def test_random_200_module_trees_answered_quickly():
    # The goal: random 200-module trees within 30 s (randtree's trees are bushy: the
    # packing check refutes them; every refusal is checked).
    t0 = time.perf_counter()
    for seed in range(5):
        names, edges = random_tree(200, seed)
        p = problem(names, edges)
        try:
            layout = solve(p, timeout=30)
        except LayoutError as err:
            _check_refusal(p, err)
        else:
            assert validate(p, layout) == []
    assert time.perf_counter() - t0 < 30


@pytest.mark.slow
@pytest.mark.parametrize("n", [60, 100])
def test_grid_grown_larger_trees(n):
    names, edges = grid_grown_tree(n, 3)
    p = problem(names, edges)
    layout = solve(p, timeout=120, optimise_time=5)
    assert validate(p, layout) == []


def test_too_large_is_refused_cleanly():
    from ggc.layout.solver import MAX_LAYOUT_MODULES

    n = MAX_LAYOUT_MODULES + 1
    p = problem([f"s{i}" for i in range(n)], [(f"s{i}", f"s{i + 1}") for i in range(n - 1)])
    with pytest.raises(LayoutError) as exc:
        solve(p)
    assert exc.value.diagnostics[0].code == "layout-too-large"


def test_long_chain_is_fast():
    # z3 alone needs more than a minute for a 100-module chain; the depth-first search does not.
    p = problem_from_target(compile_source(str(GRAMMARS / "snakes.gg"), target="snake100").ruleset.target)
    t0 = time.perf_counter()
    layout = solve(p, optimise_time=1)
    assert time.perf_counter() - t0 < 10
    assert validate(p, layout) == []

